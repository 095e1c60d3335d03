// SPDX-License-Identifier: Apache-2.0
/*
 * item.cl - one bounded front per work-item, for the table path's small balls
 * (most multipliers: the scales follow 1/r^3, so most balls hold a few dozen
 * vertices).  Compiled twice, after fronts.cl: with CPC_ITEM_PRIVATE defined
 * the front's table is a private array of CPC_PRIVATE_CAPACITY entries (a
 * power of two from the host) and the kernel is fronts_item_private; without
 * it, the table is in global scratch and the kernel is fronts_item_global;
 * that pass also builds fronts_item_metric, the fmm and euclidean fronts and
 * the oriented graph ones.
 */
#ifndef CPC_FRONTS_CL
#include "fronts.cl"
#endif

#ifdef CPC_ITEM_PRIVATE
#define CPC_IS __private
#define CPC_ITEM_NAME(name) name##_private
#ifndef CPC_PRIVATE_CAPACITY
#define CPC_PRIVATE_CAPACITY 64
#endif
#else
#define CPC_IS __global
#define CPC_ITEM_NAME(name) name##_global
#endif

#ifndef CPC_ITEM_SHARED
#define CPC_ITEM_SHARED
/* The bucket of distance d, kept within int range whatever the width. */
CPC_INLINE int cpc_bucket(const float d, const float inv_delta) { return (int)fmin(d * inv_delta, 1.0e9f); }
#endif

/* Slot of vertex v in an open-addressing table of 2^log_capacity entries. */
CPC_INLINE uint CPC_ITEM_NAME(cpc_slot)(CPC_IS uint* keys, const uint v, const uint log_capacity, const uint mask) {
    uint h = (v * 2654435761u) >> (32u - log_capacity);
    while (keys[h] != v && keys[h] != CPC_EMPTY) h = (h + 1u) & mask;
    return h;
}

/*
 * One bounded front per work-item (Meyer and Sanders' delta-stepping with
 * delta >= the longest edge, so every edge is light and only the current
 * bucket and the next one are ever live): vertices in bucket i are relaxed
 * until the bucket is empty (label-correcting), then bucket i + 1 becomes
 * current.  A popped vertex whose distance has not changed since it was last
 * relaxed is stale and skipped.  Only vertices with d < r enter the table, so
 * the table ends as the ball.  The distances are the least fixpoint of the
 * single-precision relaxations d(v) = min(d(u) + w(u,v)), the same as the
 * reference engine's Dijkstra.  A front that outgrows its table sets its
 * overflow flag and contributes nothing; the host reruns it in a larger class.
 *
 * The table, 2^log_capacity entries (at most CPC_PRIVATE_CAPACITY in private
 * memory) in 6 arrays: keys (uint), dist (float), relaxed_at (float), queued
 * (uint: bit b set while in queue b), queue0 and queue1 (uint, circular).
 */
__kernel __attribute__((reqd_work_group_size(CPC_WORK_GROUP, 1, 1)))
void CPC_ITEM_NAME(fronts_item)(const uint count, __global const uint* work, const uint log_capacity,
                                __global const uint* row_offsets, __global const cpc_edge* adjacency,
                                const float inv_delta, const int pattern, __global const uint* seed_vertex,
                                __global const float* seed_dist, __global const float* radius,
                                __global const float* inv_radius, __global const float* log_w, __global uint* scratch,
                                __global uint* overflow, __global long* sums, __global ulong* updates) {
    const uint item = get_global_id(0);
    if (item >= count) return;
    const uint m = work[item];
    const uint capacity = 1u << log_capacity, mask = capacity - 1u;
    const uint limit = capacity - (capacity >> 2); /* load factor 3/4 */
#ifdef CPC_ITEM_PRIVATE
    uint table[6 * CPC_PRIVATE_CAPACITY];
    uint* keys = table;
#else
    __global uint* keys = scratch + (ulong)item * 6u * capacity;
#endif
    CPC_IS float* dist = (CPC_IS float*)(keys + capacity);
    CPC_IS float* relaxed_at = (CPC_IS float*)(keys + 2u * capacity);
    CPC_IS uint* queued = keys + 3u * capacity;
    CPC_IS uint* queue0 = keys + 4u * capacity;
    CPC_IS uint* queue1 = keys + 5u * capacity;
    for (uint i = 0; i < capacity; ++i) keys[i] = CPC_EMPTY;

    const float r = radius[m];
    uint size = 0;
    uint head0 = 0, tail0 = 0, head1 = 0, tail1 = 0; /* queue b holds buckets of parity b */
    for (uint i = 0; i < 3; ++i) { /* the seeds, in bucket 0 or 1 (each is within an edge of the centre) */
        const uint v = seed_vertex[3ul * m + i];
        const float d = seed_dist[3ul * m + i];
        if (v == CPC_EMPTY || !(d < r)) continue;
        const uint s = CPC_ITEM_NAME(cpc_slot)(keys, v, log_capacity, mask);
        keys[s] = v;
        dist[s] = d;
        relaxed_at[s] = -1.0f;
        ++size;
        if (cpc_bucket(d, inv_delta) == 0) {
            queued[s] = 1u;
            queue0[tail0++ & mask] = s;
        } else {
            queued[s] = 2u;
            queue1[tail1++ & mask] = s;
        }
    }
    int bucket = 0;
    int failed = 0;
    while (!failed && (head0 != tail0 || head1 != tail1)) {
        const int parity = bucket & 1;
        if ((parity == 0 ? head0 == tail0 : head1 == tail1)) { /* current bucket done */
            bucket += 1;
            continue;
        }
        uint u;
        if (parity == 0) u = queue0[head0++ & mask];
        else u = queue1[head1++ & mask];
        queued[u] &= ~(1u << parity);
        const float du = dist[u];
        if (du == relaxed_at[u]) continue; /* stale */
        relaxed_at[u] = du;
        const uint vu = keys[u];
        const uint end = row_offsets[vu + 1];
        for (uint e = row_offsets[vu]; e < end; ++e) {
            const cpc_edge edge = adjacency[e];
            const float nd = du + edge.length;
            if (!(nd < r)) continue;
            const uint v = edge.to;
            uint t = CPC_ITEM_NAME(cpc_slot)(keys, v, log_capacity, mask);
            if (keys[t] == CPC_EMPTY) {
                if (size >= limit) {
                    failed = 1;
                    break;
                }
                ++size;
                keys[t] = v;
                dist[t] = nd;
                relaxed_at[t] = -1.0f;
                queued[t] = 0u;
            } else if (nd < dist[t]) {
                dist[t] = nd;
            } else {
                continue;
            }
            int b = cpc_bucket(nd, inv_delta);
            b = b < bucket ? bucket : (b > bucket + 1 ? bucket + 1 : b);
            const uint bit = 1u << (b & 1);
            if (!(queued[t] & bit)) {
                queued[t] |= bit;
                if ((b & 1) == 0) queue0[tail0++ & mask] = t;
                else queue1[tail1++ & mask] = t;
            }
        }
    }
    if (failed) {
        overflow[item] = 1u;
        return;
    }
    overflow[item] = 0u;
    const float lw = log_w[m], ir = inv_radius[m];
    for (uint i = 0; i < capacity; ++i) {
        const uint v = keys[i];
        if (v == CPC_EMPTY) continue;
        cpc_atomic_add64(&sums[v], cpc_fixed_point(lw * cpc_pattern(pattern, dist[i] * ir)));
    }
    cpc_atomic_add64(updates, (ulong)size);
}

#ifndef CPC_ITEM_PRIVATE
/*
 * fmm and euclidean fronts, one per work-item.  Their updates (metric.cl, the
 * reference's own code) keep state per vertex of the mesh, for which a table
 * cannot stand in, so each work-item is a worker holding that state for the
 * whole mesh, stamped (valid where stamps[v] is the worker's current front:
 * nothing is cleared between fronts).  Workers take items (item k is
 * order[k], or k where order is null), CPC_ITEM_GRAB at a time, from a shared
 * counter and draw their multipliers on the spot; a front is the reference's
 * whichever worker runs it, and its fixed-point sums are added atomically, so
 * the texture does not depend on who takes what.  Per worker
 * (cpc_item_metric_words(n) uints): carried sources (3n doubles), the near
 * queue, the far pile, stamps, dist, queue flags, the ball and the chords (n
 * uints each), the beams' limits (4n floats), the second windows' distances (n floats), sources
 * (3n doubles) and limits (4n floats), and the last stamp (two uints);
 * delta is the fmm fronts' bucket width; item_params, item_rows and curved as for
 * fronts_dense (maps, the curvature density).  The first launch (fresh) clears the stamps; the rest is
 * written before it is read.  directions (null: round patterns), normals and input_index orient
 * the patterns into ellipses as on fronts_dense (cpc_oriented_add); the map's state then follows
 * from 30n (cpc_item_oriented_words): tangent coordinates (2n doubles), the centre's axes carried
 * into each slot (6n doubles), slots and processed marks (n uints each), the marks cleared with the
 * stamps.  Oriented graph patterns run here too (metric 0; the graph tables have no room for the
 * map): cpc_graph_front on `rows` (the dense kernel's, delta its bucket width) with its state (8
 * bytes a vertex), near queue (cpc_dense_queue(n) entries), far pile and ball (n uints each, and
 * one more) in the first 6n + 1 words, set up by the first launch and reset by each front, then
 * the map's 18n as for the other metrics.  totals[0] counts vertex updates, totals[1] multipliers.
 */
#define CPC_ITEM_GRAB 4u
/* Even, so that every worker's carried sources (doubles) are 8-byte aligned whatever n. */
CPC_INLINE ulong cpc_item_metric_words(const uint n) { return (28ul * n + 2ul + 1ul) & ~1ul; }
CPC_INLINE ulong cpc_item_oriented_words(const uint n) { return 48ul * n; }

__kernel __attribute__((reqd_work_group_size(CPC_WORK_GROUP, 1, 1)))
void fronts_item_metric(const uint workers, const int fresh, const uint first, const uint last, __global uint* next,
                        const int metric,
                        const uint n, const int surface, const ulong seed, const double inv_l2, const double span,
                        const int law, __constant const double* law_p, __global const uint* order,
                        __global const uint* counts, __global const uint* keys, __global const double* positions,
                        __global const uint* triangles, __global const uint* row_offsets,
                        __global const cpc_edge* adjacency, __global const cpc_edge* rows,
                        __global const uint* corner_offsets,
                        __global const uint* corner_pairs, __global const float* corner_angles,
                        const float delta, const int pattern, __global const double* item_params,
                        __global const uint* item_rows, const int curved, __global const uint* input_index,
                        __global const double* directions, __global const double* normals, const double anisotropy,
                        const double sqrt_anisotropy, __global uint* scratch, __global long* sums,
                        __global ulong* totals) {
    if (get_global_id(0) >= workers) return;
    const int oriented = directions != 0;
    __global uint* mine =
        scratch + get_global_id(0) * (oriented ? cpc_item_oriented_words(n) : cpc_item_metric_words(n));
    __global double* src = (__global double*)mine;
    __global uint* near = mine + 6ul * n;
    __global uint* far = mine + 7ul * n;
    __global uint* stamps = mine + 8ul * n;
    __global float* dist = (__global float*)(mine + 9ul * n);
    __global int* flags = (__global int*)(mine + 10ul * n);
    __global uint* ball = mine + 11ul * n;
    __global float* chord = (__global float*)(mine + 12ul * n);
    __global float* limits = (__global float*)(mine + 13ul * n);
    __global float* dist2 = (__global float*)(mine + 17ul * n);
    __global double* src2 = (__global double*)(mine + 18ul * n);
    __global float* limits2 = (__global float*)(mine + 24ul * n);
    /* the corner tables exist for fmm only (the euclidean fronts get null buffers) */
    __global const float* fans = metric == KC_METRIC_FMM ? corner_angles + 4ul * corner_offsets[n] : corner_angles;
    __global uint* last_stamp = mine + 28ul * n;
    /* graph (oriented) */
    const int graph = metric == KC_METRIC_GRAPH;
    const ulong queue = cpc_dense_queue(n);
    __global cpc_vertex_state* state = (__global cpc_vertex_state*)mine;
    __global uint* graph_near = mine + 2ul * n;
    __global uint* graph_far = mine + 4ul * n;
    __global uint* graph_ball = mine + 5ul * n;
    __global uint* front_ball = graph ? graph_ball : ball;
    /* a vertex's front distance: front_dist[stride * v] */
    __global const float* front_dist = graph ? &state->dist : dist;
    const uint stride = graph ? 2u : 1u;
    cpc_map_state map; /* oriented */
    map.coords = (__global double*)(mine + 30ul * n);
    map.axes = (__global double*)(mine + 34ul * n);
    map.slot = mine + 46ul * n;
    map.done = mine + 47ul * n;
    const cpc_map_mesh map_mesh = {positions, row_offsets, (__global const uint*)adjacency,
                                   (__global const float*)adjacency + 1, 2u, directions, normals};
    if (fresh) {
        for (uint v = 0; v < n; ++v) stamps[v] = 0u;
        if (oriented)
            for (uint v = 0; v < n; ++v) map.done[v] = 0u;
        if (graph) /* no vertex in a front yet */
            for (uint v = 0; v < n; ++v) state[v] = (cpc_vertex_state){0u, INFINITY};
        *last_stamp = 0u;
    }
    uint stamp = *last_stamp; /* fewer than 2^31 multipliers: it never wraps */
    ulong my_updates = 0, my_multipliers = 0;
    cpc_item_draw d;
    cpc_cascade_draw(&d, inv_l2, span, law, law_p);
    for (;;) {
        const uint begin = first + atomic_add(next, CPC_ITEM_GRAB);
        if (begin >= last) break;
        const uint end = last - begin < CPC_ITEM_GRAB ? last : begin + CPC_ITEM_GRAB;
        for (uint k = begin; k < end; ++k) {
            const uint item = order ? order[k] : k;
            const uint count = counts[item];
            if (count == 0) continue;
            __global const double* own = cpc_own_draw(item_params, item_rows, item, &d); /* maps, curvature */
            for (uint j = 0; j < count; ++j) {
                cpc_seeds s;
                float r, ir, lw;
                cpc_draw_multiplier(surface, item, j, seed, &d, positions, triangles, keys, &s, &r, &ir, &lw);
                if (!cpc_kept(curved, own, seed, keys[item], j, r)) continue;
                ++stamp;
                const float reach = oriented ? (float)((double)r * sqrt_anisotropy) : r;
                const uint size =
                    graph ? cpc_graph_front(&s, reach, rows, delta, state, graph_near, (uint)(queue - 1u), graph_far,
                                            graph_ball, sums)
                    : metric == KC_METRIC_FMM
                        ? cpc_fmm_front(positions, corner_offsets, corner_pairs, corner_angles, fans, n, &s, reach,
                                        delta, stamp, stamps, dist, chord, flags, src, limits, dist2, src2, limits2,
                                        near, far, ball)
                        : cpc_euclidean_front(positions, row_offsets, (__global const uint*)adjacency, 2u, &s, reach,
                                              stamp, stamps, dist, ball);
                uint reached = size;
                if (oriented)
                    reached = cpc_oriented_add(&s, front_ball, size, stamp, front_dist, stride, input_index, &map_mesh,
                                               &map, anisotropy, ir, lw, pattern, 1, sums);
                else
                    for (uint i = 0; i < size; ++i) {
                        const uint v = front_ball[i];
                        cpc_atomic_add64(&sums[v],
                                         cpc_fixed_point(lw * cpc_pattern(pattern, front_dist[stride * v] * ir)));
                    }
                if (graph) /* the ball's state reset for the next front */
                    for (uint i = 0; i < size; ++i) state[front_ball[i]] = (cpc_vertex_state){0u, INFINITY};
                my_updates += reached;
                my_multipliers += 1;
            }
        }
    }
    *last_stamp = stamp;
    cpc_atomic_add64(&totals[0], my_updates);
    cpc_atomic_add64(&totals[1], my_multipliers);
}
#endif /* !CPC_ITEM_PRIVATE */

#undef CPC_IS
#undef CPC_ITEM_NAME
