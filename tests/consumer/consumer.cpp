// SPDX-License-Identifier: Apache-2.0
// Consumer check in C++: the same seed twice gives the same texture.
#include <cpc.h>

#include <cstdio>
#include <vector>

static std::vector<double> texture(cpc_context ctx, cpc_mesh mesh, uint64_t seed) {
    cpc_params params;
    cpc_params_init(&params);
    params.seed = seed;
    params.law = CPC_LAW_GAMMA;
    cpc_field field = nullptr;
    std::vector<double> out;
    if (cpc_field_synthesize(ctx, mesh, &params, &field) != CPC_SUCCESS) return out;
    size_t n = 0;
    cpc_field_get_vertex_count(field, &n);
    out.resize(n);
    cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, out.data(), n);
    cpc_field_destroy(&field);
    return out;
}

int main() {
    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    if (cpc_context_create(nullptr, &ctx) != CPC_SUCCESS) return 1;
    if (cpc_mesh_create_torus(ctx, 1.0, 0.3, 64, 24, &mesh) != CPC_SUCCESS) return 2;
    const std::vector<double> a = texture(ctx, mesh, 5), b = texture(ctx, mesh, 5), c = texture(ctx, mesh, 6);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    if (a.size() != 64 * 24 || a != b || a == c) return 3;
    std::printf("C++ consumer: %zu vertices, deterministic\n", a.size());
    return 0;
}
