// SPDX-License-Identifier: Apache-2.0
/*
 * fronts.cl - the device engine's kernels: multiplier counts and draws per
 * vertex, bounded delta-stepping fronts per multiplier, and the fixed-point
 * reduction of ln W f(d/r) into ln Q.  OpenCL C 1.2 with cl_khr_fp64 (and
 * cl_khr_int64_base_atomics where the device has it); compiled after cascade.cl, metric.cl and
 * orientation.cl
 * (included here when this file is built on its own with -I kernels).
 *
 * Tuned parameters and the device's features arrive as #defines from the host:
 *   CPC_WORK_GROUP    work-items per work-group of the per-multiplier kernels
 *   CPC_DENSE_FRONTS  build fronts_dense and merge_sums (devices that run them: CPUs)
 *   CPC_INT64_ATOMICS the device has cl_khr_int64_base_atomics
 *   CPC_BIG_ENDIAN    the device is big-endian
 *   CPC_PREFETCH      cache hints in the dense fronts (CPU devices, whose compilers lower
 *                     __builtin_prefetch; a simulator or GPU driver may reject the intrinsic)
 */
#ifndef CPC_FRONTS_CL
#define CPC_FRONTS_CL
#ifndef CPC_CASCADE_CL
#include "cascade.cl"
#endif
#ifndef CPC_METRIC_CL
#include "metric.cl"
#endif
#ifndef CPC_ORIENTATION_CL
#include "orientation.cl"
#endif
#ifdef CPC_INT64_ATOMICS
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#endif
#pragma OPENCL FP_CONTRACT OFF

/* Helpers always inlined: under C99 rules a plain `inline` function has no definition to call
 * where a compiler declines to inline it, and PoCL 3.1's inliner crashes weighing some of them as
 * `static inline`. */
#define CPC_INLINE CPC_FN __attribute__((always_inline))

#ifndef CPC_WORK_GROUP
#define CPC_WORK_GROUP 64
#endif

/* 64-bit sums and counters added atomically: with the device's 64-bit atomics, else as two 32-bit
 * atomic adds, the high word taking the low word's carry.  Exact whatever the interleaving: each
 * wrap of the low word is seen by exactly one add, so the words end as the 64-bit sum (only the
 * final value is ever read). */
#ifdef CPC_INT64_ATOMICS
#define cpc_atomic_add64(p, x) atom_add((p), (x))
#else
#ifdef CPC_BIG_ENDIAN
#define CPC_LOW_WORD 1
#else
#define CPC_LOW_WORD 0
#endif
CPC_INLINE void cpc_add64_words(volatile __global uint* w, const ulong x) {
    const uint low = (uint)x, high = (uint)(x >> 32);
    const uint before = atomic_add(&w[CPC_LOW_WORD], low);
    const uint carry = (uint)(before + low < before);
    if (high + carry) atomic_add(&w[1 - CPC_LOW_WORD], high + carry);
}
#define cpc_atomic_add64(p, x) cpc_add64_words((volatile __global uint*)(p), (ulong)(x))
#endif

#define CPC_EMPTY 0xffffffffu

/* An edge of the CSR adjacency: its far end and its length, side by side so a
 * relaxation reads one cache line per row. */
typedef struct cpc_edge {
    uint to;
    float length;
} cpc_edge;

/* Multipliers per item: per internal vertex, drawn by the vertex's key (its
 * input index, or its index in the whole mesh for a block), so the texture
 * does not depend on the internal order; or, for centres on the surface, per
 * triangle, drawn by the triangle's key.
 *
 * Nine items in ten have none (a mean of about 0.1), and the first uniform of
 * the count's stream says so (cpc_poisson: u <= 1 - mean).  So each work-item
 * takes CPC_COUNT_LANES items and draws their first Philox blocks side by
 * side in vector registers (the same integer operations as cpc_philox, so the
 * same bits); only the items that may have some go through cpc_count. */
#define CPC_COUNT_LANES 8

CPC_INLINE uint8 cpc_first_words8(const ulong seed, uint8 x0, const uint purpose, uint8* second) {
    uint8 x1 = (uint8)(0u), x2 = (uint8)(purpose), x3 = (uint8)(0u);
    uint k0 = (uint)seed, k1 = (uint)(seed >> 32);
    for (int round = 0; round < 10; ++round) {
        const ulong8 p0 = (ulong8)(0xD2511F53ul) * convert_ulong8(x0);
        const ulong8 p1 = (ulong8)(0xCD9E8D57ul) * convert_ulong8(x2);
        const uint8 y0 = convert_uint8(p1 >> 32) ^ x1 ^ (uint8)(k0);
        const uint8 y2 = convert_uint8(p0 >> 32) ^ x3 ^ (uint8)(k1);
        x1 = convert_uint8(p1);
        x3 = convert_uint8(p0);
        x0 = y0;
        x2 = y2;
        k0 += 0x9E3779B9u;
        k1 += 0xBB67AE85u;
    }
    *second = x1;
    return x0;
}

__kernel void count_multipliers(const uint items, const int surface, const ulong seed, const double density,
                                __global const double* areas, __global const uint* keys, __global uint* counts) {
    const uint first = CPC_COUNT_LANES * get_global_id(0);
    if (first >= items) return;
    const uint purpose = surface ? CPC_STREAM_TRIANGLE_COUNT : CPC_STREAM_COUNT;
    double u[CPC_COUNT_LANES];
    if (items - first >= CPC_COUNT_LANES) {
        uint8 b1;
        const uint8 b0 = cpc_first_words8(seed, vload8(0, keys + first), purpose, &b1);
        const ulong8 bits = ((convert_ulong8(b0) << 32) | convert_ulong8(b1)) >> 12;
        vstore8((convert_double8(bits) + 0.5) * (1.0 / 4503599627370496.0), 0, u);
        for (uint i = 0; i < CPC_COUNT_LANES; ++i) { /* cpc_count, given the first uniform */
            const double area = areas[first + i], mean = density * area;
            counts[first + i] = !(area > 0.0) || !(mean > 0.0) ? 0u
                                : mean < 10.0 ? (uint)cpc_poisson_inversion(mean, u[i])
                                              : cpc_count(seed, keys[first + i], purpose, mean);
        }
        return;
    }
    for (uint i = first; i < items; ++i) {
        const double area = areas[i];
        counts[i] = !(area > 0.0) ? 0u : cpc_count(seed, keys[i], purpose, density * area);
    }
}

/* Where maps or the curvature density vary the process over the surface, an
 * item with multipliers has its own draw, row item_rows[item] of CPC_ITEM_WORDS
 * doubles (computed on the host as the reference computes them, its count
 * too): l^-2 and l^-2 - L^-2, the log-normal law's p[0] and p[1] (the
 * cascade's own for other laws), the curvature K and the density factor's
 * bound over [l, L]. */
#define CPC_ITEM_WORDS 6

/* What an item's multipliers are drawn from. */
typedef struct cpc_item_draw {
    double inv_l2, span;
    int law;
    double law_p[6];
} cpc_item_draw;

/* The cascade's own draw into d (through a pointer: Oclgrind cannot inline a struct returned
 * by value). */
CPC_INLINE void cpc_cascade_draw(cpc_item_draw* d, const double inv_l2, const double span, const int law,
                                 __constant const double* law_p) {
    d->inv_l2 = inv_l2;
    d->span = span;
    d->law = law;
    for (int i = 0; i < 6; ++i) d->law_p[i] = law_p[i];
}

/* The j-th multiplier of an item: its radius, 1/radius, ln W and its seeds. */
CPC_INLINE void cpc_draw_multiplier(const int surface, const uint item, const uint j, const ulong seed,
                                    const cpc_item_draw* d, __global const double* positions,
                                    __global const uint* triangles, __global const uint* keys, cpc_seeds* s, float* r,
                                    float* ir, float* lw) {
    if (surface) {
        double b1, b2;
        cpc_multiplier_in_triangle(seed, keys[item], j, d->inv_l2, d->span, d->law, d->law_p, r, ir, lw, &b1, &b2);
        cpc_seeds_in_triangle(positions, triangles[3 * item], triangles[3 * item + 1], triangles[3 * item + 2], b1, b2,
                              s);
    } else {
        cpc_multiplier_at(seed, keys[item], j, d->inv_l2, d->span, d->law, d->law_p, r, ir, lw);
        cpc_seeds_at_vertex(positions, item, s);
    }
}

/* Item `item`'s own draw into d where item_params has one (maps, the
 * curvature density); returns its row, or null. */
CPC_INLINE __global const double* cpc_own_draw(__global const double* item_params, __global const uint* item_rows,
                                               const uint item, cpc_item_draw* d) {
    if (!item_params) return 0;
    __global const double* own = item_params + CPC_ITEM_WORDS * (ulong)item_rows[item];
    d->inv_l2 = own[0];
    d->span = own[1];
    d->law_p[0] = own[2];
    d->law_p[1] = own[3];
    return own;
}

/* Cascade::keeps: candidate j of radius r kept with probability factor / bound (always
 * where not `curved`). */
CPC_INLINE int cpc_kept(const int curved, __global const double* own, const ulong seed, const uint key, const uint j,
                        const float r) {
    if (!curved) return 1;
    const double K = own[4], rd = (double)r;
    return cpc_thinning_uniform(seed, key, j) * own[5] < cpc_curvature_density_factor(K * rd * rd);
}

/* Each multiplier's centre is kept as its seeds: up to three start vertices
 * (CPC_EMPTY where unused), their distances to the centre, and the centre. */
__kernel void draw_multipliers(const uint items, const int surface, const ulong seed, const double inv_l2,
                               const double span, const int law, __constant const double* law_p,
                               __global const double* positions, __global const uint* triangles,
                               __global const uint* keys, __global const uint* counts, __global const uint* offsets,
                               __global uint* seed_vertex, __global float* seed_dist, __global float* radius,
                               __global float* inv_radius, __global float* log_w) {
    const uint i = get_global_id(0);
    if (i >= items) return;
    const uint count = counts[i], first = offsets[i];
    cpc_item_draw d;
    cpc_cascade_draw(&d, inv_l2, span, law, law_p);
    for (uint j = 0; j < count; ++j) {
        const uint m = first + j;
        cpc_seeds s;
        float r, ir, lw;
        cpc_draw_multiplier(surface, i, j, seed, &d, positions, triangles, keys, &s, &r, &ir, &lw);
        radius[m] = r;
        inv_radius[m] = ir;
        log_w[m] = lw;
        for (uint k = 0; k < 3; ++k) {
            seed_vertex[3ul * m + k] = k < s.count ? s.vertex[k] : CPC_EMPTY;
            seed_dist[3ul * m + k] = k < s.count ? s.dist[k] : 0.0f;
        }
    }
}

/* An oriented pattern on front st's ball (orientation.cl): sorted, mapped, and ln W f(rho) of the
 * ellipse's radius added where rho < 1 (atomically where `atomic`: sums shared among workers);
 * returns how many vertices that is.  A vertex's front distance is dist[dist_stride * v]. */
CPC_INLINE uint cpc_oriented_add(const cpc_seeds* s, __global uint* ball, const uint size, const uint st,
                                 __global const float* dist, const uint dist_stride, __global const uint* input_index,
                                 const cpc_map_mesh* mesh, const cpc_map_state* map, const double anisotropy,
                                 const float ir, const float lw, const int pattern, const int atomic,
                                 __global long* sums) {
    cpc_map_sort(ball, size, dist, dist_stride, input_index);
    cpc_exponential_map(s, ball, size, st, mesh, map);
    uint reached = 0;
    for (uint i = 0; i < size; ++i) {
        const double rho = cpc_ellipse_rho(map, i, anisotropy, ir);
        if (!(rho < 1.0)) continue;
        const long x = cpc_fixed_point(lw * cpc_pattern(pattern, (float)rho));
        if (atomic) cpc_atomic_add64(&sums[ball[i]], x);
        else sums[ball[i]] += x;
        ++reached;
    }
    return reached;
}

/*
 * Graph fronts: delta-stepping in its near-far form.  The near queue holds
 * the current bucket (distances below `limit`: the nearest waiting distance
 * plus delta, or r) and is relaxed in FIFO order until it is empty
 * (label-correcting); every vertex pushed beyond it, over a light edge or a
 * heavy one (longer than delta), waits in the far pile.  When the near queue
 * runs dry the bucket moves on to the nearest far distance and the far
 * vertices that fall in it join the near queue.  Whatever delta is, the
 * distances are the least fixpoint of the single-precision relaxations
 * d(v) = min(d(u) + w(u,v)), the reference's Dijkstra distances; delta only
 * trades re-relaxations (large) against bucket switches (small).
 *
 * The dense kernel's workers (CPUs) run them, and so do the table path's
 * workers for oriented graph patterns (fronts_item_metric, item.cl), with
 * the same state in a layout of their own.
 *
 * Per worker scratch (cpc_dense_words(n) uints): its own fixed-point sums (n
 * longs, so the adds need no atomics; merge_sums folds them), 8 bytes of
 * state per vertex (tag = in ball << 3 | relaxed << 2 | in far << 1 | in
 * near, and dist: infinite outside the current front, as every front resets
 * its ball), the
 * near queue (cpc_dense_queue(n) entries, circular: a power of two above n,
 * as it holds each vertex at most once), the far pile and the ball (n uints
 * each, and one more), and a flag: the state is initialised.
 */
CPC_INLINE ulong cpc_dense_queue(const uint n) {
    ulong q = 1;
    while (q <= n) q <<= 1;
    return q;
}
CPC_INLINE ulong cpc_dense_words(const uint n) { return ((6ul * n + cpc_dense_queue(n) + 2ul) & ~1ul) + 2ul; }

typedef struct cpc_vertex_state {
    uint tag;
    float dist;
} cpc_vertex_state;

#define CPC_NEAR 1u
#define CPC_FAR 2u
#define CPC_RELAXED 4u
#define CPC_IN_BALL 8u /* popped once: listed in the ball */

/*
 * The dense fronts' adjacency: CPC_ROW edges per vertex, a cache line, so a
 * row's place follows from the vertex alone and can be prefetched when the
 * vertex is queued.  Short rows are padded with edges of infinite length;
 * a vertex with more neighbours keeps CPC_ROW - 1 of them in its row and, in
 * the last slot, an edge of NaN length (neither is ever taken) whose `to` is
 * where the rest are, after all rows: their count, then the edges.
 */
#define CPC_ROW 8u

/* A hint, where the host asks for one and the compiler has it (OpenCL C's prefetch() is a
 * no-op on PoCL); otherwise nothing. */
#if defined(CPC_PREFETCH) && defined(__has_builtin)
#if __has_builtin(__builtin_prefetch)
#define cpc_prefetch(p) __builtin_prefetch(p)
#endif
#endif
#ifndef cpc_prefetch
#define cpc_prefetch(p)
#endif

typedef struct cpc_graph_walk {
    float r, limit;
    uint size, tail, far_size, mask;
} cpc_graph_walk;

CPC_INLINE void cpc_graph_relax(const cpc_edge edge, const float du, cpc_graph_walk* w,
                                __global cpc_vertex_state* state, __global uint* near, __global uint* far,
                                __global const cpc_edge* rows) {
    const float nd = du + edge.length;
    const uint v = edge.to;
    if (!(nd < w->limit)) {
        if (nd < w->r) { /* beyond the bucket: rare when delta is wide */
            const uint vt = state[v].tag;
            const float vd = state[v].dist;
            if (nd < vd) {
                state[v].dist = nd;
                state[v].tag = vt | CPC_FAR;
                if (!(vt & CPC_FAR)) far[w->far_size++] = v;
            }
        }
        return;
    }
    /* Without branches: which neighbours are new or improved follows no pattern a
     * predictor could learn, so everything is written and only counters advance. */
    const uint vt = state[v].tag;
    const float vd = state[v].dist;
    const uint take = nd < vd;
    state[v].tag = take ? (vt & ~CPC_RELAXED) | CPC_NEAR : vt;
    state[v].dist = take ? nd : vd;
    near[w->tail & w->mask] = v;
    w->tail += take & !(vt & CPC_NEAR);
    cpc_prefetch(rows + (ulong)v * CPC_ROW); /* popped later: its row is on the way */
}

/* One graph front from seeds s within radius r; returns the ball's size.
 * The caller resets the ball's state afterwards. */
CPC_INLINE uint cpc_graph_front(const cpc_seeds* s, const float r, __global const cpc_edge* rows, const float delta,
                                __global cpc_vertex_state* state, __global uint* near, const uint mask,
                                __global uint* far, __global uint* ball, __global long* sums) {
    cpc_graph_walk w = {r, fmin(r, delta), 0u, 0u, 0u, mask};
    uint head = 0;
    for (uint i = 0; i < s->count; ++i) {
        const uint v = s->vertex[i];
        const float d = s->dist[i];
        const float vd = state[v].dist;
        if (!(d < r) || !(d < vd)) continue;
        state[v].dist = d;
        const uint tag = state[v].tag;
        const uint flag = d < w.limit ? CPC_NEAR : CPC_FAR;
        if (!(tag & flag)) {
            if (flag == CPC_NEAR) near[w.tail++ & mask] = v;
            else far[w.far_size++] = v;
        }
        state[v].tag = tag | flag;
    }
    for (;;) {
        if (head == w.tail) { /* the bucket is settled: on to the nearest far one */
            if (w.far_size == 0) break;
            float nearest = INFINITY;
            for (uint i = 0; i < w.far_size; ++i) nearest = fmin(nearest, state[far[i]].dist);
            /* above nearest even where delta is below its rounding */
            w.limit = fmin(r, fmax(nearest + delta, nextafter(nearest, INFINITY)));
            uint kept = 0;
            for (uint i = 0; i < w.far_size; ++i) {
                const uint v = far[i];
                uint tag = state[v].tag;
                if (!(state[v].dist < w.limit)) {
                    far[kept++] = v;
                    continue;
                }
                tag &= ~CPC_FAR;
                if (!(tag & (CPC_RELAXED | CPC_NEAR))) { /* not relaxed at this distance yet, nor queued */
                    near[w.tail++ & mask] = v;
                    tag |= CPC_NEAR;
                }
                state[v].tag = tag;
            }
            w.far_size = kept;
            continue;
        }
        const uint u = near[head++ & mask];
        /* Every vertex of the ball is popped at least once: listed then, not per edge. */
        const uint tag = state[u].tag;
        state[u].tag = (tag & ~CPC_NEAR) | CPC_RELAXED | CPC_IN_BALL;
        ball[w.size] = u;
        w.size += !(tag & CPC_IN_BALL);
        cpc_prefetch(sums + u); /* for the ball's adds after the front */
        const float du = state[u].dist;
        __global const cpc_edge* row = rows + (ulong)u * CPC_ROW;
#pragma unroll
        for (uint k = 0; k < CPC_ROW; ++k) cpc_graph_relax(row[k], du, &w, state, near, far, rows);
        if (isnan(row[CPC_ROW - 1].length)) { /* a long row: the rest of it */
            __global const cpc_edge* rest = rows + row[CPC_ROW - 1].to;
            const uint count = rest[0].to;
            for (uint k = 1; k <= count; ++k) cpc_graph_relax(rest[k], du, &w, state, near, far, rows);
        }
    }
    return w.size;
}

#ifdef CPC_DENSE_FRONTS
/*
 * On devices with few, large cores (CPUs) a work-item is a worker that owns
 * dense per-vertex state, so a lookup is an index, not a hash probe.  Graph
 * fronts reset what they touched; the other metrics' fronts carry a stamp
 * (the worker's count of fronts) that marks which entries belong to the
 * current front, so nothing is cleared between them.  Workers take items
 * (vertices, or triangles for centres on the surface), CPC_GRAB at a time in
 * the order of the Morton curve, from a shared counter, and draw and run
 * their multipliers on the spot; the sums do not depend on who takes which.
 * Scratch per worker ends with two uints: its last stamp (or, for graph
 * fronts, whether its state is initialised), kept from one launch to the
 * next.
 */
#define CPC_GRAB 32u

/* The worker's next stamp; at `limit` (2^32 - 1 unless tuned) its marks
 * (`stride` uints apart) are cleared and the count starts again. */
CPC_INLINE uint cpc_next_stamp(uint* stamp, const uint limit, __global uint* marks, const uint stride, const uint n) {
    if (++*stamp >= limit) {
        for (uint v = 0; v < n; ++v) marks[(ulong)stride * v] = 0u;
        *stamp = 1u;
    }
    return *stamp;
}

/*
 * Oriented patterns (orientation.cl, the code the reference runs): the
 * metric's front out to r sqrt(a), its ball sorted by (distance, input
 * index), tangent coordinates carried vertex by vertex in that order by the
 * discrete exponential map, then the ellipse's pattern.  fmm and euclidean fronts of fronts_dense, given directions.  Per
 * worker scratch (cpc_oriented_words uints): the metric layout in its first
 * 30n + 2, then from 32n (doubles aligned whatever n) the tangent coordinates (2n doubles), the centre's
 * axes carried into each slot's tangent plane (6n doubles), each processed
 * vertex's slot and the front it was processed in (n uints each), and the
 * last stamp.
 */
CPC_INLINE ulong cpc_oriented_words(const uint n) { return 50ul * n + 2ul; }
/* Graph fronts' oriented patterns: the graph layout (cpc_dense_words), then from its last two
 * words the same 18n of the map, then the flag, which counts the fronts as a stamp does (the
 * processed marks' stamp, from 2 on: 1 is the state's being initialised). */
CPC_INLINE ulong cpc_graph_oriented_words(const uint n) { return cpc_dense_words(n) + 18ul * n; }

/*
 * The multipliers of items [first, last) (item k is order[k], or k where
 * order is null) and their fronts, on workers.  Metric 0 is the graph; fmm
 * and euclidean run the very code the reference runs (metric.cl), with their
 * own per worker state: sums (n longs), carried sources (3n doubles), then
 * the near queue, the far pile, stamps, dist, queue flags, the ball and the
 * chords (n uints each), the fmm beams' limits (4n floats), the second
 * windows' distances (n floats), sources (3n doubles) and limits (4n floats),
 * and the stamp (cpc_metric_words(n) uints).  delta is the bucket width of the metric's
 * fronts (graph or fmm).  item_params and item_rows (null for a process
 * that is one over the surface) give each item its own draw, and `curved`
 * thins its candidates to the curvature-adapted density as the reference
 * does.  directions (null: round patterns) and normals orient every
 * metric's patterns into ellipses (cpc_oriented_add), input_index breaking
 * the map's ties.
 * totals[0] counts vertex updates, totals[1] multipliers.
 */
/* Even, so that every worker's sums and doubles are 8-byte aligned whatever n. */
CPC_INLINE ulong cpc_metric_words(const uint n) { return (30ul * n + 2ul + 2ul + 1ul) & ~1ul; }

__kernel void fronts_dense(const uint first, const uint last, __global uint* next, const uint stamp_limit,
                           const int metric, const uint n, const int surface, const ulong seed, const double inv_l2,
                           const double span, const int law, __constant const double* law_p,
                           __global const uint* order, __global const uint* counts, __global const uint* keys,
                           __global const double* positions, __global const uint* triangles,
                           __global const uint* row_offsets, __global const cpc_edge* adjacency,
                           __global const cpc_edge* rows, const float delta,
                           __global const uint* corner_offsets, __global const uint* corner_pairs,
                           __global const float* corner_angles, const int pattern,
                           __global const double* item_params, __global const uint* item_rows, const int curved,
                           __global const uint* input_index, __global const double* directions,
                           __global const double* normals, const double anisotropy, const double sqrt_anisotropy,
                           __global uint* scratch, __global ulong* totals) {
    const int graph = metric == KC_METRIC_GRAPH, oriented = directions != 0;
    const ulong words = graph ? (oriented ? cpc_graph_oriented_words(n) : cpc_dense_words(n))
                              : oriented ? cpc_oriented_words(n) : cpc_metric_words(n);
    __global uint* mine = scratch + get_global_id(0) * words;
    __global long* sums = (__global long*)mine;
    /* graph */
    const ulong queue = cpc_dense_queue(n);
    __global cpc_vertex_state* state = (__global cpc_vertex_state*)(mine + 2ul * n);
    __global uint* near = mine + 4ul * n;
    __global uint* far = near + queue;
    __global uint* graph_ball = far + n;
    /* fmm and euclidean */
    __global double* src = (__global double*)(mine + 2ul * n);
    __global uint* fmm_near = mine + 8ul * n;
    __global uint* fmm_far = mine + 9ul * n;
    __global uint* stamps = mine + 10ul * n;
    __global float* dist = (__global float*)(mine + 11ul * n);
    __global int* flags = (__global int*)(mine + 12ul * n);
    __global uint* metric_ball = mine + 13ul * n;
    __global float* chord = (__global float*)(mine + 14ul * n);
    __global float* limits = (__global float*)(mine + 15ul * n);
    __global float* dist2 = (__global float*)(mine + 19ul * n);
    __global double* src2 = (__global double*)(mine + 20ul * n);
    __global float* limits2 = (__global float*)(mine + 26ul * n);
    cpc_map_state map; /* oriented */
    const ulong map_at = graph ? cpc_dense_words(n) - 2ul : 32ul * n;
    map.coords = (__global double*)(mine + map_at);
    map.axes = (__global double*)(mine + map_at + 4ul * n);
    map.slot = mine + map_at + 16ul * n;
    map.done = mine + map_at + 17ul * n;
    const cpc_map_mesh map_mesh = {positions, row_offsets, (__global const uint*)adjacency,
                                   (__global const float*)adjacency + 1, 2u, directions, normals};

    __global uint* last_stamp = mine + words - 2ul;
    uint stamp = *last_stamp;
    if (graph && stamp == 0u) { /* no vertex in a front yet: the state and the sums set up on the worker's thread */
        for (uint v = 0; v < n; ++v) {
            state[v] = (cpc_vertex_state){0u, INFINITY};
            sums[v] = 0;
        }
        stamp = 1u;
    }
    ulong my_updates = 0, my_multipliers = 0;
    cpc_item_draw d;
    cpc_cascade_draw(&d, inv_l2, span, law, law_p);
    for (;;) {
        const uint begin = first + atomic_add(next, CPC_GRAB);
        if (begin >= last) break;
        const uint end = last - begin < CPC_GRAB ? last : begin + CPC_GRAB;
        for (uint k = begin; k < end; ++k) {
            const uint item = order ? order[k] : k;
            const uint count = counts[item];
            if (count == 0) continue;
            __global const double* own = cpc_own_draw(item_params, item_rows, item, &d);
            for (uint j = 0; j < count; ++j) {
                cpc_seeds s;
                float r, ir, lw;
                cpc_draw_multiplier(surface, item, j, seed, &d, graph && !surface && !oriented ? 0 : positions,
                                    triangles, keys, &s, &r, &ir, &lw);
                if (!cpc_kept(curved, own, seed, keys[item], j, r)) continue;
                uint size;
                __global const uint* ball;
                const float reach = oriented ? (float)((double)r * sqrt_anisotropy) : r;
                if (graph) {
                    size = cpc_graph_front(&s, reach, rows, delta, state, near, (uint)(queue - 1), far, graph_ball,
                                           sums);
                    ball = graph_ball;
                    if (oriented) { /* the ball's state reset for the next front once it is mapped */
                        const uint st = cpc_next_stamp(&stamp, stamp_limit, map.done, 1u, n);
                        const uint reached = cpc_oriented_add(&s, graph_ball, size, st, &state->dist, 2u, input_index,
                                                              &map_mesh, &map, anisotropy, ir, lw, pattern, 0,
                                                              sums);
                        for (uint i = 0; i < size; ++i) state[graph_ball[i]] = (cpc_vertex_state){0u, INFINITY};
                        size = reached;
                    }
                } else {
                    const uint st = cpc_next_stamp(&stamp, stamp_limit, stamps, 1u, n);
                    if (oriented && st == 1u) /* the stamps started again: so do the processed marks */
                        for (uint v = 0; v < n; ++v) map.done[v] = 0u;
                    size = metric == KC_METRIC_FMM
                               ? cpc_fmm_front(positions, corner_offsets, corner_pairs, corner_angles,
                                               corner_angles + 4ul * corner_offsets[n], n, &s, reach, delta, st,
                                               stamps, dist, chord, flags, src, limits, dist2, src2, limits2, fmm_near,
                                               fmm_far, metric_ball)
                               : cpc_euclidean_front(positions, row_offsets, (__global const uint*)adjacency, 2u, &s,
                                                     reach, st, stamps, dist, metric_ball);
                    ball = metric_ball;
                    if (oriented)
                        size = cpc_oriented_add(&s, metric_ball, size, st, dist, 1u, input_index, &map_mesh, &map,
                                                anisotropy, ir, lw, pattern, 0, sums);
                }
                if (oriented) { /* added by cpc_oriented_add */
                } else if (graph) { /* the sums, and the ball's state reset for the next front */
                    const long c = cpc_fixed_point(lw); /* the disk's f = 1: one rounding for the whole ball */
                    for (uint i = 0; i < size; ++i) {
                        const uint v = ball[i];
                        sums[v] += pattern == KC_PATTERN_DISK
                                       ? c
                                       : cpc_fixed_point(lw * cpc_pattern(pattern, state[v].dist * ir));
                        state[v] = (cpc_vertex_state){0u, INFINITY};
                    }
                } else if (pattern == KC_PATTERN_DISK) {
                    const long c = cpc_fixed_point(lw);
                    for (uint i = 0; i < size; ++i) sums[ball[i]] += c;
                } else {
                    for (uint i = 0; i < size; ++i) {
                        const uint v = ball[i];
                        sums[v] += cpc_fixed_point(lw * cpc_pattern(pattern, dist[v] * ir));
                    }
                }
                my_updates += size;
                my_multipliers += 1;
            }
        }
    }
    *last_stamp = stamp;
    cpc_atomic_add64(&totals[0], my_updates);
    cpc_atomic_add64(&totals[1], my_multipliers);
}

/* sums[input_index[v]] = the workers' sums of vertex v (workers `words` uints
 * apart), which are reset for the next synthesis: the sums come back in the
 * input's order. */
__kernel void merge_sums(const uint n, const uint workers, const ulong words, __global const uint* input_index,
                         __global uint* scratch, __global long* sums) {
    const uint v = get_global_id(0);
    if (v >= n) return;
    long total = 0;
    for (uint w = 0; w < workers; ++w) {
        __global long* theirs = (__global long*)(scratch + w * words);
        total += theirs[v];
        theirs[v] = 0;
    }
    sums[input_index[v]] = total;
}
#endif /* CPC_DENSE_FRONTS */

#endif /* CPC_FRONTS_CL */
