// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: meshes from arbitrary caller arrays (counts, strides,
// float or double positions with any bit patterns, any indices).
#include <cpc.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 4) return 0;
    const bool doubles = data[0] & 1;
    const size_t extra_stride = (data[0] >> 1) & 7;
    const size_t vertices = data[1] % 64 + 1, triangles = data[2] % 64 + 1;
    const size_t scalar = doubles ? 8 : 4, stride = 3 * scalar + extra_stride;
    std::vector<uint8_t> positions(vertices * stride, 0);
    std::vector<uint32_t> indices(3 * triangles, 0);
    size_t at = 3;
    for (auto& b : positions) b = at < size ? data[at++] : 0;
    for (auto& i : indices) {
        uint8_t b = at < size ? data[at++] : 0;
        i = b < 250 ? b % (vertices + 2) : 0xffffffffu - b;  // mostly valid, some out of range
    }
    cpc_context ctx = nullptr;
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.engine = CPC_ENGINE_REFERENCE;
    o.threads = 1;
    if (cpc_context_create(&o, &ctx) != CPC_SUCCESS) std::abort();
    cpc_mesh_desc d;
    cpc_mesh_desc_init(&d);
    d.positions = positions.data();
    d.position_type = doubles ? CPC_SCALAR_FLOAT64 : CPC_SCALAR_FLOAT32;
    d.position_stride = stride;
    d.vertex_count = vertices;
    d.triangles = indices.data();
    d.triangle_count = triangles;
    cpc_mesh mesh = nullptr;
    if (cpc_mesh_create(ctx, &d, &mesh) == CPC_SUCCESS) {
        cpc_params p;
        cpc_params_init(&p);
        p.max_multipliers = 2000;
        cpc_field field = nullptr;
        if (cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS) {
            std::vector<float> q(vertices);
            cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, q.data(), vertices);
            for (float x : q)
                if (!std::isfinite(x) || x < 0) std::abort();
            cpc_field_destroy(&field);
        }
        cpc_mesh_destroy(&mesh);
    }
    cpc_context_destroy(&ctx);
    return 0;
}
