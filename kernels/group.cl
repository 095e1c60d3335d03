// SPDX-License-Identifier: Apache-2.0
/*
 * group.cl - one bounded front per work-group, for the table path's medium
 * and large balls (devices of many small cores, where a single work-item
 * walking a ball of thousands of vertices would hold up its whole launch).
 * The group's work-items relax the current bucket's vertices together, in
 * rounds separated by barriers: near-far delta-stepping, synchronous.  A
 * vertex whose distance drops is queued once for the next round (or, beyond
 * the bucket, once in the far pile); a queued vertex whose distance has not
 * changed since it was last relaxed is skipped.  Distances are lowered with
 * atomic_min on their bits (non-negative floats order as their bits do), so
 * the result is the least fixpoint of the single-precision relaxations
 * whatever the interleaving: the reference's Dijkstra distances.
 *
 * Compiled twice, after fronts.cl: with CPC_GROUP_LOCAL defined the front's
 * table lives in local memory (CPC_LOCAL_CAPACITY entries, a power of two
 * from the host) and the kernel is fronts_group_local; without it, in global
 * scratch, and the kernel is fronts_group_global.
 *
 * A table of C = 2^log_capacity entries is 8 arrays of C uints: keys, dist
 * (float bits), relaxed (the distance a slot was last relaxed at), queued
 * (the round a slot is queued for), in_far, two round lists and the far pile.
 */
#ifndef CPC_FRONTS_CL
#include "fronts.cl"
#endif

#ifdef CPC_GROUP_LOCAL
#define CPC_GS __local
#define CPC_GROUP_NAME(name) name##_local
#ifndef CPC_LOCAL_CAPACITY
#define CPC_LOCAL_CAPACITY 1024
#endif
#else
#define CPC_GS __global
#define CPC_GROUP_NAME(name) name##_global
#endif

#ifndef CPC_GROUP_SHARED
#define CPC_GROUP_SHARED
#define CPC_INF_BITS 0x7f800000u
#define CPC_NO_BITS 0xffffffffu /* a NaN's bits: no distance has them */
/* The group's counters, in local memory. */
#define CPC_G_COUNT 0   /* entries in the round lists: [0] for even rounds, [1] for odd ones */
#define CPC_G_FAR 2     /* entries in the far pile */
#define CPC_G_KEPT 3    /* far entries kept at a bucket switch */
#define CPC_G_RESERVED 4 /* slots claimed or about to be: fewer than the capacity, so probes end */
#define CPC_G_FAILED 5   /* the table is full */
#define CPC_G_NEAREST 6  /* the nearest far distance (bits) */
#define CPC_G_CLAIMED 7  /* slots claimed: the ball so far */
#define CPC_G_WORDS 8
#endif

typedef struct CPC_GROUP_NAME(cpc_group_table) {
    volatile CPC_GS uint *keys, *dist, *relaxed, *queued, *in_far, *lists[2], *far;
    uint log_capacity, mask, limit;
} CPC_GROUP_NAME(cpc_group_table);

/* The slot of v, inserted if absent; CPC_EMPTY (and the group's failed flag set) when the table
 * is full: more than `limit` slots claimed.  A slot is reserved before it is claimed, and no more
 * than capacity - 1 are ever reserved, so a probe always reaches an empty one.  (Two work-items
 * may reserve for the same vertex, so the reservations alone would overstate the ball.) */
CPC_INLINE uint CPC_GROUP_NAME(cpc_group_slot)(const CPC_GROUP_NAME(cpc_group_table) * t, const uint v,
                                               volatile __local uint* shared) {
    uint h = (v * 2654435761u) >> (32u - t->log_capacity);
    int reserved = 0;
    for (;;) {
        const uint k = atomic_or(&t->keys[h], 0u); /* an atomic read: other items claim slots meanwhile */
        if (k == v) break;
        if (k == CPC_EMPTY) {
            if (!reserved) {
                if (atomic_inc(&shared[CPC_G_RESERVED]) >= t->mask) {
                    atomic_xchg(&shared[CPC_G_FAILED], 1u);
                    return CPC_EMPTY;
                }
                reserved = 1;
            }
            const uint old = atomic_cmpxchg(&t->keys[h], CPC_EMPTY, v);
            if (old == CPC_EMPTY) {
                if (atomic_inc(&shared[CPC_G_CLAIMED]) < t->limit) return h;
                atomic_xchg(&shared[CPC_G_FAILED], 1u);
                return CPC_EMPTY;
            }
            if (old == v) break;
        }
        h = (h + 1u) & t->mask;
    }
    if (reserved) atomic_dec(&shared[CPC_G_RESERVED]); /* another work-item claimed v first */
    return h;
}

/* Slot s offered distance d in `round`: if that lowers it, it is queued once for the next round
 * (within the bucket) or once in the far pile. */
CPC_INLINE void CPC_GROUP_NAME(cpc_group_lower)(const CPC_GROUP_NAME(cpc_group_table) * t, const uint s, const float d,
                                                const float bound, const uint round, volatile __local uint* shared) {
    const uint bits = as_uint(d);
    if (!(bits < atomic_min(&t->dist[s], bits))) return;
    if (d < bound) {
        const uint next = round + 1u;
        if (atomic_xchg(&t->queued[s], next) != next)
            t->lists[next & 1u][atomic_inc(&shared[CPC_G_COUNT + (next & 1u)])] = s;
    } else if (atomic_xchg(&t->in_far[s], 1u) == 0u) {
        t->far[atomic_inc(&shared[CPC_G_FAR])] = s;
    }
}

/*
 * Work-group g runs the front of multiplier work[g] with a table of 2^log_capacity entries
 * (at most CPC_LOCAL_CAPACITY in local memory).  A front that outgrows its table sets its
 * overflow flag and contributes nothing; the host reruns it in a larger class.
 */
__kernel __attribute__((reqd_work_group_size(CPC_WORK_GROUP, 1, 1)))
void CPC_GROUP_NAME(fronts_group)(const uint count, __global const uint* work, const uint log_capacity,
                                  __global const uint* row_offsets, __global const cpc_edge* adjacency,
                                  const float delta, const int pattern, __global const uint* seed_vertex,
                                  __global const float* seed_dist, __global const float* radius,
                                  __global const float* inv_radius, __global const float* log_w,
                                  __global uint* scratch, __global uint* overflow, __global long* sums,
                                  __global ulong* updates) {
    const uint group = get_group_id(0); /* the host launches count groups exactly */
    const uint lid = get_local_id(0), width = get_local_size(0);
    const uint capacity = 1u << log_capacity;
#ifdef CPC_GROUP_LOCAL
    __local uint table[8 * CPC_LOCAL_CAPACITY];
    volatile __local uint* base = table;
#else
    volatile __global uint* base = scratch + (ulong)group * 8u * capacity;
#endif
    __local uint shared_words[CPC_G_WORDS];
    volatile __local uint* shared = shared_words;
    CPC_GROUP_NAME(cpc_group_table) t;
    t.keys = base;
    t.dist = base + capacity;
    t.relaxed = base + 2u * capacity;
    t.queued = base + 3u * capacity;
    t.in_far = base + 4u * capacity;
    t.lists[0] = base + 5u * capacity;
    t.lists[1] = base + 6u * capacity;
    t.far = base + 7u * capacity;
    t.log_capacity = log_capacity;
    t.mask = capacity - 1u;
    t.limit = capacity - (capacity >> 2); /* load factor 3/4 */
    for (uint i = lid; i < capacity; i += width) {
        t.keys[i] = CPC_EMPTY;
        t.dist[i] = CPC_INF_BITS;
        t.relaxed[i] = CPC_NO_BITS;
        t.queued[i] = 0u;
        t.in_far[i] = 0u;
    }
    for (uint i = lid; i < CPC_G_WORDS; i += width) shared[i] = 0u;
    barrier(CLK_LOCAL_MEM_FENCE | CLK_GLOBAL_MEM_FENCE);

    const uint m = work[group];
    const float r = radius[m];
    float bound = fmin(r, delta); /* the current bucket: distances below it */
    uint round = 0;               /* the seeds are queued for round 1 */
    if (lid == 0) {
        for (uint i = 0; i < 3; ++i) {
            const uint v = seed_vertex[3ul * m + i];
            const float d = seed_dist[3ul * m + i] + 0.0f; /* never -0, whose bits are not the least */
            if (v == CPC_EMPTY || !(d < r)) continue;
            const uint slot = CPC_GROUP_NAME(cpc_group_slot)(&t, v, shared);
            if (slot != CPC_EMPTY) CPC_GROUP_NAME(cpc_group_lower)(&t, slot, d, bound, round, shared);
        }
    }
    /* Barriers in structured control flow only (the loop's condition is the same for the whole
     * group), as some compilers (PoCL's) require. */
    int failed = 0, more = 1;
    while (more) {
        barrier(CLK_LOCAL_MEM_FENCE | CLK_GLOBAL_MEM_FENCE);
        ++round;
        const uint parity = round & 1u;
        const uint current = shared[CPC_G_COUNT + parity], far_count = shared[CPC_G_FAR];
        failed = shared[CPC_G_FAILED] != 0u;
        barrier(CLK_LOCAL_MEM_FENCE);
        more = !failed && (current != 0u || far_count != 0u);
        if (more && lid == 0) shared[CPC_G_COUNT + parity] = 0u; /* read by all; this round queues into the other */
        volatile CPC_GS uint* list = t.lists[parity];
        if (more && current == 0u) {
            /* The bucket is settled: on to the nearest far one.  The round's list is empty, so it
             * holds the far entries kept. */
            if (lid == 0) {
                shared[CPC_G_NEAREST] = CPC_INF_BITS;
                shared[CPC_G_KEPT] = 0u;
            }
            barrier(CLK_LOCAL_MEM_FENCE);
            /* Entries relaxed at their distance since they were piled (lowered into a bucket) are
             * done: they neither set the next bucket nor stay.  Nothing is lowered meanwhile. */
            for (uint i = lid; i < far_count; i += width) {
                const uint s = t.far[i];
                if (t.dist[s] != t.relaxed[s]) atomic_min(&shared[CPC_G_NEAREST], t.dist[s]);
            }
            barrier(CLK_LOCAL_MEM_FENCE);
            const float nearest = as_float(shared[CPC_G_NEAREST]);
            /* above nearest even where delta is below its rounding */
            bound = fmin(r, fmax(nearest + delta, nextafter(nearest, INFINITY)));
            for (uint i = lid; i < far_count; i += width) {
                const uint s = t.far[i];
                if (t.dist[s] == t.relaxed[s]) {
                    t.in_far[s] = 0u;
                } else if (as_float(t.dist[s]) < bound) {
                    t.in_far[s] = 0u;
                    const uint next = round + 1u;
                    if (atomic_xchg(&t.queued[s], next) != next)
                        t.lists[next & 1u][atomic_inc(&shared[CPC_G_COUNT + (next & 1u)])] = s;
                } else {
                    list[atomic_inc(&shared[CPC_G_KEPT])] = s;
                }
            }
            barrier(CLK_LOCAL_MEM_FENCE | CLK_GLOBAL_MEM_FENCE);
            const uint kept = shared[CPC_G_KEPT];
            for (uint i = lid; i < kept; i += width) t.far[i] = list[i];
            if (lid == 0) shared[CPC_G_FAR] = kept;
        } else if (more) {
            for (uint i = lid; i < current; i += width) {
                const uint s = list[i];
                const uint du_bits = atomic_or(&t.dist[s], 0u); /* atomic: others lower it meanwhile */
                if (du_bits == t.relaxed[s]) continue; /* stale */
                t.relaxed[s] = du_bits;
                const float du = as_float(du_bits);
                const uint vu = atomic_or(&t.keys[s], 0u); /* atomic, as the probes' reads are */
                const uint end = row_offsets[vu + 1];
                for (uint e = row_offsets[vu]; e < end; ++e) {
                    const cpc_edge edge = adjacency[e];
                    const float nd = du + edge.length;
                    if (!(nd < r)) continue;
                    const uint slot = CPC_GROUP_NAME(cpc_group_slot)(&t, edge.to, shared);
                    if (slot == CPC_EMPTY) break;
                    CPC_GROUP_NAME(cpc_group_lower)(&t, slot, nd, bound, round, shared);
                }
            }
        }
    }
    if (lid == 0) overflow[group] = failed ? 1u : 0u;
    if (failed) return;
    const float lw = log_w[m], ir = inv_radius[m];
    uint size = 0;
    for (uint i = lid; i < capacity; i += width) {
        const uint v = t.keys[i];
        if (v == CPC_EMPTY) continue;
        ++size;
        cpc_atomic_add64(&sums[v], cpc_fixed_point(lw * cpc_pattern(pattern, as_float(t.dist[i]) * ir)));
    }
    if (size) cpc_atomic_add64(updates, (ulong)size);
}

#undef CPC_GS
#undef CPC_GROUP_NAME
