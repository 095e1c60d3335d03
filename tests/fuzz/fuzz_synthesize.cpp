// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: synthesis with arbitrary parameters (any doubles, enums,
// units, seeds) on small built-in meshes.
#include <cpc.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static cpc_context ctx = [] {
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = CPC_ENGINE_REFERENCE;
        o.threads = 1;
        cpc_context c = nullptr;
        if (cpc_context_create(&o, &c) != CPC_SUCCESS) std::abort();
        return c;
    }();
    static cpc_mesh meshes[2] = {nullptr, nullptr};
    if (!meshes[0]) {
        cpc_mesh_create_icosphere(ctx, 1.0, 2, &meshes[0]);
        cpc_mesh_create_grid(ctx, 1.0, 1.0, 12, 9, 0.3, 1, 3, &meshes[1]);
    }
    cpc_params p;
    cpc_params_init(&p);
    const size_t n = size < 2 ? 0 : size - 1;
    // Overwrite the parameter struct's fields after `size` with the fuzzer's bytes.
    std::memcpy(reinterpret_cast<uint8_t*>(&p) + sizeof(size_t), data + (size ? 1 : 0),
                std::min(n, sizeof p - sizeof(size_t) - sizeof(void*) * 2 - sizeof(int32_t) - 4));
    p.progress = nullptr;
    p.progress_user = nullptr;
    if (p.max_multipliers > 5000) p.max_multipliers = 5000;
    cpc_mesh mesh = meshes[size ? data[0] & 1 : 0];
    cpc_field field = nullptr;
    const cpc_result r = cpc_field_synthesize(ctx, mesh, &p, &field);
    if (r == CPC_SUCCESS) {
        size_t count = 0;
        cpc_field_get_vertex_count(field, &count);
        std::vector<double> v(count);
        cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, v.data(), count);
        for (double x : v)
            if (!std::isfinite(x)) std::abort();
        cpc_field_destroy(&field);
    } else if (r != CPC_ERROR_INVALID_PARAMETER && r != CPC_ERROR_TOO_MUCH_WORK && r != CPC_ERROR_STRUCT_SIZE) {
        std::abort();
    }
    return 0;
}
