/*
 * fronts.cl - the device engine's kernels: multiplier counts and draws per
 * vertex, bounded delta-stepping fronts per multiplier, and the fixed-point
 * reduction of ln W f(d/r) into ln Q.  OpenCL C 1.2 with cl_khr_fp64 and
 * cl_khr_int64_base_atomics; compiled after cascade.cl and metric.cl
 * (included here when this file is built on its own with -I kernels).
 *
 * Tuned parameters arrive as #defines from the host:
 *   CPC_WORK_GROUP  work-items per work-group of the per-multiplier kernels
 */
#ifndef CPC_CASCADE_CL
#include "cascade.cl"
#endif
#ifndef CPC_METRIC_CL
#include "metric.cl"
#endif
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL FP_CONTRACT OFF

#ifndef CPC_WORK_GROUP
#define CPC_WORK_GROUP 64
#endif

#define CPC_EMPTY 0xffffffffu

/* Multipliers per vertex: counts[v] for internal vertex v, drawn by the
 * vertex's key (its input index, or its index in the whole mesh for a block)
 * so the texture does not depend on the internal order. */
__kernel void count_multipliers(const uint n, const ulong seed, const double density,
                                __global const double* areas, __global const uint* input_index,
                                __global uint* counts) {
    const uint v = get_global_id(0);
    if (v >= n) return;
    const double area = areas[v];
    counts[v] = area > 0.0 ? cpc_count_at(seed, input_index[v], density * area) : 0u;
}

/* Each multiplier's centre is kept as its seeds: up to three start vertices
 * (CPC_EMPTY where unused), their distances to the centre, and the centre. */
inline void cpc_store_seeds(const cpc_seeds* s, const uint m, __global uint* seed_vertex, __global float* seed_dist,
                            __global double* seed_point) {
    for (uint i = 0; i < 3; ++i) {
        seed_vertex[3 * m + i] = i < s->count ? s->vertex[i] : CPC_EMPTY;
        seed_dist[3 * m + i] = i < s->count ? s->dist[i] : 0.0f;
        seed_point[3 * m + i] = s->centre[i];
    }
}

inline void cpc_store_multiplier(const uint m, const float r, const float ir, const float lw, __global float* radius,
                                 __global float* inv_radius, __global float* log_w) {
    radius[m] = r;
    inv_radius[m] = ir;
    log_w[m] = lw;
}

inline void cpc_load_seeds(const uint m, __global const uint* seed_vertex, __global const float* seed_dist,
                           __global const double* seed_point, cpc_seeds* s) {
    s->count = seed_vertex[3 * m + 1] == CPC_EMPTY ? 1u : 3u;
    for (uint i = 0; i < 3; ++i) {
        s->vertex[i] = seed_vertex[3 * m + i];
        s->dist[i] = seed_dist[3 * m + i];
        s->centre[i] = seed_point[3 * m + i];
    }
}

/* The multipliers of each vertex, written at its offset of the prefix sum. */
__kernel void draw_multipliers(const uint n, const ulong seed, const double inv_l2, const double span,
                               const int law, __constant const double* law_p, __global const double* positions,
                               __global const uint* input_index, __global const uint* counts,
                               __global const uint* offsets, __global uint* seed_vertex, __global float* seed_dist,
                               __global double* seed_point, __global float* radius, __global float* inv_radius,
                               __global float* log_w) {
    const uint v = get_global_id(0);
    if (v >= n) return;
    const uint count = counts[v], first = offsets[v];
    cpc_seeds s;
    cpc_seeds_at_vertex(positions, v, &s);
    for (uint j = 0; j < count; ++j) {
        float r, ir, lw;
        cpc_multiplier_at(seed, input_index[v], j, inv_l2, span, law, law_p, &r, &ir, &lw);
        cpc_store_seeds(&s, first + j, seed_vertex, seed_dist, seed_point);
        cpc_store_multiplier(first + j, r, ir, lw, radius, inv_radius, log_w);
    }
}

/* Centres on the surface: multipliers per triangle, drawn by each triangle's
 * key (its input index, or its index in the whole mesh for a block), so the
 * draws match the reference's. */
__kernel void count_in_triangles(const uint t, const ulong seed, const double density,
                                 __global const double* triangle_areas, __global const uint* triangle_keys,
                                 __global uint* counts) {
    const uint i = get_global_id(0);
    if (i >= t) return;
    const double area = triangle_areas[i];
    counts[i] = area > 0.0 ? cpc_count_in_triangle(seed, triangle_keys[i], density * area) : 0u;
}

__kernel void draw_in_triangles(const uint t, const ulong seed, const double inv_l2, const double span, const int law,
                                __constant const double* law_p, __global const double* positions,
                                __global const uint* triangles, __global const uint* triangle_keys,
                                __global const uint* counts, __global const uint* offsets, __global uint* seed_vertex,
                                __global float* seed_dist, __global double* seed_point, __global float* radius,
                                __global float* inv_radius, __global float* log_w) {
    const uint i = get_global_id(0);
    if (i >= t) return;
    const uint count = counts[i], first = offsets[i];
    for (uint j = 0; j < count; ++j) {
        float r, ir, lw;
        double b1, b2;
        cpc_multiplier_in_triangle(seed, triangle_keys[i], j, inv_l2, span, law, law_p, &r, &ir, &lw, &b1, &b2);
        cpc_seeds s;
        cpc_seeds_in_triangle(positions, triangles[3 * i], triangles[3 * i + 1], triangles[3 * i + 2], b1, b2, &s);
        cpc_store_seeds(&s, first + j, seed_vertex, seed_dist, seed_point);
        cpc_store_multiplier(first + j, r, ir, lw, radius, inv_radius, log_w);
    }
}

/* Slot of vertex v in an open-addressing table of 2^log_capacity entries. */
inline uint cpc_slot(__global uint* keys, const uint v, const uint log_capacity, const uint mask) {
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
 * Scratch per work-item, 2^log_capacity entries each: keys (uint), dist
 * (float), relaxed_at (float), queued (uint: bit b set while in queue b),
 * queue0 and queue1 (uint, circular).
 */
__kernel __attribute__((reqd_work_group_size(CPC_WORK_GROUP, 1, 1)))
void fronts(const uint count, __global const uint* work, const uint log_capacity,
            __global const uint* row_offsets, __global const uint* neighbours,
            __global const float* edge_lengths, const float inv_delta, const int pattern,
            __global const uint* seed_vertex, __global const float* seed_dist, __global const float* radius,
            __global const float* inv_radius, __global const float* log_w, __global uint* scratch,
            __global uint* overflow,
            __global long* sums, __global ulong* updates) {
    const uint item = get_global_id(0);
    if (item >= count) return;
    const uint m = work[item];
    const uint capacity = 1u << log_capacity, mask = capacity - 1u;
    const uint limit = capacity - (capacity >> 2); /* load factor 3/4 */
    __global uint* keys = scratch + (ulong)item * 6u * capacity;
    __global float* dist = (__global float*)(keys + capacity);
    __global float* relaxed_at = (__global float*)(keys + 2u * capacity);
    __global uint* queued = keys + 3u * capacity;
    __global uint* queue0 = keys + 4u * capacity;
    __global uint* queue1 = keys + 5u * capacity;
    for (uint i = 0; i < capacity; ++i) keys[i] = CPC_EMPTY;

    const float r = radius[m];
    uint size = 0;
    uint head0 = 0, tail0 = 0, head1 = 0, tail1 = 0; /* queue b holds buckets of parity b */
    for (uint i = 0; i < 3; ++i) { /* the seeds, in bucket 0 or 1 (each is within an edge of the centre) */
        const uint v = seed_vertex[3 * m + i];
        const float d = seed_dist[3 * m + i];
        if (v == CPC_EMPTY || !(d < r)) continue;
        const uint s = cpc_slot(keys, v, log_capacity, mask);
        keys[s] = v;
        dist[s] = d;
        relaxed_at[s] = -1.0f;
        ++size;
        if ((int)(d * inv_delta) == 0) {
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
            const float nd = du + edge_lengths[e];
            if (!(nd < r)) continue;
            const uint v = neighbours[e];
            uint t = cpc_slot(keys, v, log_capacity, mask);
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
            int b = (int)(nd * inv_delta);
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
        atom_add(&sums[v], cpc_fixed_point(lw * cpc_pattern(pattern, dist[i] * ir)));
    }
    atom_add(updates, (ulong)size);
}

/*
 * The same fronts for devices with few, large cores (CPUs): each work-item
 * owns dense per-vertex state, so a lookup is an index, not a hash probe, and
 * a stamp (the multiplier's number) marks which entries belong to the current
 * front, so nothing is cleared between fronts.  Work-items take multipliers
 * from a shared counter; the sums do not depend on who takes which.
 *
 * Per work-item scratch (cpc_dense_words(n) uints): its own fixed-point sums
 * (n longs, so the adds need no atomics; merge_sums folds them), 8 bytes of
 * state per vertex (tag = stamp << 3 | relaxed << 2 | queued bits, and dist),
 * queue0 and queue1 (n + 1 uints each, circular) and the ball (n uints).
 * "relaxed" is set when the vertex's edges were relaxed at its current
 * distance; a popped vertex with it set is stale.
 */
inline ulong cpc_dense_words(const uint n) { return (7ul * n + 3ul) & ~1ul; }

typedef struct cpc_vertex_state {
    uint tag;
    float dist;
} cpc_vertex_state;

#define CPC_RELAXED 4u

__kernel void fronts_dense(const uint first, const uint last, __global uint* next, const uint stamp_base,
                           const uint n, __global const uint* row_offsets, __global const uint* neighbours,
                           __global const float* edge_lengths, const float inv_delta, const int pattern,
                           __global const uint* seed_vertex,
                           __global const float* seed_dist, __global const float* radius,
                           __global const float* inv_radius, __global const float* log_w, __global uint* scratch,
                           __global ulong* updates) {
    const uint cap = n + 1u; /* a queue holds each vertex at most once */
    __global uint* mine = scratch + get_global_id(0) * cpc_dense_words(n);
    __global long* sums = (__global long*)mine;
    __global cpc_vertex_state* state = (__global cpc_vertex_state*)(mine + 2ul * n);
    __global uint* queue0 = mine + 4ul * n;
    __global uint* queue1 = queue0 + cap;
    __global uint* ball = queue1 + cap;
    ulong my_updates = 0;
    for (;;) {
        const uint index = first + atomic_inc(next);
        if (index >= last) break;
        const uint m = index; /* multipliers are laid out along the Morton curve already */
        const uint stamp = (stamp_base + index) << 3;
        const float r = radius[m];
        uint size = 0, head0 = 0, tail0 = 0, head1 = 0, tail1 = 0;
        for (uint i = 0; i < 3; ++i) { /* the seeds, in bucket 0 or 1 */
            const uint v = seed_vertex[3 * m + i];
            const float d = seed_dist[3 * m + i];
            if (v == CPC_EMPTY || !(d < r)) continue;
            const uint b = (int)(d * inv_delta) == 0 ? 0u : 1u;
            state[v].tag = stamp | (1u << b);
            state[v].dist = d;
            ball[size++] = v;
            if (b == 0) queue0[tail0++] = v;
            else queue1[tail1++] = v;
        }
        int bucket = 0;
        while (head0 != tail0 || head1 != tail1) {
            const int parity = bucket & 1;
            if ((parity == 0 ? head0 == tail0 : head1 == tail1)) {
                bucket += 1;
                continue;
            }
            uint u;
            if (parity == 0) {
                u = queue0[head0];
                head0 = head0 + 1 == cap ? 0 : head0 + 1;
            } else {
                u = queue1[head1];
                head1 = head1 + 1 == cap ? 0 : head1 + 1;
            }
            const uint tag = state[u].tag & ~(1u << parity);
            if (tag & CPC_RELAXED) { /* stale: relaxed already at this distance */
                state[u].tag = tag;
                continue;
            }
            state[u].tag = tag | CPC_RELAXED;
            const float du = state[u].dist;
            const uint end = row_offsets[u + 1];
            for (uint e = row_offsets[u]; e < end; ++e) {
                const float nd = du + edge_lengths[e];
                if (!(nd < r)) continue;
                const uint v = neighbours[e];
                uint vt = state[v].tag;
                if ((vt & ~7u) != stamp) {
                    vt = stamp;
                    ball[size++] = v;
                } else if (nd < state[v].dist) {
                    vt &= ~CPC_RELAXED;
                } else {
                    continue;
                }
                state[v].dist = nd;
                int b = (int)(nd * inv_delta);
                b = b < bucket ? bucket : (b > bucket + 1 ? bucket + 1 : b);
                const uint bit = 1u << (b & 1);
                if (!(vt & bit)) {
                    vt |= bit;
                    if ((b & 1) == 0) {
                        queue0[tail0] = v;
                        tail0 = tail0 + 1 == cap ? 0 : tail0 + 1;
                    } else {
                        queue1[tail1] = v;
                        tail1 = tail1 + 1 == cap ? 0 : tail1 + 1;
                    }
                }
                state[v].tag = vt;
            }
        }
        const float lw = log_w[m], ir = inv_radius[m];
        if (pattern == KC_PATTERN_DISK) { /* f = 1: one rounding for the whole ball */
            const long c = cpc_fixed_point(lw);
            for (uint i = 0; i < size; ++i) sums[ball[i]] += c;
        } else {
            for (uint i = 0; i < size; ++i) {
                const uint v = ball[i];
                sums[v] += cpc_fixed_point(lw * cpc_pattern(pattern, state[v].dist * ir));
            }
        }
        my_updates += size;
    }
    atom_add(updates, my_updates);
}

/*
 * The fmm and euclidean fronts (metric.cl, the very code the reference runs),
 * one per multiplier, on workers with dense state like fronts_dense.  Per
 * worker (cpc_metric_words(n) uints): sums (n longs), carried sources (3n
 * doubles), heap keys (n ulongs), then stamps, dist, heap positions, heap
 * vertices, the ball and the chords (n uints each).
 */
inline ulong cpc_metric_words(const uint n) { return 16ul * n + 2ul; }

__kernel void fronts_metric(const uint first, const uint last, __global uint* next, const uint stamp_base,
                            const int metric, const uint n, __global const double* positions,
                            __global const uint* row_offsets, __global const uint* neighbours,
                            __global const uint* corner_offsets, __global const uint* corner_pairs,
                            __global const uint* tie, const int pattern,
                            __global const uint* seed_vertex,
                            __global const float* seed_dist, __global const double* seed_point,
                            __global const float* radius, __global const float* inv_radius, __global const float* log_w,
                            __global uint* scratch, __global ulong* updates) {
    __global uint* mine = scratch + get_global_id(0) * cpc_metric_words(n);
    __global long* sums = (__global long*)mine;
    __global double* src = (__global double*)(mine + 2ul * n);
    __global ulong* heap_key = (__global ulong*)(mine + 8ul * n);
    __global uint* stamps = mine + 10ul * n;
    __global float* dist = (__global float*)(mine + 11ul * n);
    __global int* pos = (__global int*)(mine + 12ul * n);
    __global uint* heap_vert = mine + 13ul * n;
    __global uint* ball = mine + 14ul * n;
    __global float* chord = (__global float*)(mine + 15ul * n);
    ulong my_updates = 0;
    for (;;) {
        const uint index = first + atomic_inc(next);
        if (index >= last) break;
        const uint m = index; /* multipliers are laid out along the Morton curve already */
        const uint stamp = stamp_base + index;
        cpc_seeds seeds;
        cpc_load_seeds(m, seed_vertex, seed_dist, seed_point, &seeds);
        const uint size =
            metric == KC_METRIC_FMM
                ? cpc_fmm_front(positions, corner_offsets, corner_pairs, tie, &seeds, radius[m], stamp, stamps, dist,
                                chord, pos, src, heap_key, heap_vert, ball)
                : cpc_euclidean_front(positions, row_offsets, neighbours, &seeds, radius[m], stamp, stamps, dist, ball);
        const float lw = log_w[m], ir = inv_radius[m];
        for (uint i = 0; i < size; ++i) {
            const uint v = ball[i];
            sums[v] += cpc_fixed_point(lw * cpc_pattern(pattern, dist[v] * ir));
        }
        my_updates += size;
    }
    atom_add(updates, my_updates);
}

/* sums[v] = the workers' sums of vertex v (workers `words` uints apart), which
 * are reset for the next synthesis. */
__kernel void merge_sums(const uint n, const uint workers, const ulong words, __global uint* scratch,
                         __global long* sums) {
    const uint v = get_global_id(0);
    if (v >= n) return;
    long total = 0;
    for (uint w = 0; w < workers; ++w) {
        __global long* theirs = (__global long*)(scratch + w * words);
        total += theirs[v];
        theirs[v] = 0;
    }
    sums[v] = total;
}
