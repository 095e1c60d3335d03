// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: bytes claiming to be a packed mesh (cpc_mesh_pack), as a
// rank receives them.  Whatever unpacks must pack back into the same bytes
// and synthesise a finite texture; everything else is refused with a code.
// The bytes are tried as they come (the checksum refuses nearly all), then
// resealed with their own checksum, so the parser behind it meets them too;
// and a byte of each mesh that unpacks, flipped, must be refused.
#include <cpc.h>
#include <xxhash.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

cpc_context context() {
    static cpc_context ctx = [] {
        cpc_context c = nullptr;
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = CPC_ENGINE_REFERENCE;
        o.threads = 1;
        if (cpc_context_create(&o, &c) != CPC_SUCCESS) std::abort();
        return c;
    }();
    return ctx;
}

void synthesise(cpc_mesh mesh) {
    cpc_context ctx = context();
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    if (cpc_mesh_get_info(mesh, &info) != CPC_SUCCESS) std::abort();
    cpc_params p;
    cpc_params_init(&p);
    p.l = 0.2;  // of the bounding box: a handful of multipliers
    p.l_unit = CPC_UNIT_BBOX_DIAGONAL;
    p.L = 0.5;
    p.max_multipliers = 2000;
    std::vector<int64_t> sums(info.vertex_count, 0);
    const cpc_result s = cpc_field_synthesize_share(ctx, mesh, &p, 0, 1, sums.data(), sums.size(), nullptr);
    if (s == CPC_SUCCESS) {
        cpc_field field = nullptr;
        if (cpc_field_create_from_sums(mesh, &p, sums.data(), sums.size(), &field) != CPC_SUCCESS) std::abort();
        std::vector<double> values(info.vertex_count);
        cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, values.data(), values.size());
        for (double v : values)
            if (!std::isfinite(v)) std::abort();
        cpc_field_destroy(&field);
    } else if (s == CPC_ERROR_INTERNAL && std::strstr(cpc_context_last_error(ctx), "halo") == nullptr) {
        std::abort();
    }
}

// Unpacks; what unpacks packs back into the same bytes, synthesises, and refuses a flipped byte.
void try_bytes(const uint8_t* data, size_t size, size_t flip) {
    cpc_context ctx = context();
    cpc_mesh mesh = nullptr;
    const cpc_result r = cpc_mesh_unpack(ctx, data, size, &mesh);
    if (r != CPC_SUCCESS) {
        if (mesh || r == CPC_ERROR_INTERNAL || cpc_context_last_error(ctx)[0] == '\0') std::abort();
        return;
    }
    size_t packed = 0;
    if (cpc_mesh_pack(mesh, nullptr, 0, &packed) != CPC_SUCCESS || packed != size) std::abort();
    std::vector<uint8_t> again(packed);
    if (cpc_mesh_pack(mesh, again.data(), again.size(), &packed) != CPC_SUCCESS ||
        std::memcmp(again.data(), data, size) != 0)
        std::abort();
    synthesise(mesh);
    cpc_mesh_destroy(&mesh);
    again[flip % size] ^= uint8_t(1 + flip / size % 255);
    if (cpc_mesh_unpack(ctx, again.data(), again.size(), &mesh) != CPC_ERROR_FILE_FORMAT || mesh) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const size_t flip = size ? XXH64(data, size, 1) : 0;  // which byte to flip, from the input
    try_bytes(data, size, flip);
    if (size < 16) return 0;
    std::vector<uint8_t> sealed(data, data + size);
    const uint64_t hash = XXH3_64bits(sealed.data() + 16, size - 16);  // the layout of src/mesh/pack.cpp
    std::memcpy(sealed.data() + 8, &hash, 8);
    try_bytes(sealed.data(), size, flip);
    return 0;
}
