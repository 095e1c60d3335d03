// SPDX-License-Identifier: Apache-2.0
/*
 * metric.cl - the surface metrics' local updates, shared by both engines like
 * cascade.cl (OpenCL C 1.2 with cl_khr_fp64, and C++17 through
 * src/util/kernel_code.hpp).
 *
 * fmm: a front that carries, for each vertex, the position of its (virtual)
 * source unfolded into the plane of the triangle it was reached through, so
 * distances grow along straight lines across triangles rather than along
 * edges (the idea of Surazhsky et al. 2005's approximate algorithm, with a
 * fast-marching front).  To update x across triangle (u, w, x) from u, u's
 * source is rotated about u into the triangle's plane, keeping its distance
 * to u and its angle to the edge (u, w), on the far side of that edge from x;
 * the straight line from it to x must cross the edge (u, w) (the window),
 * which also handles obtuse triangles.  Otherwise x is reached along the
 * edge (u, x), its source placed behind u on the line from x through u.
 */
#ifndef CPC_METRIC_CL
#define CPC_METRIC_CL
#ifndef CPC_CASCADE_CL
#include "cascade.cl"
#endif

#define KC_METRIC_GRAPH 0
#define KC_METRIC_FMM 1
#define KC_METRIC_EUCLIDEAN 2

CPC_FN double cpc_dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

CPC_FN double cpc_norm3(const double* a) { return cpc_sqrt(cpc_dot3(a, a)); }

/* c ? a : b, selected on the bits: a compiler keeps no branch there (into which it
 * would otherwise sink the square root that only one side needs). */
CPC_FN float cpc_pick(const int c, const float a, const float b) {
    const uint m = 0u - (uint)(c != 0);
#ifdef __OPENCL_VERSION__
    return as_float((as_uint(a) & m) | (as_uint(b) & ~m));
#else
    uint ua, ub;
    std::memcpy(&ua, &a, sizeof ua);
    std::memcpy(&ub, &b, sizeof ub);
    const uint r = (ua & m) | (ub & ~m);
    float f;
    std::memcpy(&f, &r, sizeof f);
    return f;
#endif
}

/* Where x sees u's source through the window (u, w) of triangle (u, w, x):
 * in the triangle's plane with u at the origin and w at (el, 0), x sits at
 * (xa, xb), xb > 0, and u's source, rotated about u into the plane keeping its
 * distance to u and its angle to the edge, at (a, -b).  With E = w - u,
 * F = x - u and V = source - u: ee = E.E, ef = E.F, ev = E.V, vv = V.V and
 * h2 = ee ff - ef^2 = |E x F|^2 = (el xb)^2.  Returns whether the straight
 * line from there to x crosses the window (and the triangle is not
 * degenerate); w[0..4] = (a, b, el, xa, xb), scaled, for cpc_fmm_source, and
 * w[5] the squared distance, meaningful only when it crosses.  Arranged to
 * need two square roots and one division, and computed whole rather than
 * left early: whether the line crosses is irregular, a poor branch. */
CPC_FN int cpc_fmm_window(const double ee, const double ef, const double ev, const double vv, const double h2,
                          CPC_PRIVATE double* w) {
    const int valid = (ee > 0.0) & (h2 > 0.0);
    const double inv_ee = 1.0 / ee;
    const double xb2 = h2 * inv_ee, a2 = ev * ev * inv_ee;
    const double b2 = vv - a2 > 0.0 ? vv - a2 : 0.0;
    /* the segment from (a, -b) to (xa, xb) crosses the edge at a + b (xa - a) / (b + xb), in
     * [0, el]; with everything scaled by el: ev xb + b ef in [0, ee (b + xb)] */
    const double xb = cpc_sqrt(valid ? xb2 : 0.0), b = cpc_sqrt(b2);
    const double cross = ev * xb + b * ef;
    /* (xa - a)^2 + (xb + b)^2 with xa = ef / el and a = ev / el */
    const double dxa2 = (ef - ev) * (ef - ev) * inv_ee;
    w[0] = ev;
    w[1] = b;
    w[2] = inv_ee;
    w[3] = ef;
    w[4] = xb;
    w[5] = dxa2 + (xb + b) * (xb + b);
    return valid & !((cross < 0.0) | (cross > ee * (b + xb)));
}

/* The unfolded source of a successful cpc_fmm_window, in 3D: u + a e - b perp,
 * with e the unit edge and perp the in-plane unit normal to it towards x. */
CPC_FN void cpc_fmm_source(const double* pu, const double* E, const double* F, const double* w,
                           CPC_PRIVATE double* out) {
    const double ev = w[0], b = w[1], inv_ee = w[2], ef = w[3], xb = w[4];
    for (int k = 0; k < 3; ++k) {
        const double perp = (F[k] - ef * inv_ee * E[k]) / xb; /* (F - xa e) / xb */
        out[k] = pu[k] + ev * inv_ee * E[k] - b * perp;
    }
}

/* Straight-line distance between two points. */
CPC_FN double cpc_distance3(const double* p, const double* q) {
    double g[3];
    for (int k = 0; k < 3; ++k) g[k] = p[k] - q[k];
    return cpc_norm3(g);
}

/* ---- the fmm front, written once for both engines ------------------------- */

/* An indexed binary min-heap: each vertex is in it at most once (pos >= 0),
 * keyed by (distance bits << 32 | tie), unique keys, so both engines pop the
 * same vertices in the same order. */
/* Both sifts move the entry (k, v) through a hole rather than swapping at each
 * level: the same final arrangement as swapping, with half the writes. */
CPC_FN void cpc_heap_up(CPC_GLOBAL ulong* key, CPC_GLOBAL uint* vert, CPC_GLOBAL int* pos, uint i, ulong k, uint v) {
    while (i > 0) {
        const uint parent = (i - 1) / 2;
        if (key[parent] <= k) break;
        key[i] = key[parent];
        vert[i] = vert[parent];
        pos[vert[i]] = (int)i;
        i = parent;
    }
    key[i] = k;
    vert[i] = v;
    pos[v] = (int)i;
}

CPC_FN void cpc_heap_down(CPC_GLOBAL ulong* key, CPC_GLOBAL uint* vert, CPC_GLOBAL int* pos, uint i, uint size,
                          ulong k, uint v) {
    for (;;) {
        const uint l = 2 * i + 1, r = l + 1;
        if (l >= size) break;
        uint m = l;
        if (r < size) m += (uint)(key[r] < key[l]); /* r = l + 1 */
        if (!(key[m] < k)) break;
        key[i] = key[m];
        vert[i] = vert[m];
        pos[vert[i]] = (int)i;
        i = m;
    }
    key[i] = k;
    vert[i] = v;
    pos[v] = (int)i;
}

CPC_FN ulong cpc_heap_key(float d, uint tie) {
#ifdef __OPENCL_VERSION__
    const uint bits = as_uint(d);
#else
    uint bits;
    std::memcpy(&bits, &d, sizeof bits);
#endif
    return ((ulong)bits << 32) | (ulong)tie; /* d >= 0: its bits order like its value */
}

/*
 * A multiplier's centre: a point `centre` (3 doubles) and the vertices the
 * front starts from (its own vertex, or the three corners of the triangle it
 * lies in) with their straight-line distances to it.
 */
typedef struct cpc_seeds {
    uint count;
    uint vertex[3];
    float dist[3];
    double centre[3];
} cpc_seeds;

/* The seeds of a point (b1, b2) in triangle (v0, v1, v2). */
CPC_FN void cpc_seeds_in_triangle(CPC_GLOBAL const double* positions, uint v0, uint v1, uint v2, double b1, double b2,
                                  CPC_PRIVATE cpc_seeds* s) {
    const uint v[3] = {v0, v1, v2};
    double p[3][3];
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) p[i][k] = positions[3 * (ulong)v[i] + k];
    for (int k = 0; k < 3; ++k) s->centre[k] = p[0][k] + b1 * (p[1][k] - p[0][k]) + b2 * (p[2][k] - p[0][k]);
    s->count = 3;
    for (int i = 0; i < 3; ++i) {
        s->vertex[i] = v[i];
        s->dist[i] = (float)cpc_distance3(p[i], s->centre);
    }
}

/* The seeds of vertex v; positions may be null where the centre is not needed
 * (graph fronts), which spares a cache miss per multiplier. */
CPC_FN void cpc_seeds_at_vertex(CPC_GLOBAL const double* positions, uint v, CPC_PRIVATE cpc_seeds* s) {
    s->count = 1;
    s->vertex[0] = v;
    s->dist[0] = 0.0f;
    for (int k = 0; k < 3; ++k) s->centre[k] = positions ? positions[3 * (ulong)v + k] : 0.0;
}

/* Puts x in the heap at key, or lowers its key. */
CPC_FN void cpc_heap_offer(CPC_GLOBAL ulong* heap_key, CPC_GLOBAL uint* heap_vert, CPC_GLOBAL int* pos,
                           CPC_PRIVATE uint* heap, uint x, ulong key) {
    if (pos[x] < 0) {
        *heap += 1;
        cpc_heap_up(heap_key, heap_vert, pos, *heap - 1, key, x);
    } else {
        cpc_heap_up(heap_key, heap_vert, pos, (uint)pos[x], key, x);
    }
}

/*
 * Whether x, a corner of a triangle around u (distance du), may still improve.
 * First touched by this front, x is stamped and its chord to the centre ps
 * kept (float: every candidate is raised to it after rounding, which commutes
 * with the max): out of reach when the chord is (no surface path is shorter
 * than the straight line), which is marked by distance 0, so that it counts
 * as behind the front from then on; else not reached yet, marked by distance
 * `radius` (in the ball, distances are below it).
 */
CPC_FN int cpc_fmm_open(CPC_GLOBAL const double* positions, const double* ps, const float radius, const uint stamp,
                        CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist, CPC_GLOBAL float* chord, CPC_GLOBAL int* pos,
                        const float du, const uint x) {
    if (stamps[x] != stamp) {
        double px[3];
        for (int k = 0; k < 3; ++k) px[k] = positions[3 * (ulong)x + k];
        const float c = (float)cpc_distance3(px, ps);
        stamps[x] = stamp;
        pos[x] = -1;
        chord[x] = c;
        dist[x] = c < radius ? radius : 0.0f;
    }
    /* a vertex already as near the source as u is behind the front */
    return dist[x] > du;
}

/*
 * Offers x (F = px - pu) a distance through the window (u, w) of triangle
 * (u, w, x), E = pw - pu; ee, ef, ev, ff and h2 as cpc_fmm_window has them.
 * The candidate is the window's when the straight line crosses it, else the
 * edge's, raised to x's chord (unfolding across creases can otherwise cut
 * corners); x takes it if it is below x's distance so far (or the radius).
 */
CPC_FN void cpc_fmm_relax(CPC_GLOBAL const uint* tie, const float radius, CPC_GLOBAL float* dist,
                          CPC_GLOBAL const float* chord, CPC_GLOBAL int* pos, CPC_GLOBAL double* src,
                          CPC_GLOBAL ulong* heap_key, CPC_GLOBAL uint* heap_vert, CPC_GLOBAL uint* ball,
                          CPC_PRIVATE uint* size, CPC_PRIVATE uint* heap, const double* pu, const double du,
                          const uint x, const double* E, const double* F, const double ee, const double ef,
                          const double ev, const double ff, const double vv, const double h2) {
    double win[6];
    const int window = cpc_fmm_window(ee, ef, ev, vv, h2, win);
    /* both candidates, then one branch: which one applies is irregular too (du + 0 is du) */
    const double len = cpc_sqrt(ff), through = cpc_sqrt(win[5]);
    const float bound = dist[x], cx = chord[x]; /* bound: radius while x is not reached */
    const float rounded = cpc_pick(window, (float)through, (float)(du + len));
    /* raised to the chord after rounding, as good as before it: rounding is monotonic */
    const float nd = rounded < cx ? cx : rounded;
    if (!(nd < bound)) return;
    if (!(bound < radius)) ball[(*size)++] = x; /* reached for the first time */
    dist[x] = nd;
    double s_new[3];
    if (window) {
        cpc_fmm_source(pu, E, F, win, s_new);
    } else if (len > 0.0) { /* behind u on the line from x through u */
        const double t = du / len;
        for (int k = 0; k < 3; ++k) s_new[k] = pu[k] - F[k] * t;
    } else {
        for (int k = 0; k < 3; ++k) s_new[k] = pu[k];
    }
    for (int k = 0; k < 3; ++k) src[3 * (ulong)x + k] = s_new[k];
    cpc_heap_offer(heap_key, heap_vert, pos, heap, x, cpc_heap_key(nd, tie ? tie[x] : x));
}

/*
 * One bounded fmm front from the seeds.  Per-vertex state is valid where
 * stamps[v] == stamp (so nothing is cleared between fronts): dist, chord (to
 * the centre), pos (heap index or -1) and src (3 doubles, the carried source).
 * corner_pairs holds, for each triangle around u (in corner_offsets' ranges),
 * its other two corners (a, b) in the triangle's order after u.  `tie` orders
 * equal distances (the vertex's input index; null: the vertex itself).  Fills
 * ball[] with the vertices reached (distance < radius) and returns their
 * number.
 */
CPC_FN uint cpc_fmm_front(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* corner_offsets,
                          CPC_GLOBAL const uint* corner_pairs, CPC_GLOBAL const uint* tie,
                          const CPC_PRIVATE cpc_seeds* seeds, const float radius, const uint stamp,
                          CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist, CPC_GLOBAL float* chord, CPC_GLOBAL int* pos,
                          CPC_GLOBAL double* src, CPC_GLOBAL ulong* heap_key, CPC_GLOBAL uint* heap_vert,
                          CPC_GLOBAL uint* ball) {
    if (!(radius > 0.0f)) return 0;
    double ps[3];
    for (int k = 0; k < 3; ++k) ps[k] = seeds->centre[k];
    uint size = 0, heap = 0;
    for (uint i = 0; i < seeds->count; ++i) {
        const uint v = seeds->vertex[i];
        const float d = seeds->dist[i];
        if (!(d < radius)) continue;
        if (stamps[v] != stamp) {
            double pv[3];
            for (int k = 0; k < 3; ++k) pv[k] = positions[3 * (ulong)v + k];
            stamps[v] = stamp;
            pos[v] = -1;
            chord[v] = (float)cpc_distance3(pv, ps);
            ball[size++] = v;
        } else if (!(d < dist[v])) {
            continue;
        }
        dist[v] = d;
        for (int k = 0; k < 3; ++k) src[3 * (ulong)v + k] = ps[k];
        cpc_heap_offer(heap_key, heap_vert, pos, &heap, v, cpc_heap_key(d, tie ? tie[v] : v));
    }
    while (heap > 0) {
        const uint u = heap_vert[0];
        heap -= 1;
        pos[u] = -1;
        if (heap > 0) cpc_heap_down(heap_key, heap_vert, pos, 0, heap, heap_key[heap], heap_vert[heap]);
        const float du_f = dist[u];
        const double du = (double)du_f;
        double pu[3], V[3];
        for (int k = 0; k < 3; ++k) {
            pu[k] = positions[3 * (ulong)u + k];
            V[k] = src[3 * (ulong)u + k] - pu[k];
        }
        const double vv = cpc_dot3(V, V);
        for (uint c = corner_offsets[u]; c < corner_offsets[u + 1]; ++c) {
            const uint a = corner_pairs[2 * (ulong)c], b = corner_pairs[2 * (ulong)c + 1];
            /* b through the window (u, a) and a through (u, b): the same two edge vectors */
            const int to_b = cpc_fmm_open(positions, ps, radius, stamp, stamps, dist, chord, pos, du_f, b);
            const int to_a = cpc_fmm_open(positions, ps, radius, stamp, stamps, dist, chord, pos, du_f, a);
            if (!to_a && !to_b) continue;
            double A[3], B[3];
            for (int k = 0; k < 3; ++k) {
                A[k] = positions[3 * (ulong)a + k] - pu[k];
                B[k] = positions[3 * (ulong)b + k] - pu[k];
            }
            const double aa = cpc_dot3(A, A), bb = cpc_dot3(B, B), ab = cpc_dot3(A, B);
            const double h2 = aa * bb - ab * ab; /* the same with the roles swapped */
            if (to_b)
                cpc_fmm_relax(tie, radius, dist, chord, pos, src, heap_key, heap_vert, ball, &size, &heap, pu, du, b, A,
                              B, aa, ab, cpc_dot3(A, V), bb, vv, h2);
            if (to_a)
                cpc_fmm_relax(tie, radius, dist, chord, pos, src, heap_key, heap_vert, ball, &size, &heap, pu, du, a, B,
                              A, bb, ab, cpc_dot3(B, V), aa, vv, h2);
        }
    }
    return size;
}

/* One bounded euclidean front: breadth-first over the surface from the seeds,
 * through the vertices closer than radius (in a straight line) to the centre.
 * Edge e's neighbour is neighbours[stride * e] (2 where lengths are interleaved). */
CPC_FN uint cpc_euclidean_front(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* row_offsets,
                                CPC_GLOBAL const uint* neighbours, const uint stride, const CPC_PRIVATE cpc_seeds* seeds,
                                const float radius, const uint stamp, CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist,
                                CPC_GLOBAL uint* ball) {
    if (!(radius > 0.0f)) return 0;
    double ps[3];
    for (int k = 0; k < 3; ++k) ps[k] = seeds->centre[k];
    uint size = 0;
    for (uint i = 0; i < seeds->count; ++i) {
        const uint v = seeds->vertex[i];
        if (stamps[v] == stamp || !(seeds->dist[i] < radius)) continue;
        stamps[v] = stamp;
        dist[v] = seeds->dist[i];
        ball[size++] = v;
    }
    for (uint head = 0; head < size; ++head) {
        const uint u = ball[head];
        for (uint e = row_offsets[u]; e < row_offsets[u + 1]; ++e) {
            const uint v = neighbours[stride * e];
            if (stamps[v] == stamp) continue;
            double pv[3];
            for (int k = 0; k < 3; ++k) pv[k] = positions[3 * (ulong)v + k];
            const float d = (float)cpc_distance3(pv, ps);
            if (!(d < radius)) continue;
            stamps[v] = stamp;
            dist[v] = d;
            ball[size++] = v;
        }
    }
    return size;
}

#endif /* CPC_METRIC_CL */
