/* SPDX-License-Identifier: Apache-2.0 */
/* The C API's own answer for the Python tests: synthesises on a mesh file with a seed and
 * sigma on the reference engine, bakes it into an atlas, and writes ln Q per vertex (doubles),
 * ln Q per texel (floats) and the texels' colours (bytes) raw.
 * Usage: reference MESH SEED SIGMA THREADS RESOLUTION OUT_FIELD OUT_IMAGE OUT_COLOURS */
#include <stdio.h>
#include <stdlib.h>

#include "cpc.h"

#define CHECK(call)                                                      \
    do {                                                                 \
        if ((call) != CPC_SUCCESS) {                                     \
            fprintf(stderr, "%s: %s\n", #call, cpc_last_error());      \
            return 1;                                                    \
        }                                                                \
    } while (0)

static int write_all(const char* path, const void* data, size_t bytes) {
    FILE* f = fopen(path, "wb");
    if (!f || fwrite(data, 1, bytes, f) != bytes) return 1;
    return fclose(f) != 0;
}

int main(int argc, char** argv) {
    if (argc != 9) return 2;
    cpc_context_options co;
    cpc_context_options_init(&co);
    co.engine = CPC_ENGINE_REFERENCE;
    co.threads = atoi(argv[4]);
    cpc_context ctx;
    CHECK(cpc_context_create(&co, &ctx));
    cpc_mesh mesh;
    CHECK(cpc_mesh_load(ctx, argv[1], &mesh));
    cpc_params p;
    cpc_params_init(&p);
    p.seed = strtoull(argv[2], NULL, 10);
    p.sigma = atof(argv[3]);
    cpc_field field;
    CHECK(cpc_field_synthesize(ctx, mesh, &p, &field));
    size_t n;
    CHECK(cpc_field_get_vertex_count(field, &n));
    double* lnq = malloc(n * sizeof *lnq);
    CHECK(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, lnq, n));
    if (write_all(argv[6], lnq, n * sizeof *lnq)) return 1;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = atoi(argv[5]);
    cpc_atlas atlas;
    CHECK(cpc_atlas_create(ctx, mesh, &ao, &atlas));
    cpc_image image;
    CHECK(cpc_image_bake(ctx, field, atlas, NULL, &image));
    size_t texels = (size_t)ao.resolution * (size_t)ao.resolution;
    float* texel_lnq = malloc(texels * sizeof *texel_lnq);
    CHECK(cpc_image_get(image, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, texel_lnq, texels));
    if (write_all(argv[7], texel_lnq, texels * sizeof *texel_lnq)) return 1;
    unsigned char* rgb = malloc(3 * texels);
    CHECK(cpc_image_get_colors(image, NULL, rgb, 3 * texels));
    if (write_all(argv[8], rgb, 3 * texels)) return 1;
    free(lnq);
    free(texel_lnq);
    free(rgb);
    cpc_image_destroy(&image);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    return 0;
}
