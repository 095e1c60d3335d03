/* SPDX-License-Identifier: Apache-2.0 */
/* Compiled as strict C99 with -pedantic -Werror: the public header must be
 * usable from C.  Runs the README's example path end to end. */
#include <cpc.h>
#include <stdio.h>

int main(void) {
    cpc_context ctx = NULL;
    cpc_mesh mesh = NULL;
    cpc_field field = NULL;
    cpc_params params;
    cpc_field_stats stats;
    size_t n = 0;
    float values[16];
    if (cpc_version_number() != CPC_VERSION_NUMBER) return 1;
    if (cpc_context_create(NULL, &ctx) != CPC_SUCCESS) return 2;
    if (cpc_mesh_create_grid(ctx, 1.0, 1.0, 40, 40, 0.2, 1, 7u, &mesh) != CPC_SUCCESS) return 3;
    cpc_params_init(&params);
    params.seed = 42u;
    if (cpc_field_synthesize(ctx, mesh, &params, &field) != CPC_SUCCESS) return 4;
    if (cpc_field_get_vertex_count(field, &n) != CPC_SUCCESS || n != 41u * 41u) return 5;
    if (cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, values, 16) != CPC_ERROR_BUFFER_TOO_SMALL) return 6;
    cpc_field_stats_init(&stats);
    if (cpc_field_get_stats(field, CPC_QUANTITY_Q, &stats) != CPC_SUCCESS || !(stats.min > 0.0)) return 7;
    {
        /* The grid has uvs: baked through its own atlas. */
        cpc_atlas atlas = NULL;
        cpc_image image = NULL;
        cpc_atlas_options aopt;
        cpc_image_info info;
        cpc_atlas_options_init(&aopt);
        aopt.uv_source = CPC_UV_MESH;
        aopt.resolution = 64;
        if (cpc_atlas_create(ctx, mesh, &aopt, &atlas) != CPC_SUCCESS) return 9;
        if (cpc_image_bake(ctx, field, atlas, NULL, &image) != CPC_SUCCESS) return 10;
        cpc_image_info_init(&info);
        if (cpc_image_get_info(image, &info) != CPC_SUCCESS || info.width != 64 || info.covered_texels != 64u * 64u)
            return 11;
        cpc_image_destroy(&image);
        cpc_atlas_destroy(&atlas);
    }
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    if (ctx != NULL || mesh != NULL || field != NULL) return 8;
    printf("ok\n");
    return 0;
}
