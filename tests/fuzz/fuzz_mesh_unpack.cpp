// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: bytes claiming to be a packed mesh (cpc_mesh_pack), as a
// rank receives them.  Whatever unpacks must pack back into the same bytes
// and synthesise a finite texture; everything else is refused with a code.
#include <cpc.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static cpc_context ctx = [] {
        cpc_context c = nullptr;
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = CPC_ENGINE_REFERENCE;
        o.threads = 1;
        if (cpc_context_create(&o, &c) != CPC_SUCCESS) std::abort();
        return c;
    }();
    cpc_mesh mesh = nullptr;
    const cpc_result r = cpc_mesh_unpack(ctx, data, size, &mesh);
    if (r != CPC_SUCCESS) {
        if (mesh || r == CPC_ERROR_INTERNAL || cpc_context_last_error(ctx)[0] == '\0') std::abort();
        return 0;
    }
    size_t packed = 0;
    if (cpc_mesh_pack(mesh, nullptr, 0, &packed) != CPC_SUCCESS || packed != size) std::abort();
    std::vector<uint8_t> again(packed);
    if (cpc_mesh_pack(mesh, again.data(), again.size(), &packed) != CPC_SUCCESS ||
        std::memcmp(again.data(), data, size) != 0)
        std::abort();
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
    const cpc_result s = cpc_synthesize_share(ctx, mesh, &p, 0, 1, sums.data(), sums.size(), nullptr);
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
    cpc_mesh_destroy(&mesh);
    return 0;
}
