/* SPDX-License-Identifier: Apache-2.0 */
/* Consumer check in C: synthesise on a built-in mesh, read Q back, check it. */
#include <cpc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int main(void) {
    cpc_context ctx = NULL;
    cpc_mesh mesh = NULL;
    cpc_field field = NULL;
    cpc_params params;
    size_t n = 0, i;
    float* q;
    double sum = 0.0;
    if (cpc_version_number() != CPC_VERSION_NUMBER) return 1;
    if (cpc_context_create(NULL, &ctx) != CPC_SUCCESS) return 2;
    if (cpc_mesh_create_icosphere(ctx, 1.0, 4, &mesh) != CPC_SUCCESS) return 3;
    cpc_params_init(&params);
    params.seed = 11;
    if (cpc_field_synthesize(ctx, mesh, &params, &field) != CPC_SUCCESS) {
        fprintf(stderr, "%s\n", cpc_last_error());
        return 4;
    }
    cpc_field_get_vertex_count(field, &n);
    q = malloc(n * sizeof *q);
    if (!q || cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, q, n) != CPC_SUCCESS) return 5;
    for (i = 0; i < n; ++i) {
        if (!(q[i] > 0.0f) || !isfinite(q[i])) return 6;
        sum += q[i];
    }
    free(q);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    printf("C consumer: %zu vertices, mean Q %.3f\n", n, sum / (double)n);
    return n == 2562 ? 0 : 7;
}
