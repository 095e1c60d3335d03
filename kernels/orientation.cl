// SPDX-License-Identifier: Apache-2.0
/*
 * orientation.cl - oriented patterns' discrete exponential map (Schmidt,
 * Grimm and Wyvill 2006), shared by both engines like metric.cl (OpenCL C 1.2
 * with cl_khr_fp64, and C++17 through src/util/kernel_code.hpp).
 *
 * Given a front's ball: sort it by (front distance, input vertex index), a
 * heap sort, since the order is total; take the centre's frame from the
 * seeds; give each vertex in that order its tangent coordinates, the
 * 1/|edge|-weighted mean of the steps from its processed neighbours in its
 * row's order (the input's: the sums are order-dependent in floating point),
 * with the centre's axes rotated into each processed vertex's tangent plane.
 * Doubles with only + - * / and sqrt (correctly rounded on both sides) under
 * FP_CONTRACT OFF, so both engines get the same bits.
 *
 * Arrays a front has in another layout on each engine come with strides: a
 * vertex's distance at dist[dist_stride * v], an edge's far end and length at
 * to[edge_stride * e] and lengths[edge_stride * e].
 */
#ifndef CPC_ORIENTATION_CL
#define CPC_ORIENTATION_CL
#ifndef CPC_METRIC_CL
#include "metric.cl"
#endif

/* Always inlined on the device (see CPC_INLINE in fronts.cl). */
#ifdef __OPENCL_VERSION__
#define CPC_MAP_FN CPC_FN __attribute__((always_inline))
#define cpc_fabs(x) fabs(x)
#else
#define CPC_MAP_FN CPC_FN
#define cpc_fabs(x) std::fabs(x)
#endif

typedef struct cpc_v3 {
    double x, y, z;
} cpc_v3;

CPC_MAP_FN cpc_v3 cpc_v3_at(CPC_GLOBAL const double* a, const uint i) {
    cpc_v3 r = {a[3ul * i], a[3ul * i + 1], a[3ul * i + 2]};
    return r;
}
CPC_MAP_FN cpc_v3 cpc_v3_sub(const cpc_v3 a, const cpc_v3 b) {
    cpc_v3 r = {a.x - b.x, a.y - b.y, a.z - b.z};
    return r;
}
CPC_MAP_FN cpc_v3 cpc_v3_add(const cpc_v3 a, const cpc_v3 b) {
    cpc_v3 r = {a.x + b.x, a.y + b.y, a.z + b.z};
    return r;
}
CPC_MAP_FN cpc_v3 cpc_v3_scale(const double s, const cpc_v3 a) {
    cpc_v3 r = {s * a.x, s * a.y, s * a.z};
    return r;
}
CPC_MAP_FN double cpc_v3_dot(const cpc_v3 a, const cpc_v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
CPC_MAP_FN cpc_v3 cpc_v3_cross(const cpc_v3 a, const cpc_v3 b) {
    cpc_v3 r = {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    return r;
}
CPC_MAP_FN double cpc_v3_norm(const cpc_v3 a) { return cpc_sqrt(cpc_v3_dot(a, a)); }

/* util/vec3.hpp's any_perpendicular */
CPC_MAP_FN cpc_v3 cpc_any_perpendicular(const cpc_v3 n) {
    const double ax = cpc_fabs(n.x), ay = cpc_fabs(n.y), az = cpc_fabs(n.z);
    cpc_v3 axis = {0.0, 0.0, 1.0};
    if (ax <= ay && ax <= az) axis.x = 1.0, axis.z = 0.0;
    else if (ay <= az) axis.y = 1.0, axis.z = 0.0;
    const cpc_v3 t = cpc_v3_cross(n, axis);
    const double len = cpc_v3_norm(t);
    const cpc_v3 x = {1.0, 0.0, 0.0};
    return len > 0 ? cpc_v3_scale(1.0 / len, t) : x;
}

/* a minus its component along unit n, normalised; false where (relative to a) almost nothing is
 * left, so the direction would be noise. */
CPC_MAP_FN int cpc_tangent_direction(const cpc_v3 a, const cpc_v3 n, CPC_PRIVATE cpc_v3* out) {
    const cpc_v3 t = cpc_v3_sub(a, cpc_v3_scale(cpc_v3_dot(a, n), n));
    const double len = cpc_v3_norm(t), scale = cpc_v3_norm(a);
    if (!(len > 1e-6 * scale) || !(len > 0)) return 0;
    *out = cpc_v3_scale(1.0 / len, t);
    return 1;
}

/* The minimal rotation taking unit `from` onto unit `to`, applied to x (identity when they are
 * opposite, where no rotation is minimal). */
CPC_MAP_FN cpc_v3 cpc_rotate_between(const cpc_v3 from, const cpc_v3 to, const cpc_v3 x) {
    const double c = cpc_v3_dot(from, to);
    if (!(c > -1.0 + 1e-9)) return x;
    const cpc_v3 k = cpc_v3_cross(from, to);
    return cpc_v3_add(cpc_v3_add(cpc_v3_scale(c, x), cpc_v3_cross(k, x)), cpc_v3_scale(cpc_v3_dot(k, x) / (1.0 + c), k));
}

/* The centre's frame: normal and direction interpolated from the seeds (barycentric weights of
 * the centre in its triangle), the directions' signs aligned with the heaviest seed's (they are
 * axes of an ellipse, their sign free). */
CPC_MAP_FN void cpc_centre_frame(const CPC_PRIVATE cpc_seeds* s, CPC_GLOBAL const double* positions,
                                 CPC_GLOBAL const double* directions, CPC_GLOBAL const double* normals,
                                 CPC_PRIVATE cpc_v3* normal, CPC_PRIVATE cpc_v3* e1, CPC_PRIVATE cpc_v3* e2) {
    const cpc_v3 centre = {s->centre[0], s->centre[1], s->centre[2]};
    double weight[3] = {1.0, 0.0, 0.0};
    if (s->count == 3) {
        const cpc_v3 p0 = cpc_v3_at(positions, s->vertex[0]);
        const cpc_v3 a = cpc_v3_sub(cpc_v3_at(positions, s->vertex[1]), p0);
        const cpc_v3 b = cpc_v3_sub(cpc_v3_at(positions, s->vertex[2]), p0);
        const cpc_v3 q = cpc_v3_sub(centre, p0);
        const double d00 = cpc_v3_dot(a, a), d01 = cpc_v3_dot(a, b), d11 = cpc_v3_dot(b, b);
        const double d20 = cpc_v3_dot(q, a), d21 = cpc_v3_dot(q, b);
        const double det = d00 * d11 - d01 * d01;
        if (det > 0) { /* each clamped at 0 */
            const double w1 = (d11 * d20 - d01 * d21) / det, w2 = (d00 * d21 - d01 * d20) / det;
            weight[1] = 0.0 < w1 ? w1 : 0.0;
            weight[2] = 0.0 < w2 ? w2 : 0.0;
            const double w0 = 1.0 - weight[1] - weight[2];
            weight[0] = 0.0 < w0 ? w0 : 0.0;
        }
    }
    uint heaviest = 0;
    for (uint i = 1; i < s->count; ++i)
        if (weight[i] > weight[heaviest]) heaviest = i;
    const cpc_v3 reference = cpc_v3_at(directions, s->vertex[heaviest]);
    cpc_v3 n = {0.0, 0.0, 0.0}, d = {0.0, 0.0, 0.0};
    for (uint i = 0; i < s->count; ++i) {
        const cpc_v3 di = cpc_v3_at(directions, s->vertex[i]);
        n = cpc_v3_add(n, cpc_v3_scale(weight[i], cpc_v3_at(normals, s->vertex[i])));
        d = cpc_v3_add(d, cpc_v3_scale(cpc_v3_dot(di, reference) < 0 ? -weight[i] : weight[i], di));
    }
    const double len = cpc_v3_norm(n);
    *normal = len > 0 ? cpc_v3_scale(1.0 / len, n) : cpc_any_perpendicular(reference);
    if (!cpc_tangent_direction(d, *normal, e1) && !cpc_tangent_direction(reference, *normal, e1))
        *e1 = cpc_any_perpendicular(*normal);
    *e2 = cpc_v3_cross(*normal, *e1);
}

/* Vertex a before b in the map's order: by distance, ties by input index (the vertex itself where
 * input_index is null). */
CPC_MAP_FN int cpc_map_before(const uint a, const uint b, CPC_GLOBAL const float* dist, const uint dist_stride,
                              CPC_GLOBAL const uint* input_index) {
    const float da = dist[(ulong)dist_stride * a], db = dist[(ulong)dist_stride * b];
    return da < db || (da == db && (input_index ? input_index[a] < input_index[b] : a < b));
}

CPC_MAP_FN void cpc_map_sift(CPC_GLOBAL uint* x, uint i, const uint size, CPC_GLOBAL const float* dist,
                             const uint dist_stride, CPC_GLOBAL const uint* input_index) {
    for (;;) {
        uint c = 2u * i + 1u;
        if (c >= size) return;
        if (c + 1u < size && cpc_map_before(x[c], x[c + 1u], dist, dist_stride, input_index)) ++c;
        if (!cpc_map_before(x[i], x[c], dist, dist_stride, input_index)) return;
        const uint t = x[i];
        x[i] = x[c];
        x[c] = t;
        i = c;
    }
}

/* The ball in the map's order (heap sort: the order is total, so any sort gives it). */
CPC_MAP_FN void cpc_map_sort(CPC_GLOBAL uint* ball, const uint size, CPC_GLOBAL const float* dist,
                             const uint dist_stride, CPC_GLOBAL const uint* input_index) {
    for (uint i = size / 2u; i > 0u; --i) cpc_map_sift(ball, i - 1u, size, dist, dist_stride, input_index);
    for (uint end = size; end > 1u; --end) {
        const uint t = ball[0];
        ball[0] = ball[end - 1u];
        ball[end - 1u] = t;
        cpc_map_sift(ball, 0u, end - 1u, dist, dist_stride, input_index);
    }
}

/* Where the exponential map keeps its state. */
typedef struct cpc_map_state {
    CPC_GLOBAL double* coords; /* along, across per slot */
    CPC_GLOBAL double* axes;   /* e1 then e2 carried into each slot's tangent plane */
    CPC_GLOBAL uint* slot;
    CPC_GLOBAL uint* done; /* == the front's stamp: processed */
} cpc_map_state;

/* The mesh as the map reads it. */
typedef struct cpc_map_mesh {
    CPC_GLOBAL const double* positions;
    CPC_GLOBAL const uint* row_offsets;
    CPC_GLOBAL const uint* to;        /* edge e's far end at to[edge_stride * e] */
    CPC_GLOBAL const float* lengths;  /* and its length at lengths[edge_stride * e] */
    uint edge_stride;
    CPC_GLOBAL const double* directions; /* unit tangent direction per vertex, 3 each */
    CPC_GLOBAL const double* normals;    /* unit normal per vertex (0 where none), 3 each */
} cpc_map_mesh;

/* v's coordinates as the 1/|edge|-weighted mean of the steps from its processed neighbours
 * (front st); false where none is processed.  A step projected on the neighbour's tangent
 * plane keeps the edge's length, so coordinates measure along the surface. */
CPC_MAP_FN int cpc_map_steps(const CPC_PRIVATE cpc_map_mesh* mesh, const uint v, const cpc_v3 p, const uint st,
                             const CPC_PRIVATE cpc_map_state* m, CPC_PRIVATE double* along_out,
                             CPC_PRIVATE double* across_out) {
    double a = 0, b = 0, total = 0;
    for (uint e = mesh->row_offsets[v]; e < mesh->row_offsets[v + 1]; ++e) {
        const uint w = mesh->to[(ulong)mesh->edge_stride * e];
        const float length = mesh->lengths[(ulong)mesh->edge_stride * e];
        if (m->done[w] != st || !(length > 0)) continue;
        const uint ws = m->slot[w];
        const cpc_v3 edge = cpc_v3_sub(p, cpc_v3_at(mesh->positions, w));
        const cpc_v3 a1 = cpc_v3_at(m->axes, 2u * ws), a2 = cpc_v3_at(m->axes, 2u * ws + 1u);
        const double along = cpc_v3_dot(edge, a1), across = cpc_v3_dot(edge, a2);
        const double projected = cpc_sqrt(along * along + across * across);
        const double scale = projected > 0 ? cpc_v3_norm(edge) / projected : 0.0;
        const double weight = 1.0 / (double)length;
        a += weight * (m->coords[2ul * ws] + scale * along);
        b += weight * (m->coords[2ul * ws + 1] + scale * across);
        total += weight;
    }
    if (!(total > 0)) return 0;
    *along_out = a / total;
    *across_out = b / total;
    return 1;
}

/* Tangent coordinates of the sorted ball, slot i for ball[i]; marks each vertex done in front st. */
CPC_MAP_FN void cpc_exponential_map(const CPC_PRIVATE cpc_seeds* s, CPC_GLOBAL const uint* ball, const uint size,
                                    const uint st, const CPC_PRIVATE cpc_map_mesh* mesh,
                                    const CPC_PRIVATE cpc_map_state* m) {
    cpc_v3 normal, e1, e2;
    cpc_centre_frame(s, mesh->positions, mesh->directions, mesh->normals, &normal, &e1, &e2);
    const cpc_v3 centre = {s->centre[0], s->centre[1], s->centre[2]};
    for (uint i = 0; i < size; ++i) {
        const uint v = ball[i];
        const cpc_v3 p = cpc_v3_at(mesh->positions, v);
        int seed = 0;
        for (uint k = 0; k < s->count; ++k) seed = seed || s->vertex[k] == v;
        double along, across;
        if (seed || !cpc_map_steps(mesh, v, p, st, m, &along, &across)) {
            /* a seed, or nothing processed beside it: straight onto the centre's plane */
            const cpc_v3 q = cpc_v3_sub(p, centre);
            along = cpc_v3_dot(q, e1);
            across = cpc_v3_dot(q, e2);
        }
        m->coords[2ul * i] = along;
        m->coords[2ul * i + 1] = across;
        /* the centre's axes carried into v's tangent plane, for the steps out of v */
        const cpc_v3 nv = cpc_v3_at(mesh->normals, v);
        const int tilted = cpc_v3_dot(nv, nv) > 0;
        const cpc_v3 x1 = tilted ? cpc_rotate_between(normal, nv, e1) : e1;
        const cpc_v3 x2 = tilted ? cpc_rotate_between(normal, nv, e2) : e2;
        CPC_GLOBAL double* ax = m->axes + 6ul * i;
        ax[0] = x1.x, ax[1] = x1.y, ax[2] = x1.z, ax[3] = x2.x, ax[4] = x2.y, ax[5] = x2.z;
        m->done[v] = st;
        m->slot[v] = i;
    }
}

/* The ellipse's radius at slot i's coordinates: rho < 1 inside (semi-axes r sqrt(a) along, r /
 * sqrt(a) across, ir = 1 / r). */
CPC_MAP_FN double cpc_ellipse_rho(const CPC_PRIVATE cpc_map_state* m, const uint i, const double anisotropy,
                                  const float ir) {
    const double along = m->coords[2ul * i], across = m->coords[2ul * i + 1];
    return cpc_sqrt(along * along / anisotropy + across * across * anisotropy) * (double)ir;
}

#undef cpc_fabs
#endif /* CPC_ORIENTATION_CL */
