// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: mesh files from arbitrary bytes, in each format, then a
// small synthesis on whatever loads.  Any crash, hang, leak or non-finite
// texture value is a failure.
#include <cpc.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const char* extensions[] = {".obj", ".ply", ".off", ".stl"};
    const std::string path = "/tmp/cpc-fuzz-" + std::to_string(getpid()) + extensions[data[0] % 4];
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.engine = CPC_ENGINE_REFERENCE;
    o.threads = 1;
    cpc_context ctx = nullptr;
    if (cpc_context_create(&o, &ctx) != CPC_SUCCESS) std::abort();
    cpc_mesh mesh = nullptr;
    if (cpc_mesh_load(ctx, path.c_str(), &mesh) == CPC_SUCCESS) {
        cpc_params p;
        cpc_params_init(&p);
        p.max_multipliers = 2000;  // keep each input fast
        cpc_field field = nullptr;
        if (cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS) {
            size_t n = 0;
            cpc_field_get_vertex_count(field, &n);
            std::vector<double> v(n);
            cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, v.data(), n);
            for (double x : v)
                if (!std::isfinite(x)) std::abort();
            cpc_field_destroy(&field);
        }
        cpc_mesh_destroy(&mesh);
    } else if (std::string(cpc_last_error()).empty()) {
        std::abort();  // a failure must say why
    }
    cpc_context_destroy(&ctx);
    std::remove(path.c_str());
    return 0;
}
