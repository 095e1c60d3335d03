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

#define KC_METRIC_GRAPH 0
#define KC_METRIC_FMM 1
#define KC_METRIC_EUCLIDEAN 2

CPC_FN double cpc_dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

CPC_FN double cpc_norm3(const double* a) { return cpc_sqrt(cpc_dot3(a, a)); }

/* Where x sees u's source through the window (u, w) of triangle (u, w, x):
 * in the triangle's plane with u at the origin and w at (el, 0), x sits at
 * (xa, xb), xb > 0, and u's source, rotated about u into the plane keeping its
 * distance to u and its angle to the edge, at (a, -b).  Returns the distance
 * from there to x, or a negative value when the straight line misses the
 * window or the triangle is degenerate; w[0..4] = (a, b, el, xa, xb) for
 * cpc_fmm_source.  Returns the squared distance: arranged to need two square
 * roots and one division. */
CPC_FN double cpc_fmm_window(const double* pu, const double* pw, const double* px, const double* su,
                             CPC_PRIVATE double* w) {
    double E[3], F[3], V[3];
    for (int k = 0; k < 3; ++k) {
        E[k] = pw[k] - pu[k];
        F[k] = px[k] - pu[k];
        V[k] = su[k] - pu[k];
    }
    const double ee = cpc_dot3(E, E), ef = cpc_dot3(E, F), ev = cpc_dot3(E, V);
    const double ff = cpc_dot3(F, F), vv = cpc_dot3(V, V);
    const double h2 = ee * ff - ef * ef; /* |E x F|^2 = (el xb)^2 */
    if (!(ee > 0.0) || !(h2 > 0.0)) return -1.0;
    const double inv_ee = 1.0 / ee;
    const double xb2 = h2 * inv_ee, a2 = ev * ev * inv_ee;
    const double b2 = vv - a2 > 0.0 ? vv - a2 : 0.0;
    /* the segment from (a, -b) to (xa, xb) crosses the edge at a + b (xa - a) / (b + xb), in
     * [0, el]; with everything scaled by el: ev xb + b ef in [0, ee (b + xb)] */
    const double xb = cpc_sqrt(xb2), b = cpc_sqrt(b2);
    const double cross = ev * xb + b * ef;
    if (cross < 0.0 || cross > ee * (b + xb)) return -1.0;
    /* (xa - a)^2 + (xb + b)^2 with xa = ef / el and a = ev / el */
    const double dxa2 = (ef - ev) * (ef - ev) * inv_ee;
    w[0] = ev;
    w[1] = b;
    w[2] = inv_ee;
    w[3] = ef;
    w[4] = xb;
    return dxa2 + (xb + b) * (xb + b); /* squared: the caller takes the root only if it may win */
}

/* The unfolded source of a successful cpc_fmm_window, in 3D: u + a e - b perp,
 * with e the unit edge and perp the in-plane unit normal to it towards x. */
CPC_FN void cpc_fmm_source(const double* pu, const double* pw, const double* px, const double* w,
                           CPC_PRIVATE double* out) {
    const double ev = w[0], b = w[1], inv_ee = w[2], ef = w[3], xb = w[4];
    for (int k = 0; k < 3; ++k) {
        const double E = pw[k] - pu[k], F = px[k] - pu[k];
        const double perp = (F - ef * inv_ee * E) / xb; /* (F - xa e) / xb */
        out[k] = pu[k] + ev * inv_ee * E - b * perp;
    }
}

/* Candidate along the edge (u, x): d(u) + |x - u|, the source behind u. */
CPC_FN double cpc_fmm_edge(const double* pu, const double* px, const double du, CPC_PRIVATE double* out_source) {
    double g[3];
    for (int k = 0; k < 3; ++k) g[k] = pu[k] - px[k];
    const double len = cpc_norm3(g);
    if (!(len > 0.0)) {
        for (int k = 0; k < 3; ++k) out_source[k] = pu[k];
        return du;
    }
    const double s = du / len;
    for (int k = 0; k < 3; ++k) out_source[k] = pu[k] + g[k] * s;
    return du + len;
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
CPC_FN void cpc_heap_swap(CPC_GLOBAL ulong* key, CPC_GLOBAL uint* vert, CPC_GLOBAL int* pos, uint i, uint j) {
    const ulong k = key[i];
    key[i] = key[j];
    key[j] = k;
    const uint v = vert[i];
    vert[i] = vert[j];
    vert[j] = v;
    pos[vert[i]] = (int)i;
    pos[vert[j]] = (int)j;
}

CPC_FN void cpc_heap_up(CPC_GLOBAL ulong* key, CPC_GLOBAL uint* vert, CPC_GLOBAL int* pos, uint i) {
    while (i > 0) {
        const uint parent = (i - 1) / 2;
        if (key[parent] <= key[i]) break;
        cpc_heap_swap(key, vert, pos, i, parent);
        i = parent;
    }
}

CPC_FN void cpc_heap_down(CPC_GLOBAL ulong* key, CPC_GLOBAL uint* vert, CPC_GLOBAL int* pos, uint i, uint size) {
    for (;;) {
        const uint l = 2 * i + 1, r = l + 1;
        uint m = i;
        if (l < size && key[l] < key[m]) m = l;
        if (r < size && key[r] < key[m]) m = r;
        if (m == i) break;
        cpc_heap_swap(key, vert, pos, i, m);
        i = m;
    }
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

CPC_FN void cpc_seeds_at_vertex(CPC_GLOBAL const double* positions, uint v, CPC_PRIVATE cpc_seeds* s) {
    s->count = 1;
    s->vertex[0] = v;
    s->dist[0] = 0.0f;
    for (int k = 0; k < 3; ++k) s->centre[k] = positions[3 * (ulong)v + k];
}

/* Puts x in the heap at key, or lowers its key. */
CPC_FN void cpc_heap_offer(CPC_GLOBAL ulong* heap_key, CPC_GLOBAL uint* heap_vert, CPC_GLOBAL int* pos,
                           CPC_PRIVATE uint* heap, uint x, ulong key) {
    if (pos[x] < 0) {
        heap_key[*heap] = key;
        heap_vert[*heap] = x;
        pos[x] = (int)*heap;
        *heap += 1;
        cpc_heap_up(heap_key, heap_vert, pos, *heap - 1);
    } else {
        heap_key[pos[x]] = key;
        cpc_heap_up(heap_key, heap_vert, pos, (uint)pos[x]);
    }
}

/*
 * One bounded fmm front from the seeds.  Per-vertex state is valid where
 * stamps[v] == stamp (so nothing is cleared between fronts): dist, pos (heap
 * index or -1) and src (3 doubles, the carried source).  `tie` orders equal
 * distances (the vertex's input index).  Fills ball[] with the vertices
 * reached (distance < radius) and returns their number.
 */
CPC_FN uint cpc_fmm_front(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* corner_offsets,
                          CPC_GLOBAL const uint* corner_triangles, CPC_GLOBAL const uint* triangles,
                          CPC_GLOBAL const uint* tie, const CPC_PRIVATE cpc_seeds* seeds, const float radius,
                          const uint stamp, CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist, CPC_GLOBAL int* pos,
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
            stamps[v] = stamp;
            pos[v] = -1;
            ball[size++] = v;
        } else if (!(d < dist[v])) {
            continue;
        }
        dist[v] = d;
        for (int k = 0; k < 3; ++k) src[3 * (ulong)v + k] = ps[k];
        cpc_heap_offer(heap_key, heap_vert, pos, &heap, v, cpc_heap_key(d, tie[v]));
    }
    while (heap > 0) {
        const uint u = heap_vert[0];
        heap -= 1;
        pos[u] = -1;
        if (heap > 0) {
            heap_key[0] = heap_key[heap];
            heap_vert[0] = heap_vert[heap];
            pos[heap_vert[0]] = 0;
            cpc_heap_down(heap_key, heap_vert, pos, 0, heap);
        }
        const double du = (double)dist[u];
        double pu[3], su[3];
        for (int k = 0; k < 3; ++k) {
            pu[k] = positions[3 * (ulong)u + k];
            su[k] = src[3 * (ulong)u + k];
        }
        for (uint c = corner_offsets[u]; c < corner_offsets[u + 1]; ++c) {
            const uint t = corner_triangles[c];
            const uint t0 = triangles[3 * (ulong)t], t1 = triangles[3 * (ulong)t + 1], t2 = triangles[3 * (ulong)t + 2];
            const uint a = t0 == u ? t1 : (t1 == u ? t2 : t0);
            const uint b = t0 == u ? t2 : (t1 == u ? t0 : t1);
            for (int side = 0; side < 2; ++side) {
                const uint x = side ? a : b, w = side ? b : a; /* update x through the window (u, w) */
                /* a vertex already nearer the source than u is behind the front */
                if (stamps[x] == stamp && dist[x] <= (float)du) continue;
                double pw[3], px[3], win[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
                for (int k = 0; k < 3; ++k) {
                    pw[k] = positions[3 * (ulong)w + k];
                    px[k] = positions[3 * (ulong)x + k];
                }
                const double window2 = cpc_fmm_window(pu, pw, px, su, win);
                const int window = window2 >= 0.0;
                if (window && stamps[x] == stamp) { /* cheap rejection before the square root */
                    const double dx = (double)dist[x];
                    if (window2 >= dx * dx) continue;
                }
                double s_new[3] = {0.0, 0.0, 0.0};
                double candidate = window ? cpc_sqrt(window2) : cpc_fmm_edge(pu, px, du, s_new);
                if (!((float)candidate < radius)) continue;
                if (stamps[x] == stamp && !((float)candidate < dist[x])) continue;
                /* no surface path is shorter than the straight line: unfolding across creases can
                 * otherwise cut corners */
                const double chord = cpc_distance3(px, ps);
                if (candidate < chord) candidate = chord;
                const float nd = (float)candidate;
                if (!(nd < radius)) continue;
                const int fresh = stamps[x] != stamp;
                if (!fresh && !(nd < dist[x])) continue;
                if (fresh) {
                    stamps[x] = stamp;
                    pos[x] = -1;
                    ball[size++] = x;
                }
                dist[x] = nd;
                if (window) cpc_fmm_source(pu, pw, px, win, s_new);
                for (int k = 0; k < 3; ++k) src[3 * (ulong)x + k] = s_new[k];
                cpc_heap_offer(heap_key, heap_vert, pos, &heap, x, cpc_heap_key(nd, tie[x]));
            }
        }
    }
    return size;
}

/* One bounded euclidean front: breadth-first over the surface from the seeds,
 * through the vertices closer than radius (in a straight line) to the centre. */
CPC_FN uint cpc_euclidean_front(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* row_offsets,
                                CPC_GLOBAL const uint* neighbours, const CPC_PRIVATE cpc_seeds* seeds,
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
            const uint v = neighbours[e];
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
