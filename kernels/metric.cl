// SPDX-License-Identifier: Apache-2.0
/*
 * metric.cl - the surface metrics' local updates, shared by both engines like
 * cascade.cl (OpenCL C 1.2 with cl_khr_fp64, and C++17 through
 * src/util/kernel_code.hpp).
 *
 * fmm: a front that carries, for each vertex, its (virtual) source: the
 * direction to it as an angle in the vertex's fan of triangles (the sum of
 * the corner angles crossed, so unfolding follows the surface), its distance
 * and the distance it starts at (0, or a pseudo-source's own), as in window
 * propagation (Surazhsky et al. 2005) with two windows per vertex (the
 * nearest source's and another's: cpc_fmm_second) and a fast-marching front.  To update x across triangle (u, w, x) from u, u's
 * source is laid out in the triangle's plane beyond the edge (u, w); the
 * straight line from it to x must cross that edge (the window), which also
 * handles obtuse triangles, and stay within the beam's limits (the saddle and
 * boundary vertices it passed, which it must keep to one side of, saddles up
 * to a slack: cpc_fan_slack) and inside the saddles of u's fan it sweeps past
 * (cpc_fmm_fan_kept); past a limit the path bends around that vertex, its last leg
 * checked along the triangles it crosses (cpc_fmm_leg).
 * Otherwise x is reached along the edge (u, x), u becoming its source.
 */
#ifndef CPC_METRIC_CL
#define CPC_METRIC_CL
#ifndef CPC_CASCADE_CL
#include "cascade.cl"
#endif

#define KC_METRIC_GRAPH 0
#define KC_METRIC_FMM 1
#define KC_METRIC_EUCLIDEAN 2

/* The fmm front's per-candidate steps, inlined on both engines: PoCL's build otherwise calls them
 * with their arguments and results on the stack, and the reference's called cpc_fmm_relax (two
 * call sites per corner, 20 arguments: a sixth of the fronts' instructions). */
#define CPC_FMM_STEP CPC_FN __attribute__((always_inline))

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

/* ---- angles, the same bits on every device ------------------------------
 * Built-in sin, cos and atan2 may differ by an ulp between libraries, so the
 * fronts use these: argument reduction and Taylor series in plain IEEE
 * arithmetic (FP_CONTRACT OFF), about 1e-15 accurate where the fronts use
 * them (|t| < 8 pi). */
#define CPC_PI 3.14159265358979311600
#define CPC_PI_2 1.57079632679489655800

CPC_FMM_STEP void cpc_sincos(const double t, CPC_PRIVATE double* s, CPC_PRIVATE double* c) {
    const double q = t * (2.0 / CPC_PI);
    const long k = (long)(q < 0.0 ? q - 0.5 : q + 0.5);
    /* pi / 2 in two parts, so that r keeps its accuracy */
    const double r = (t - (double)k * 1.57079632673412561417) - (double)k * 6.07710050650619224932e-11;
    /* the series to r^15 and r^16 (|r| <= pi / 4), evaluated in pairs of terms (Estrin's scheme): a
     * fraction of Horner's chain of dependent steps, which a candidate of the front waits on */
    const double z = r * r, z2 = z * z, z4 = z2 * z2;
    const double s01 = -0.16666666666666666 + z * 0.008333333333333333;
    const double s23 = -0.0001984126984126984 + z * 2.7557319223985893e-06;
    const double s45 = -2.505210838544172e-08 + z * 1.6059043836821613e-10;
    const double sr = r + (r * z) * ((s01 + z2 * s23) + z4 * (s45 + z2 * -7.647163731819816e-13));
    const double c01 = -0.5 + z * 0.041666666666666664;
    const double c23 = -0.001388888888888889 + z * 2.48015873015873e-05;
    const double c45 = -2.755731922398589e-07 + z * 2.08767569878681e-09;
    const double c67 = -1.1470745597729725e-11 + z * 4.779477332387385e-14;
    const double cr = 1.0 + z * ((c01 + z2 * c23) + z4 * (c45 + z2 * c67));
    const int quadrant = (int)(k & 3);
    *s = quadrant == 0 ? sr : quadrant == 1 ? cr : quadrant == 2 ? -sr : -cr;
    *c = quadrant == 0 ? cr : quadrant == 1 ? -sr : quadrant == 2 ? -cr : sr;
}

/* atan(k / 8), k = 0..8, for cpc_atan01. */
CPC_CONSTANT const double cpc_atan_eighths[9] = {0.0,
                                                 0.12435499454676144,
                                                 0.24497866312686414,
                                                 0.35877067027057225,
                                                 0.4636476090008061,
                                                 0.5585993153435624,
                                                 0.6435011087932844,
                                                 0.7188299996216245,
                                                 0.7853981633974483};

/* atan(t) for 0 <= t <= 1: atan(c) + atan((t - c) / (1 + t c)) with c the nearest eighth leaves
 * |z| <= 1/16, where six terms of the series are within 2e-17 (half-angle steps cost two square
 * roots and two divisions more). */
CPC_FN double cpc_atan01(const double t) {
    const int k = (int)(t * 8.0 + 0.5);
    const double c = (double)k * 0.125;
    const double z = (t - c) / (1.0 + t * c);
    const double z2 = z * z, z4 = z2 * z2; /* in pairs of terms, as cpc_sincos */
    const double p =
        (1.0 - z2 * (1.0 / 3.0)) + z4 * ((1.0 / 5.0 - z2 * (1.0 / 7.0)) + z4 * (1.0 / 9.0 - z2 * (1.0 / 11.0)));
    return cpc_atan_eighths[k] + z * p;
}

/* The angle in [0, pi] of the vector (x, y), y >= 0. */
CPC_FN double cpc_angle_upper(const double y, const double x) {
    const double ax = x < 0.0 ? -x : x;
    if (!(y > 0.0)) return x < 0.0 ? CPC_PI : 0.0;
    const double a = y <= ax ? cpc_atan01(y / ax) : CPC_PI_2 - cpc_atan01(ax / y);
    return x < 0.0 ? CPC_PI - a : a;
}

/* An angle of a fan brought into [0, fan) where the fan closes (fan > 0); open
 * fans (fan < 0) have no wrap. */
CPC_FN double cpc_fan_wrap(const double angle, const float fan) {
    const double f = (double)fan;
    return fan > 0.0f ? (angle < 0.0 ? angle + f : angle >= f ? angle - f : angle) : angle;
}

/* A triangle (u, w, x) laid out in its plane with u at the origin and w at
 * (el, 0): x at (xa, xb), xb > 0, its edge to u of length len; flat says the
 * triangle is not degenerate (else the frame is meaningless).  Both ways
 * round a corner of u share the square roots: cpc_fmm_frames. */
typedef struct cpc_fmm_frame {
    double el, xa, xb, len;
    int flat;
} cpc_fmm_frame;

/* The frames of triangle (u, a, b) from A = a - u, B = b - u: b seen over the
 * edge (u, a), and a over (u, b).  With aa = A.A, bb = B.B, ab = A.B and
 * h2 = aa bb - ab^2 = |A x B|^2: the height over (u, a) is |A x B| / |A|. */
CPC_FN void cpc_fmm_frames(const double aa, const double bb, const double ab, const double h2,
                           CPC_PRIVATE cpc_fmm_frame* to_b, CPC_PRIVATE cpc_fmm_frame* to_a) {
    const int flat = (aa > 0.0) & (bb > 0.0) & (h2 > 0.0);
    const double la = cpc_sqrt(aa), lb = cpc_sqrt(bb), h = cpc_sqrt(flat ? h2 : 0.0);
    const double inv_a = 1.0 / (flat ? la : 1.0), inv_b = 1.0 / (flat ? lb : 1.0);
    to_b->el = flat ? la : 1.0;
    to_b->xa = ab * inv_a;
    to_b->xb = h * inv_a;
    to_b->len = lb;
    to_b->flat = flat;
    to_a->el = flat ? lb : 1.0;
    to_a->xa = ab * inv_b;
    to_a->xb = h * inv_b;
    to_a->len = la;
    to_a->flat = flat;
}

/* Where x sees u's source through the window (u, w) of triangle (u, w, x),
 * laid out as the frame f has it: u's source at (sa, -sb), sb >= 0, at
 * distance r from u and the angle gamma from the edge (u, w) measured along
 * the surface, on the far side of that edge from x.  Returns whether the
 * straight line from the source to x crosses the window (and the triangle is
 * not degenerate, and the source is on the far side: gamma in [0, pi));
 * w[0] = the squared distance, w[1] and w[2] the cross and dot products of
 * x -> u with x -> source (their angle: the direction to the source at x),
 * meaningful only when it crosses; w[3..7] = (sa, sb, xa, xb, el).  Computed whole rather than left
 * early: whether the line crosses is irregular, a poor branch. */
CPC_FN int cpc_fmm_window(const CPC_PRIVATE cpc_fmm_frame* f, const double r, const double gamma, const int facing,
                          CPC_PRIVATE double* w) {
    const int valid = f->flat & facing;
    double sg = 0.0, cg = 1.0; /* sincos(0), exactly */
    if (valid) cpc_sincos(gamma, &sg, &cg); /* the costly part: only for sources beyond the edge */
    const double el = f->el, xa = f->xa, xb = f->xb;
    const double sa = r * cg, sb = r * sg;
    /* the segment from (sa, -sb) to (xa, xb) crosses the edge's line at sa + sb (xa - sa) / (sb + xb): in
     * [0, el] when sa xb + sb xa is in [0, el (sb + xb)] */
    const double cross = sa * xb + sb * xa;
    w[0] = (xa - sa) * (xa - sa) + (xb + sb) * (xb + sb);
    /* x -> u is (-xa, -xb), x -> source (sa - xa, -sb - xb) */
    w[1] = cross;
    w[2] = xa * (xa - sa) + xb * (xb + sb);
    w[3] = sa;
    w[4] = sb;
    w[5] = xa;
    w[6] = xb;
    w[7] = el;
    return valid & (sb >= 0.0) & !((cross < 0.0) | (cross > el * (sb + xb)));
}

/* The dot product of (ax, ay, az) and (bx, by, bz), in cpc_dot3's order: scalars, where vectors
 * just built in a private array would be read back across two stores (a stall on PoCL's CPUs). */
CPC_FN double cpc_dot3s(const double ax, const double ay, const double az, const double bx, const double by,
                        const double bz) {
    return ax * bx + ay * by + az * bz;
}

/* Straight-line distance between two points. */
CPC_FN double cpc_distance3(const double* p, const double* q) {
    double g[3];
    for (int k = 0; k < 3; ++k) g[k] = p[k] - q[k];
    return cpc_norm3(g);
}

/* ---- the fmm front, written once for both engines ------------------------- */

/* The fmm fronts run near-far buckets as the graph's dense fronts do
 * (label-correcting: a vertex is relaxed again when its distance drops,
 * handing its neighbours the better source), in FIFO order, so both engines
 * relax the same vertices in the same order; an indexed heap cost more than
 * the re-relaxations.  The bucket width trades re-relaxations (wide buckets,
 * each a window per corner) against bucket switches (narrow ones): 1 to 4
 * mean edges cost about the same on the icospheres (cpc-bench). */
#define CPC_FMM_DELTA_EDGES 2.0

/* The bucket width of a mesh whose mean edge is `mean_edge`: at least the least normal float (a
 * device that flushes denormals still sees it), infinite where there are no edges. */
CPC_FN float cpc_fmm_delta(const double mean_edge) {
    const float d = (float)(CPC_FMM_DELTA_EDGES * mean_edge);
    return mean_edge > 0.0 ? (d > 1.17549435e-38f ? d : 1.17549435e-38f) : INFINITY;
}

/* A vertex's queue flags (in the int per vertex that is reset when it is first touched). */
#define CPC_FMM_NEAR 1
#define CPC_FMM_FAR 2
#define CPC_FMM_RELAXED 4 /* relaxed at its current distance */
#define CPC_FMM_SECOND 8  /* holds a second window (cpc_fmm_second) */

/* The near queue (circular, `cap` entries: each vertex is in it at most once) and the far pile. */
typedef struct cpc_fmm_queue {
    float limit;
    uint head, tail, count, far_size, cap;
} cpc_fmm_queue;

CPC_FN void cpc_fmm_enqueue(CPC_GLOBAL uint* near, CPC_PRIVATE cpc_fmm_queue* q, const uint v) {
    near[q->tail] = v;
    q->tail = q->tail + 1 == q->cap ? 0 : q->tail + 1;
    q->count += 1;
}

/* Queues x, whose distance d just dropped: in the near queue below the bucket's limit, else on
 * the far pile. */
CPC_FN void cpc_fmm_push(CPC_GLOBAL int* flags, CPC_GLOBAL uint* near, CPC_GLOBAL uint* far,
                         CPC_PRIVATE cpc_fmm_queue* q, const uint x, const float d) {
    const int f = flags[x] & ~CPC_FMM_RELAXED;
    if (d < q->limit) {
        if (!(f & CPC_FMM_NEAR)) cpc_fmm_enqueue(near, q, x);
        flags[x] = f | CPC_FMM_NEAR;
    } else {
        if (!(f & CPC_FMM_FAR)) far[q->far_size++] = x;
        flags[x] = f | CPC_FMM_FAR;
    }
}

/* The next float above d >= 0 (finite), the same in both languages. */
CPC_FN float cpc_float_above(const float d) {
#ifdef __OPENCL_VERSION__
    return as_float(as_uint(d) + 1u);
#else
    uint u;
    std::memcpy(&u, &d, sizeof u);
    u += 1u;
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
#endif
}

/* The near queue ran dry: the bucket moves on to the nearest far distance (within radius) and
 * the far vertices in it that are not relaxed at their distance yet join the near queue. */
CPC_FN void cpc_fmm_next_bucket(CPC_GLOBAL const float* dist, CPC_GLOBAL int* flags, CPC_GLOBAL uint* near,
                                CPC_GLOBAL uint* far, CPC_PRIVATE cpc_fmm_queue* q, const float radius,
                                const float delta) {
    float nearest = INFINITY;
    for (uint i = 0; i < q->far_size; ++i) nearest = dist[far[i]] < nearest ? dist[far[i]] : nearest;
    const float wide = nearest + delta;
    /* above nearest even where delta is below its rounding */
    const float above = wide > nearest ? wide : cpc_float_above(nearest);
    q->limit = above < radius ? above : radius;
    uint kept = 0;
    for (uint i = 0; i < q->far_size; ++i) {
        const uint v = far[i];
        int f = flags[v];
        if (!(dist[v] < q->limit)) {
            far[kept++] = v;
            continue;
        }
        f &= ~CPC_FMM_FAR;
        if (!(f & (CPC_FMM_RELAXED | CPC_FMM_NEAR))) {
            cpc_fmm_enqueue(near, q, v);
            f |= CPC_FMM_NEAR;
        }
        flags[v] = f;
    }
    q->far_size = kept;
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

/*
 * Whether x, a corner of a triangle around u (distance du), may still improve:
 * CPC_FMM_AHEAD where it is farther than u, CPC_FMM_BEHIND where it is not but
 * is above its chord (cpc_fmm_reach decides), 0 where it is at its chord.
 * First touched by this front, x is stamped and its chord to the centre ps
 * kept (float: every candidate is raised to it after rounding, which commutes
 * with the max): out of reach when the chord is (no surface path is shorter
 * than the straight line), which is marked by distance 0, so that it counts
 * as behind the front from then on; else not reached yet, marked by distance
 * `radius` (in the ball, distances are below it).
 */
#define CPC_FMM_AHEAD 2
#define CPC_FMM_BEHIND 1
CPC_FN int cpc_fmm_open(CPC_GLOBAL const double* positions, const double* ps, const float radius, const uint stamp,
                        CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist, CPC_GLOBAL float* chord, CPC_GLOBAL int* flags,
                        const float du, const uint x) {
    if (stamps[x] != stamp) {
        CPC_GLOBAL const double* px = positions + 3 * (ulong)x;
        const double gx = px[0] - ps[0], gy = px[1] - ps[1], gz = px[2] - ps[2];
        const float c = (float)cpc_sqrt(cpc_dot3s(gx, gy, gz, gx, gy, gz)); /* cpc_distance3, in scalars */
        stamps[x] = stamp;
        flags[x] = 0;
        chord[x] = c;
        dist[x] = c < radius ? radius : 0.0f;
    }
    /* a vertex already as near the source as u is behind the front */
    return dist[x] > du ? CPC_FMM_AHEAD : dist[x] > chord[x] ? CPC_FMM_BEHIND : 0;
}

/* Whether u relaxes x (cpc_fmm_open's `open`) across triangle (u, w, x), its edge to u of
 * squared length xx and dot product xw with the edge to w; base the least of u's distance and
 * its source's start plus distance (a distance raised to the chord is above the latter).  A line
 * from a source that crosses the edge (u, w) reaches x nearer than both u and w only where the
 * triangle is obtuse at x (x lies inside the circle about the source through the nearer of them,
 * beyond the chord through u and w, where it sees that chord at more than a right angle): thin
 * triangles have such corners, whose vertices the front would otherwise leave long when they are
 * first reached along another edge.  There x is relaxed from behind too, while the candidate from
 * u (at least base - |u x|: the triangle inequality) can be below its distance dx. */
CPC_FN int cpc_fmm_reach(const int open, const double base, const float dx, const double xx, const double xw) {
    const double gap = base - (double)dx;
    return (open == CPC_FMM_AHEAD) | ((open == CPC_FMM_BEHIND) & (xw > xx) & ((gap < 0.0) | (gap * gap < xx)));
}

/* Lines from a source may pass a vertex on either side where the surface
 * around it unfolds flat or bends like a cone (angle at most 2 pi): on a
 * cone the straight line across it in one unfolding is never shorter than
 * the surface path.  Around a saddle (more than 2 pi), at a boundary or at a
 * non-manifold vertex, a line on the far side of it in the same unfolding
 * would be shorter than any path, so a beam of lines that passed such a vertex
 * keeps to its side (the limits); past it, paths bend around it: the vertex
 * becomes their source (a pseudo-source, as in exact window propagation). */
#define CPC_FMM_OPEN 4.0f /* no limit: more than any angle at a source (pi) */

CPC_FN int cpc_fan_bends(const float fan) { return !(fan > 0.0f) | (fan > (float)(2.0 * CPC_PI + 1e-4)); }

/* A beam keeps to its side of a saddle vertex only up to a slack.  A line passing a saddle of
 * angle excess e on its far side at distance d is shorter than any path by at most about e d (the
 * unfoldings on its two sides differ by a turn of e about the vertex), so a line turned s past the
 * limit of a vertex at distance rho from the source is short by at most e rho s: a fraction e s of
 * its length, held to CPC_FMM_SHORTFALL.  Without it, the windows bent such lines around
 * the saddle where the line on its near side belongs to no vertex's window, which made paths on
 * negatively curved surfaces long.  Past the widened limit the path bends around the point at the
 * vertex's distance and the widened angle, rho s from the vertex: CPC_FMM_SLACK_MAX keeps that
 * close.  Boundary and non-manifold vertices get none; -1: the vertex sets no limit. */
#define CPC_FMM_SHORTFALL 3e-4
#define CPC_FMM_SLACK_MAX 0.08

CPC_FN double cpc_fan_slack(const float fan) {
    if (!cpc_fan_bends(fan)) return -1.0;
    if (!(fan > 0.0f)) return 0.0;
    const double s = CPC_FMM_SHORTFALL / ((double)fan - 2.0 * CPC_PI);
    return s < CPC_FMM_SLACK_MAX ? s : CPC_FMM_SLACK_MAX;
}

/* Narrows the limits lim of a line from (pa, pb) in the direction (da, db) to keep vertex q, at (qa, qb)
 * in the frame with the given slack (cpc_fan_slack), on the line's counter-clockwise side in the frame
 * (ccw = 1) or its clockwise side (0), as lines through a window keep to the window's ends; turn
 * relates the frame's sides to the surface's.  0 where the line passes q on its other side by more
 * than the slack. */
CPC_FMM_STEP int cpc_fmm_keep_side(const double pa, const double pb, const double da, const double db,
                                   const double qa, const double qb, const double slack, const int ccw,
                                   const double turn, CPC_PRIVATE double* lim) {
    if (slack < 0.0) return 1;
    const double ea = qa - pa, eb = qb - pb;
    const double c = da * eb - db * ea; /* > 0: q counter-clockwise of the line in the frame */
    const double alpha = cpc_angle_upper(c < 0.0 ? -c : c, da * ea + db * eb);
    const double off = ((c > 0.0) == (ccw != 0) ? alpha : -alpha) + slack;
    if (off < 0.0) return 0;
    const int side = ((turn > 0.0) == (ccw != 0)) ? 0 : 2;
    if (off < lim[side]) {
        lim[side] = off;
        lim[side + 1] = cpc_sqrt(ea * ea + eb * eb);
    }
    return 1;
}

/* u's fan as cpc_fmm_relax_around reads it: where the corners around u are, and u itself. */
typedef struct cpc_fmm_fan {
    CPC_GLOBAL const double* positions;
    CPC_GLOBAL const uint* corner_offsets;
    CPC_GLOBAL const uint* corner_pairs;
    CPC_GLOBAL const float* corner_angles;
    CPC_GLOBAL const float* fans;
    CPC_GLOBAL const uint* stamps;
    uint stamp, u;
} cpc_fmm_fan;

/* A line from (la, lb) to x, laid out around u (the frame's origin) from its source's side up to the
 * window's end w (fan angle angle_w), sweeps the edges of u's fan from w to within span of it: it is a
 * path through u's triangles only where it passes between u and each vertex q at their far ends.  One
 * it passes outside, a saddle beyond its slack, is a vertex no beam limit names (only the window's
 * ends are), where the line is shorter than any path: 0, with q's place in the frame; the saddles it
 * passes inside narrow the limits lim as the window's ends do (cpc_fmm_keep_side). */
CPC_FMM_STEP int cpc_fmm_fan_kept(const CPC_PRIVATE cpc_fmm_fan* fan, const double angle_w, const double turn,
                                  const double span, const double la, const double lb, const double xa,
                                  const double xb, CPC_PRIVATE double* lim, CPC_PRIVATE double* q_at) {
    const uint u = fan->u;
    const double wrap = (double)fan->fans[u];
    if (!(wrap > 0.0)) return 1;
    CPC_GLOBAL const double* pu = fan->positions + 3 * (ulong)u;
    for (uint c = fan->corner_offsets[u]; c < fan->corner_offsets[u + 1]; ++c) {
        const uint q = fan->corner_pairs[2 * (ulong)c];
        const double psi = (double)fan->corner_angles[4 * (ulong)c];
        double delta = turn > 0.0 ? angle_w - psi : psi - angle_w;
        delta = delta < 0.0 ? delta + wrap : delta;
        if (!((delta > 0.0) & (delta < span))) continue;
        const double slack = cpc_fan_slack(fan->fans[q]);
        if (slack < 0.0) continue;
        CPC_GLOBAL const double* pq = fan->positions + 3 * (ulong)q;
        const double ex = pq[0] - pu[0], ey = pq[1] - pu[1], ez = pq[2] - pu[2];
        const double len = cpc_sqrt(cpc_dot3s(ex, ey, ez, ex, ey, ez));
        double sn, cs;
        cpc_sincos(delta, &sn, &cs);
        q_at[0] = len * cs;
        q_at[1] = -len * sn;
        if (!cpc_fmm_keep_side(la, lb, xa - la, xb - lb, q_at[0], q_at[1], slack, 0, turn, lim)) return 0;
    }
    return 1;
}

/* What a popped vertex u hands on: its distance, its source's distance to it
 * and own start (pseudo-sources), its beam's limits (counter-clockwise, then
 * clockwise: the angle at the source, the limiting vertex's distance from it),
 * how far past u lines may pass it (cpc_fan_slack). */
typedef struct cpc_fmm_from {
    double du, r, sigma, limit[4];
    double slack;
} cpc_fmm_from;

/* Each vertex keeps two windows: the nearest source's, and the nearest of another source (where
 * flags hold CPC_FMM_SECOND), with its distance, source (3 doubles) and limits (4 floats) laid out
 * as dist, src and limits hold the first's.  One window per vertex loses the lines of a source
 * whose beam reaches a vertex a little later than another's: past it they are often the short
 * ones (thin triangles and clustered saddles on scans made distances up to 8% long), and the
 * second window carries them on.  Sources are the same within CPC_FMM_SAME_SOURCE of direction
 * at the vertex and a millionth of its distance in start. */
typedef struct cpc_fmm_second {
    CPC_GLOBAL float* dist;
    CPC_GLOBAL double* src;
    CPC_GLOBAL float* limits;
} cpc_fmm_second;

#define CPC_FMM_SAME_SOURCE 1e-3

/* Stores window (phi, r, sigma, lim) as x's in src and limits. */
CPC_FMM_STEP void cpc_fmm_store(CPC_GLOBAL double* src, CPC_GLOBAL float* limits, const uint x, const double phi,
                                const double r, const double sigma, const CPC_PRIVATE double* lim) {
    src[3 * (ulong)x] = phi;
    src[3 * (ulong)x + 1] = r;
    src[3 * (ulong)x + 2] = sigma;
    for (int k = 0; k < 4; ++k) limits[4 * (ulong)x + k] = (float)lim[k];
}

#define CPC_FMM_EDGE 0
#define CPC_FMM_WINDOW 1
#define CPC_FMM_PIVOT 2

/* Where the line to x, from (la, lb) (the source, or the vertex a path bends around: span < 0), passes
 * a vertex q of u's fan that no limit names (cpc_fmm_fan_kept), the path bends around q, a few times
 * at most, or else runs along the edge (u, x) (length len, u at du, the candidate along).  cand,
 * r_new, sigma_new, cross and dot: the candidate, its source's distance and start, and the (cross,
 * dot) of its direction at x, as cpc_fmm_relax keeps them; returns the mode. */
CPC_FMM_STEP int cpc_fmm_bend_in_fan(const CPC_PRIVATE cpc_fmm_fan* fan, const double angle_w, const double turn,
                                     double span, double la, double lb, const double xa, const double xb,
                                     const double len, const double du, const double along, int mode,
                                     CPC_PRIVATE double* cand, CPC_PRIVATE double* r_new,
                                     CPC_PRIVATE double* sigma_new, CPC_PRIVATE double* cross,
                                     CPC_PRIVATE double* dot, CPC_PRIVATE double* lim) {
    for (int bends = 0; (mode != CPC_FMM_EDGE) & (bends < 4); ++bends) {
        span = span < 0.0 ? cpc_angle_upper(lb > 0.0 ? 0.0 : -lb, la) : span;
        double q_at[2];
        if (cpc_fmm_fan_kept(fan, angle_w, turn, span, la, lb, xa, xb, lim, q_at)) break;
        const double to_q = cpc_sqrt((q_at[0] - la) * (q_at[0] - la) + (q_at[1] - lb) * (q_at[1] - lb));
        const double gap = cpc_sqrt((q_at[0] - xa) * (q_at[0] - xa) + (q_at[1] - xb) * (q_at[1] - xb));
        const double start = *sigma_new;
        for (int k = 0; k < 4; ++k) lim[k] = k % 2 ? 0.0 : CPC_FMM_OPEN;
        mode = start + to_q + gap < along ? CPC_FMM_PIVOT : CPC_FMM_EDGE;
        *cand = mode == CPC_FMM_PIVOT ? start + to_q + gap : along;
        *r_new = mode == CPC_FMM_PIVOT ? gap : len;
        *sigma_new = mode == CPC_FMM_PIVOT ? start + to_q : du;
        *cross = mode == CPC_FMM_PIVOT ? xb * q_at[0] - xa * q_at[1] : 0.0;
        *dot = mode == CPC_FMM_PIVOT ? xa * (xa - q_at[0]) + xb * (xb - q_at[1]) : 0.0;
        la = q_at[0];
        lb = q_at[1];
        span = -1.0;
    }
    return mode;
}

/* The third corner of the triangle across edge (p, r) from corner o, found in p's fan;
 * CPC_FMM_NONE where the edge has no other triangle (a boundary). */
#define CPC_FMM_NONE 0xffffffffu

CPC_FN uint cpc_fmm_across(const CPC_PRIVATE cpc_fmm_fan* fan, const uint p, const uint r, const uint o) {
    for (uint c = fan->corner_offsets[p]; c < fan->corner_offsets[p + 1]; ++c) {
        const uint a = fan->corner_pairs[2 * (ulong)c], b = fan->corner_pairs[2 * (ulong)c + 1];
        if ((a == r) & (b != o)) return b;
        if ((b == r) & (a != o)) return a;
    }
    return CPC_FMM_NONE;
}

/* Lays out corner v of the triangle across edge (p, r), p at (pa, pb) and r at (ra, rb), on the far
 * side of the edge from (oa, ob): at v_at; 0 where the edge is degenerate. */
CPC_FN int cpc_fmm_unfold(CPC_GLOBAL const double* positions, const uint p, const uint r, const uint v,
                          const double pa, const double pb, const double ra, const double rb, const double oa,
                          const double ob, CPC_PRIVATE double* v_at) {
    CPC_GLOBAL const double* pp = positions + 3 * (ulong)p;
    CPC_GLOBAL const double* pr = positions + 3 * (ulong)r;
    CPC_GLOBAL const double* pv = positions + 3 * (ulong)v;
    const double gx = pv[0] - pp[0], gy = pv[1] - pp[1], gz = pv[2] - pp[2];
    const double hx = pv[0] - pr[0], hy = pv[1] - pr[1], hz = pv[2] - pr[2];
    const double lp2 = cpc_dot3s(gx, gy, gz, gx, gy, gz), lr2 = cpc_dot3s(hx, hy, hz, hx, hy, hz);
    const double ea = ra - pa, eb = rb - pb, ll = ea * ea + eb * eb;
    if (!(ll > 0.0)) return 0;
    const double l = cpc_sqrt(ll), ua = ea / l, ub = eb / l;
    const double along = (lp2 - lr2 + ll) / (2.0 * l), h2 = lp2 - along * along;
    const double h = cpc_sqrt(h2 > 0.0 ? h2 : 0.0);
    const double so = (oa - pa) * -ub + (ob - pb) * ua; /* o's side of the edge */
    const double hn = so > 0.0 ? -h : h;
    v_at[0] = pa + along * ua - hn * ub;
    v_at[1] = pb + along * ub + hn * ua;
    return 1;
}

/* cross(a - s, b - s) */
CPC_FN double cpc_cross_from(const double sa, const double sb, const double aa, const double ab, const double ba,
                             const double bb) {
    return (aa - sa) * (bb - sb) - (ab - sb) * (ba - sa);
}

/* A pivot (cpc_fmm_relax): the limit's angle lambda at the source (counter-clockwise on the surface)
 * and its vertex's distance rho from it, the unit direction (da, db) from the source to u and the
 * source at (sa, -sb) in the frame; the leg starts at `at`. */
typedef struct cpc_fmm_pivot {
    double lambda, rho, da, db, sa, sb;
    double at[2];
    uint vertex;
    int own; /* the leg starts at the vertex itself, which is at its front distance */
} cpc_fmm_pivot;

/* How many triangles a pivot's leg is followed through (cpc_fmm_leg); a longer one is not taken. */
#define CPC_FMM_LEG_DEPTH 64
/* A leg's saddle may be passed on its far side by up to the angle (at the pivot) that makes the
 * whole path short by CPC_FMM_SHORTFALL (cpc_fan_slack's bound, with the saddle's distance from
 * the pivot for the source's), at most CPC_FMM_LEG_SLACK_MAX. */
#define CPC_FMM_LEG_SLACK_MAX 0.3
/* The vertex a leg's strip ends at is the pivot's where the source's lines put it within this
 * fraction of its distance from the source (else another vertex, or another unfolding). */
#define CPC_FMM_LEG_MATCH 0.005

/* Which corner of the triangle (ids, at: 3 corners) where a leg ends is the pivot's vertex: the
 * bending one nearest to where the source's lines put it, at the limit's angle less its slack.
 * Where that is near, the leg starts where the pivot did relative to it (the limit's widened
 * angle); else at the vertex itself.  0 where no corner bends. */
CPC_FN int cpc_fmm_leg_end(const CPC_PRIVATE cpc_fmm_fan* fan, const double turn, const CPC_PRIVATE uint* ids,
                           const CPC_PRIVATE double* at, const double pa, const double pb,
                           CPC_PRIVATE cpc_fmm_pivot* piv) {
    double best = INFINITY, shift[2] = {0.0, 0.0};
    int found = -1;
    for (int i = 0; i < 3; ++i) {
        const float fq = fan->fans[ids[i]];
        if (!cpc_fan_bends(fq)) continue;
        const double sl = cpc_fan_slack(fq);
        const double lt = piv->lambda > 0.0 ? piv->lambda - sl : piv->lambda + sl;
        double sn, cs;
        cpc_sincos(turn * lt, &sn, &cs);
        const double na = piv->sa + piv->rho * (cs * piv->da - sn * piv->db);
        const double nb = -piv->sb + piv->rho * (sn * piv->da + cs * piv->db);
        const double ma = at[2 * i] - na, mb = at[2 * i + 1] - nb, d2 = ma * ma + mb * mb;
        if (d2 < best) {
            best = d2;
            found = i;
            shift[0] = pa - na;
            shift[1] = pb - nb;
        }
    }
    if (found < 0) return 0;
    piv->vertex = ids[found];
    piv->own = !(best <= CPC_FMM_LEG_MATCH * CPC_FMM_LEG_MATCH * piv->rho * piv->rho);
    piv->at[0] = at[2 * found] + (piv->own ? 0.0 : shift[0]);
    piv->at[1] = at[2 * found + 1] + (piv->own ? 0.0 : shift[1]);
    return 1;
}

/* Whether the leg from piv->at to x keeps the saddle q at (qa, qb), on its counter-clockwise side in
 * the frame where ccw, to that side (cpc_fmm_leg), the whole path `whole` long; narrows lim with q's
 * own slack, or to the leg itself where only the leg's slack keeps it. */
CPC_FN int cpc_fmm_leg_keeps(const CPC_PRIVATE cpc_fmm_pivot* piv, const double xa, const double xb, const double qa,
                             const double qb, const float fq, const int ccw, const double turn, const double whole,
                             CPC_PRIVATE double* lim) {
    const double slack = cpc_fan_slack(fq);
    if (slack < 0.0) return 1;
    const double pa = piv->at[0], pb = piv->at[1], da = xa - pa, db = xb - pb;
    const double dq = cpc_sqrt((qa - pa) * (qa - pa) + (qb - pb) * (qb - pb));
    double leg_slack = slack;
    if (fq > 0.0f) {
        const double s = CPC_FMM_SHORTFALL * whole / (((double)fq - 2.0 * CPC_PI) * dq);
        const double capped = s < CPC_FMM_LEG_SLACK_MAX ? s : CPC_FMM_LEG_SLACK_MAX;
        leg_slack = capped > slack ? capped : slack;
    }
    double scratch[4] = {CPC_FMM_OPEN, 0.0, CPC_FMM_OPEN, 0.0};
    if (!cpc_fmm_keep_side(pa, pb, da, db, qa, qb, leg_slack, ccw, turn, scratch)) return 0;
    if (!cpc_fmm_keep_side(pa, pb, da, db, qa, qb, slack, ccw, turn, lim)) {
        const int side = ((turn > 0.0) == (ccw != 0)) ? 0 : 2;
        lim[side] = 0.0;
        lim[side + 1] = dq;
    }
    return 1;
}

/* A pivot's leg, the line from the vertex p a path bends around to x, is laid out in u's unfolding
 * of the source's lines (from (pa, pb) in the frame of triangle (u, w, x), w at w_at), which passed
 * saddles the leg's own strip of triangles does not: there it can be shorter than any path (the
 * main source of short distances).  This follows the triangles the leg crosses from x back over
 * the window (u, w), unfolding each into the frame, to the one where it ends, whose corner p is
 * (cpc_fmm_leg_end); the line from there to x is a path through the strip where it keeps each
 * saddle corner to its side (cpc_fmm_leg_keeps, narrowing lim).  0 where it does not, or the strip
 * meets a boundary or runs past CPC_FMM_LEG_DEPTH triangles; piv->at and vertex say where it
 * starts.  sigma: the distance the leg starts at. */
CPC_FN int cpc_fmm_leg(const CPC_PRIVATE cpc_fmm_fan* fan, const uint w, const uint x, const double el,
                       const double xa, const double xb, const double pa, const double pb, const double turn,
                       const double sigma, CPC_PRIVATE cpc_fmm_pivot* piv, CPC_PRIVATE double* lim) {
    CPC_GLOBAL const float* fans = fan->fans;
    uint ids[CPC_FMM_LEG_DEPTH + 2];
    double at[2 * (CPC_FMM_LEG_DEPTH + 2)];
    char ccw[CPC_FMM_LEG_DEPTH + 2]; /* 0 or 1: a byte, not an int, of private memory each */
    /* the edge crossed: its corners on the leg's counter-clockwise (k) and clockwise (j) sides in the
     * frame, from p towards x, and the triangle's corner o behind it */
    int k = 0, j = 1, n = 2, ended = 0;
    uint o = x;
    double oa = xa, ob = xb;
    ids[0] = fan->u;
    at[0] = at[1] = 0.0;
    ccw[0] = 1;
    ids[1] = w;
    at[2] = el;
    at[3] = 0.0;
    ccw[1] = 0;
    for (; (n < CPC_FMM_LEG_DEPTH + 2) & !ended; ++n) {
        if ((fans[ids[k]] == 0.0f) | (fans[ids[j]] == 0.0f)) return 0;
        const uint v = cpc_fmm_across(fan, ids[k], ids[j], o);
        if (v == CPC_FMM_NONE) return 0;
        CPC_PRIVATE double* v_at = at + 2 * n;
        if (!cpc_fmm_unfold(fan->positions, ids[k], ids[j], v, at[2 * k], at[2 * k + 1], at[2 * j], at[2 * j + 1],
                            oa, ob, v_at))
            return 0;
        ids[n] = v;
        ccw[n] = (char)(cpc_cross_from(pa, pb, xa, xb, v_at[0], v_at[1]) > 0.0);
        /* the edge out is (v, j) where v is on k's side, else (k, v); the leg ends in this triangle
         * where its end is on the same side of that edge as the corner left behind */
        const int stay = ccw[n] ? k : j, out = ccw[n] ? j : k;
        const double c_end = cpc_cross_from(at[2 * out], at[2 * out + 1], v_at[0], v_at[1], pa, pb);
        const double c_stay =
            cpc_cross_from(at[2 * out], at[2 * out + 1], v_at[0], v_at[1], at[2 * stay], at[2 * stay + 1]);
        ended = (c_end > 0.0) == (c_stay > 0.0);
        if (ended) {
            const uint corner_ids[3] = {ids[k], ids[j], v};
            const double corner_at[6] = {at[2 * k], at[2 * k + 1], at[2 * j], at[2 * j + 1], v_at[0], v_at[1]};
            if (!cpc_fmm_leg_end(fan, turn, corner_ids, corner_at, pa, pb, piv)) return 0;
        }
        o = ids[stay];
        oa = at[2 * stay];
        ob = at[2 * stay + 1];
        k = ccw[n] ? n : k;
        j = ccw[n] ? j : n;
    }
    if (!ended) return 0;
    const double ga = xa - piv->at[0], gb = xb - piv->at[1];
    const double whole = sigma + cpc_sqrt(ga * ga + gb * gb);
    for (int i = 0; i < n; ++i)
        if ((ids[i] != piv->vertex) &&
            !cpc_fmm_leg_keeps(piv, xa, xb, at[2 * i], at[2 * i + 1], fans[ids[i]], ccw[i], turn, whole, lim))
            return 0;
    return 1;
}

/* A pivot's candidate (from (pa, pb) at distance sigma_new, cpc_fmm_relax) checked where x would take
 * it, so that the strip is walked rarely: along its leg's strip (cpc_fmm_leg), from where that
 * starts (at the vertex's front distance where the leg starts at the vertex itself, or where that
 * is farther than the pivot's: another vertex than the limit's can end the strip), else along the
 * edge (u, x).  Returns the mode; the candidate and its source as cpc_fmm_bend_in_fan has them. */
CPC_FN int cpc_fmm_pivot_leg(const CPC_PRIVATE cpc_fmm_fan* fan, CPC_GLOBAL const float* dist,
                             CPC_GLOBAL const float* chord, const float radius, const uint w, const uint x,
                             const double el, const double xa, const double xb, const double pa, const double pb,
                             const double turn, const double len, const double du, const double along,
                             CPC_PRIVATE cpc_fmm_pivot* piv, CPC_PRIVATE double* cand, CPC_PRIVATE double* r_new,
                             CPC_PRIVATE double* sigma_new, CPC_PRIVATE double* cross, CPC_PRIVATE double* dot,
                             CPC_PRIVATE double* lim) {
    for (int k = 0; k < 4; ++k) lim[k] = k % 2 ? 0.0 : CPC_FMM_OPEN;
    if (cpc_fmm_leg(fan, w, x, el, xa, xb, pa, pb, turn, *sigma_new, piv, lim) &&
        fan->stamps[piv->vertex] == fan->stamp) {
        /* the start's front distance, where it has one: not the mark of a vertex out of reach (0,
         * below its chord) nor of one not reached yet (the radius) */
        const float dpf = dist[piv->vertex];
        const double dp = (double)dpf, qa = piv->at[0], qb = piv->at[1];
        const double sigma = (piv->own | (dp > *sigma_new)) ? dp : *sigma_new;
        const double r = cpc_sqrt((qa - xa) * (qa - xa) + (qb - xb) * (qb - xb));
        /* only a path shorter than the edge's: the edge's stays x's offer otherwise */
        if ((dpf >= chord[piv->vertex]) & (dpf < radius) & (sigma + r < along)) {
            *sigma_new = sigma;
            *r_new = r;
            *cand = sigma + r;
            *cross = xb * qa - xa * qb; /* x -> u with x -> the leg's start */
            *dot = xa * (xa - qa) + xb * (xb - qb);
            return CPC_FMM_PIVOT;
        }
    }
    for (int k = 0; k < 4; ++k) lim[k] = k % 2 ? 0.0 : CPC_FMM_OPEN;
    *cand = along;
    *r_new = len;
    *sigma_new = du;
    *cross = *dot = 0.0;
    return CPC_FMM_EDGE;
}

/* x takes distance nd (below keep) and window (phi, r, sigma, lim), x's distance so far being bound:
 * as its first window where nd is below bound (the first becoming the second where its source is
 * another), else as its second where the source is another. */
CPC_FMM_STEP void cpc_fmm_take(const float radius, CPC_GLOBAL float* dist, CPC_GLOBAL int* flags,
                               CPC_GLOBAL double* src, CPC_GLOBAL float* limits, CPC_GLOBAL uint* near,
                               CPC_GLOBAL uint* far, CPC_PRIVATE cpc_fmm_queue* q, CPC_GLOBAL uint* ball,
                               CPC_PRIVATE uint* size, const CPC_PRIVATE cpc_fmm_second* second, const uint x,
                               const float bound, const float nd, const double phi, const double r_new,
                               const double sigma_new, const CPC_PRIVATE double* lim) {
    const int reached = bound < radius;
    const double turn_from = phi - src[3 * (ulong)x], start_from = sigma_new - src[3 * (ulong)x + 2];
    const int other = !reached | !((turn_from < 0.0 ? -turn_from : turn_from) <= CPC_FMM_SAME_SOURCE) |
                      !((start_from < 0.0 ? -start_from : start_from) <= 1e-6 * (double)nd);
    if (!(nd < bound)) { /* x's second window, where the source is another */
        if (!other) return;
        second->dist[x] = nd;
        cpc_fmm_store(second->src, second->limits, x, phi, r_new, sigma_new, lim);
        flags[x] |= CPC_FMM_SECOND;
        cpc_fmm_push(flags, near, far, q, x, nd);
        return;
    }
    if (!reached) {
        ball[(*size)++] = x; /* reached for the first time */
    } else if (other) { /* the first window becomes the second */
        second->dist[x] = bound;
        for (int k = 0; k < 3; ++k) second->src[3 * (ulong)x + k] = src[3 * (ulong)x + k];
        for (int k = 0; k < 4; ++k) second->limits[4 * (ulong)x + k] = limits[4 * (ulong)x + k];
        flags[x] |= CPC_FMM_SECOND;
    }
    dist[x] = nd;
    cpc_fmm_store(src, limits, x, phi, r_new, sigma_new, lim);
    cpc_fmm_push(flags, near, far, q, x, nd);
}

/* Lays out the limiting vertex p of a line past u's limit on the counter-clockwise side (past_ccw)
 * or the clockwise one: at distance rho from the source (sa, -sb) and the angle lambda from u on
 * its side (counter-clockwise on the surface is turn in the frame), widened by the vertex's slack.
 * Fills piv (but its vertex) and returns rho. */
CPC_FMM_STEP double cpc_fmm_pivot_place(const CPC_PRIVATE cpc_fmm_from* from, const int past_ccw, const double turn,
                                        const double sa, const double sb, CPC_PRIVATE cpc_fmm_pivot* piv) {
    const double lambda = past_ccw ? from->limit[0] : -from->limit[2];
    const double rho = past_ccw ? from->limit[1] : from->limit[3];
    double sn, cs;
    cpc_sincos(turn * lambda, &sn, &cs);
    const double inv_r = from->r > 0.0 ? 1.0 / from->r : 0.0;
    const double da = -sa * inv_r, db = sb * inv_r; /* the unit direction from the source to u */
    piv->lambda = lambda;
    piv->rho = rho;
    piv->da = da;
    piv->db = db;
    piv->sa = sa;
    piv->sb = sb;
    piv->at[0] = sa + rho * (cs * da - sn * db);
    piv->at[1] = -sb + rho * (sn * da + cs * db);
    return rho;
}

/* The limits of a line through the window (win: cpc_fmm_window's) offset off_u from u (clockwise
 * in the frame, seen from the source): u's, turned by it, narrowed by u and w, which stay on their
 * sides up to their slacks (u unless the source). */
CPC_FMM_STEP void cpc_fmm_window_limits(const CPC_PRIVATE cpc_fmm_from* from, const double off_u, const double turn,
                                        const double w_slack, const CPC_PRIVATE double* win, CPC_PRIVATE double* lim) {
    const double offset = -turn * off_u, sa = win[3], sb = win[4], xa = win[5], xb = win[6], el = win[7];
    lim[0] = from->limit[0] - offset;
    lim[1] = from->limit[1];
    lim[2] = from->limit[2] + offset;
    lim[3] = from->limit[3];
    const int u_side = turn > 0.0 ? 0 : 2, w_side = 2 - u_side;
    if ((from->slack >= 0.0) & (from->r > 0.0) & (off_u + from->slack < lim[u_side])) {
        lim[u_side] = off_u + from->slack;
        lim[u_side + 1] = from->r;
    }
    if (w_slack >= 0.0) {
        const double qa = xa - sa, qb = xb + sb, pa = el - sa;
        const double c = qa * sb - qb * pa;
        const double off_w = cpc_angle_upper(c < 0.0 ? -c : c, qa * pa + qb * sb);
        if (off_w + w_slack < lim[w_side]) {
            lim[w_side] = off_w + w_slack;
            lim[w_side + 1] = cpc_sqrt(pa * pa + sb * sb);
        }
    }
}

/*
 * Offers x a distance through the window (u, w) of triangle (u, w, x),
 * laid out as the frame f has it; gamma the source's angle from the edge (u, w), where `facing` says it lies
 * beyond that edge.  The candidate is the window's when the straight line
 * crosses it within the beam's limits; past a limit, the path around the
 * limiting vertex; else the edge's (u becoming a pseudo-source); raised to
 * x's chord (unfolding across creases can otherwise cut corners).  x takes it
 * if it is below x's distance so far (or the radius), and with it its source:
 * the fan angle at x of its edge to u (x_to_u), turned by the angle at x
 * towards w's side (turn = +1: the triangle's orientation agrees with the
 * frame's) or the other (-1).
 */
CPC_FMM_STEP void cpc_fmm_relax(const float radius, CPC_GLOBAL float* dist, CPC_GLOBAL const float* chord,
                                CPC_GLOBAL int* flags, CPC_GLOBAL double* src, CPC_GLOBAL float* limits,
                                CPC_GLOBAL uint* near, CPC_GLOBAL uint* far, CPC_PRIVATE cpc_fmm_queue* q,
                                CPC_GLOBAL uint* ball, CPC_PRIVATE uint* size,
                                const CPC_PRIVATE cpc_fmm_from* from, const uint x, const CPC_PRIVATE cpc_fmm_frame* f,
                                const double gamma, const int facing, const uint w, const float w_fan,
                                const float x_to_u, const double turn, const float fan_x,
                                const CPC_PRIVATE cpc_fmm_fan* fan, const double angle_w,
                                const CPC_PRIVATE cpc_fmm_second* second) {
    const float bound = dist[x], cx = chord[x]; /* bound: radius while x is not reached */
    const double len = f->len, along = from->du + len;
    /* Left before the window is laid out where the outcome is already known: no candidate ends
     * below x's chord, and a window that cannot open (cpc_fmm_window's `valid`) leaves the edge's,
     * which x takes only if it is below x's distance. */
    if (!(cx < bound)) return;
    if (!(f->flat & facing) & !((float)along < bound)) return;
    double win[8];
    const int crosses = cpc_fmm_window(f, from->r, gamma, facing, win);
    const double through = cpc_sqrt(win[0]), via = from->sigma + through;
    int mode = (crosses & (via < along) & ((float)via < bound)) ? CPC_FMM_WINDOW : CPC_FMM_EDGE;
    /* every candidate is at least the straight line's (bent paths are longer) or the edge's: left
     * where that cannot beat the window x would give up for it */
    const int has_second = (flags[x] & CPC_FMM_SECOND) != 0;
    const float keep = has_second ? second->dist[x] : bound, least = (float)(mode == CPC_FMM_WINDOW ? via : along);
    if (!((least < cx ? cx : least) < keep)) return;
    const double sa = win[3], sb = win[4], xa = win[5], xb = win[6], el = win[7];
    double lim[4] = {CPC_FMM_OPEN, 0.0, CPC_FMM_OPEN, 0.0};
    double cand = along, r_new = len, sigma_new = from->du, cross = 0.0, dot = 0.0;
    cpc_fmm_pivot piv;
    double la = sa, lb = -sb; /* where the line to x starts: the source, or the vertex it bends around */
    if (mode == CPC_FMM_WINDOW) {
        const double w_slack = cpc_fan_slack(w_fan); /* here, where few candidates get: it divides */
        /* seen from the source: x is clockwise (in the frame) from u by off_u */
        const double off_u = cpc_angle_upper(win[1] < 0.0 ? 0.0 : win[1], sb * (xb + sb) - sa * (xa - sa));
        const double offset = -turn * off_u; /* x from u, counter-clockwise on the surface */
        const int past_ccw = !(offset < from->limit[0]), past_cw = !(offset > -from->limit[2]);
        if (past_ccw | past_cw) {
            const double rho = cpc_fmm_pivot_place(from, past_ccw, turn, sa, sb, &piv);
            const double pa = piv.at[0], pb = piv.at[1];
            const double gap = cpc_sqrt((pa - xa) * (pa - xa) + (pb - xb) * (pb - xb));
            const double around = from->sigma + rho + gap;
            /* the bent path's last leg, from p to x, is a line of a fresh beam from p that passes the
             * window's ends: it keeps to their sides as a line through the window does (u on the
             * frame's counter-clockwise side, w on its clockwise side), up to their slacks, else it is
             * shorter than any path (with no limits, the beam from p crossed saddles freely) */
            const double qa = xa - pa, qb = xb - pb;
            const int kept = cpc_fmm_keep_side(pa, pb, qa, qb, 0.0, 0.0, from->slack, 1, turn, lim) &
                             cpc_fmm_keep_side(pa, pb, qa, qb, el, 0.0, w_slack, 0, turn, lim);
            mode = (around < along) & kept ? CPC_FMM_PIVOT : CPC_FMM_EDGE;
            if (mode == CPC_FMM_EDGE)
                for (int k = 0; k < 4; ++k) lim[k] = k % 2 ? 0.0 : CPC_FMM_OPEN;
            if (mode == CPC_FMM_PIVOT) {
                la = pa;
                lb = pb;
                cand = around;
                r_new = gap;
                sigma_new = from->sigma + rho;
                cross = xb * pa - xa * pb; /* x -> u with x -> p */
                dot = xa * (xa - pa) + xb * (xb - pb);
            }
        } else {
            cand = via;
            r_new = through;
            sigma_new = from->sigma;
            cross = win[1] < 0.0 ? 0.0 : win[1];
            dot = win[2];
            cpc_fmm_window_limits(from, off_u, turn, w_slack, win, lim);
        }
    }
    const int pivot = mode == CPC_FMM_PIVOT;
    const double pivot_sigma = sigma_new;
    mode = cpc_fmm_bend_in_fan(fan, angle_w, turn, pivot ? -1.0 : gamma, la, lb, xa, xb, len, from->du, along, mode,
                               &cand, &r_new, &sigma_new, &cross, &dot, lim);
    float rounded = (float)cand;
    /* raised to the chord after rounding, as good as before it: rounding is monotonic */
    float nd = rounded < cx ? cx : rounded;
    if (!(nd < keep)) return;
    if (pivot & (mode == CPC_FMM_PIVOT) & (sigma_new == pivot_sigma)) {
        mode = cpc_fmm_pivot_leg(fan, dist, chord, radius, w, x, el, xa, xb, la, lb, turn, len, from->du, along, &piv,
                                 &cand, &r_new, &sigma_new, &cross, &dot, lim);
        rounded = (float)cand;
        nd = rounded < cx ? cx : rounded;
        if (!(nd < keep)) return;
    }
    /* the new source's direction at x: turned from x -> u by the angle of (cross, dot), to w's side of the
     * edge (x, u) where cross > 0; along the edge: u itself */
    const double beta = mode == CPC_FMM_EDGE ? 0.0 : cpc_angle_upper(cross < 0.0 ? -cross : cross, dot);
    const double phi = cpc_fan_wrap((double)x_to_u + (cross < 0.0 ? -turn : turn) * beta, fan_x);
    cpc_fmm_take(radius, dist, flags, src, limits, near, far, q, ball, size, second, x, bound, nd, phi, r_new, sigma_new,
                 lim);
}

/* The direction (fan angle) at seed v of the centre ps, where the centre lies in
 * triangle (v, a, b) (or on it); NaN where v's fan does not hold that triangle. */
CPC_FN double cpc_fmm_seed_angle(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* corner_offsets,
                                 CPC_GLOBAL const uint* corner_pairs, CPC_GLOBAL const float* corner_angles,
                                 CPC_GLOBAL const float* fans, const double* ps, const uint v, const uint a,
                                 const uint b) {
    if (fans[v] == 0.0f) return NAN;
    for (uint c = corner_offsets[v]; c < corner_offsets[v + 1]; ++c) {
        if (corner_pairs[2 * (ulong)c] != a || corner_pairs[2 * (ulong)c + 1] != b) continue;
        double A[3], C[3];
        for (int k = 0; k < 3; ++k) {
            A[k] = positions[3 * (ulong)a + k] - positions[3 * (ulong)v + k];
            C[k] = ps[k] - positions[3 * (ulong)v + k];
        }
        const double x0 = A[1] * C[2] - A[2] * C[1], x1 = A[2] * C[0] - A[0] * C[2], x2 = A[0] * C[1] - A[1] * C[0];
        const double turn = cpc_angle_upper(cpc_sqrt(x0 * x0 + x1 * x1 + x2 * x2), cpc_dot3(A, C));
        return cpc_fan_wrap((double)corner_angles[4 * (ulong)c] + turn, fans[v]);
    }
    return NAN;
}

/* Relaxes the corners of the triangles around u, just taken from the near queue. */
CPC_FN void cpc_fmm_relax_around(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* corner_offsets,
                                 CPC_GLOBAL const uint* corner_pairs, CPC_GLOBAL const float* corner_angles,
                                 CPC_GLOBAL const float* fans, const double* ps, const float radius, const uint stamp,
                                 CPC_GLOBAL uint* stamps, CPC_GLOBAL float* dist, CPC_GLOBAL float* chord,
                                 CPC_GLOBAL int* flags, CPC_GLOBAL double* src, CPC_GLOBAL float* limits,
                                 CPC_GLOBAL uint* near, CPC_GLOBAL uint* far, CPC_PRIVATE cpc_fmm_queue* q,
                                 CPC_GLOBAL uint* ball, CPC_PRIVATE uint* size,
                                 const CPC_PRIVATE cpc_fmm_second* second, const uint u, const int window) {
    /* window 1: u's second window */
    CPC_GLOBAL const double* u_src = window ? second->src : src;
    CPC_GLOBAL const float* u_limits = window ? second->limits : limits;
    const float du_f = window ? second->dist[u] : dist[u];
    const double du = (double)du_f;
    const double phi = u_src[3 * (ulong)u];
    const float fan = fans[u];
    cpc_fmm_from from;
    from.du = du;
    from.r = u_src[3 * (ulong)u + 1];
    from.sigma = u_src[3 * (ulong)u + 2];
    for (int k = 0; k < 4; ++k) from.limit[k] = (double)u_limits[4 * (ulong)u + k];
    from.slack = cpc_fan_slack(fan);
    const double start = from.sigma + from.r, base = start < du ? start : du;
    const double wrap = fan > 0.0f ? (double)fan : 0.0;
    cpc_fmm_fan ring;
    ring.positions = positions;
    ring.corner_offsets = corner_offsets;
    ring.corner_pairs = corner_pairs;
    ring.corner_angles = corner_angles;
    ring.fans = fans;
    ring.stamps = stamps;
    ring.stamp = stamp;
    ring.u = u;
    const double ux = positions[3 * (ulong)u], uy = positions[3 * (ulong)u + 1], uz = positions[3 * (ulong)u + 2];
    for (uint c = corner_offsets[u]; c < corner_offsets[u + 1]; ++c) {
        const uint a = corner_pairs[2 * (ulong)c], b = corner_pairs[2 * (ulong)c + 1];
        /* b through the window (u, a) and a through (u, b): the same two edge vectors */
        const int to_b = cpc_fmm_open(positions, ps, radius, stamp, stamps, dist, chord, flags, du_f, b);
        const int to_a = cpc_fmm_open(positions, ps, radius, stamp, stamps, dist, chord, flags, du_f, a);
        if (!to_a && !to_b) continue;
        CPC_GLOBAL const double* pa = positions + 3 * (ulong)a;
        CPC_GLOBAL const double* pb = positions + 3 * (ulong)b;
        const double ax = pa[0] - ux, ay = pa[1] - uy, az = pa[2] - uz;
        const double bx = pb[0] - ux, by = pb[1] - uy, bz = pb[2] - uz;
        const double aa = cpc_dot3s(ax, ay, az, ax, ay, az), bb = cpc_dot3s(bx, by, bz, bx, by, bz);
        const double ab = cpc_dot3s(ax, ay, az, bx, by, bz);
        const int reach_b = cpc_fmm_reach(to_b, base, dist[b], bb, ab);
        const int reach_a = cpc_fmm_reach(to_a, base, dist[a], aa, ab);
        if (!reach_a && !reach_b) continue;
        cpc_fmm_frame over_a, over_b;
        cpc_fmm_frames(aa, bb, ab, aa * bb - ab * ab, &over_a, &over_b);
        CPC_GLOBAL const float* angle = corner_angles + 4 * (ulong)c;
        /* the source's angle clockwise from (u, a), counter-clockwise from (u, b), within [0, fan) */
        double from_a = (double)angle[0] - phi, from_b = phi - (double)angle[1];
        from_a = from_a < 0.0 ? from_a + wrap : from_a;
        from_b = from_b < 0.0 ? from_b + wrap : from_b;
        const int facing_a = (fan != 0.0f) & (from_a >= 0.0) & (from_a < CPC_PI);
        const int facing_b = (fan != 0.0f) & (from_b >= 0.0) & (from_b < CPC_PI);
        if (reach_b)
            cpc_fmm_relax(radius, dist, chord, flags, src, limits, near, far, q, ball, size, &from, b, &over_a, from_a,
                          facing_a, a, fans[a], angle[2], 1.0, fans[b], &ring, (double)angle[0], second);
        if (reach_a)
            cpc_fmm_relax(radius, dist, chord, flags, src, limits, near, far, q, ball, size, &from, a, &over_b, from_b,
                          facing_b, b, fans[b], angle[3], -1.0, fans[a], &ring, (double)angle[1], second);
    }
}

/* Whether u's second window offers (next to) nothing its first does not, where the first's lines
 * are not limited: its source reaches the second's (both laid out around u, fan angles as the
 * unfolding's angles) by the second's start, so that no line from the second's source is shorter
 * than the first's to the same point (the triangle inequality; on smooth surfaces mostly the
 * first window's own edge, taken as a pseudo-source), or the two are one source seen along
 * directions less than CPC_FMM_HIDDEN_TURN apart, whose lines to u's neighbours differ by at most
 * that fraction of the edges.  Such a second window is kept (its distance bounds what x takes
 * as its second) but not relaxed: it cost as much as the first, for nothing. */
#define CPC_FMM_HIDDEN_TURN 3e-3

CPC_FN int cpc_fmm_second_hidden(CPC_GLOBAL const double* src, CPC_GLOBAL const float* limits,
                                 const CPC_PRIVATE cpc_fmm_second* second, const float fan, const uint u) {
    /* a limit names its vertex's distance from the source; an open one, none */
    if (!(fan > 0.0f) | (limits[4 * (ulong)u + 1] != 0.0f) | (limits[4 * (ulong)u + 3] != 0.0f)) return 0;
    CPC_GLOBAL const double* s1 = src + 3 * (ulong)u;
    CPC_GLOBAL const double* s2 = second->src + 3 * (ulong)u;
    double turn = s1[0] - s2[0];
    turn = turn < 0.0 ? -turn : turn;
    turn = turn > (double)fan - turn ? (double)fan - turn : turn;
    double sn, c = -1.0;
    if (turn < CPC_PI) cpc_sincos(turn, &sn, &c);
    const double apart2 = s1[1] * s1[1] + s2[1] * s2[1] - 2.0 * s1[1] * s2[1] * c;
    const double ahead = s2[2] - s1[2];
    /* up to a millionth of the start: a second window's source on the first's line, as rounded */
    const double reach = ahead * (1.0 + 1e-6);
    /* the same source seen along directions CPC_FMM_HIDDEN_TURN apart: the second's lines beat the
     * first's by at most that fraction of u's edges */
    const int same = (turn < CPC_FMM_HIDDEN_TURN) & ((ahead < 0.0 ? -ahead : ahead) <= 1e-6 * s2[1]);
    return same | ((ahead >= 0.0) & (reach * reach >= apart2));
}

/*
 * One bounded fmm front from the seeds.  Per-vertex state is valid where
 * stamps[v] == stamp (so nothing is cleared between fronts): dist, chord (to
 * the centre), flags (CPC_FMM_NEAR, _FAR, _RELAXED) and src (3 doubles: the
 * fan angle of the direction to the vertex's source, its distance to it, and
 * the distance the source starts at: 0, or a pseudo-source's own) and limits
 * (4 floats: how far lines from the source may turn counter-clockwise, as an
 * angle at the source, before they pass a vertex on its other side, and that
 * vertex's distance from the source; the same clockwise), and a second window in
 * dist2, src2 and limits2 (cpc_fmm_second).
 * corner_pairs holds, for each triangle around u (in corner_offsets' ranges),
 * its other two corners (a, b) in the triangle's order after u, and
 * corner_angles their fan angles (4 per corner), `fans` each vertex's fan's
 * signed angle, as mesh/corner_angles.hpp lays them out.  delta is the bucket
 * width (cpc_fmm_delta); near and far hold n uints each (n: the vertices).
 * Fills ball[] with the vertices reached (distance < radius) and returns
 * their number.
 */
CPC_FN uint cpc_fmm_front(CPC_GLOBAL const double* positions, CPC_GLOBAL const uint* corner_offsets,
                          CPC_GLOBAL const uint* corner_pairs, CPC_GLOBAL const float* corner_angles,
                          CPC_GLOBAL const float* fans, const uint n, const CPC_PRIVATE cpc_seeds* seeds,
                          const float radius, const float delta, const uint stamp, CPC_GLOBAL uint* stamps,
                          CPC_GLOBAL float* dist, CPC_GLOBAL float* chord, CPC_GLOBAL int* flags,
                          CPC_GLOBAL double* src, CPC_GLOBAL float* limits, CPC_GLOBAL float* dist2,
                          CPC_GLOBAL double* src2, CPC_GLOBAL float* limits2, CPC_GLOBAL uint* near,
                          CPC_GLOBAL uint* far, CPC_GLOBAL uint* ball) {
    if (!(radius > 0.0f)) return 0;
    cpc_fmm_second second;
    second.dist = dist2;
    second.src = src2;
    second.limits = limits2;
    double ps[3];
    for (int k = 0; k < 3; ++k) ps[k] = seeds->centre[k];
    uint size = 0;
    cpc_fmm_queue q;
    q.limit = delta < radius ? delta : radius;
    q.head = q.tail = q.count = q.far_size = 0;
    q.cap = n;
    for (uint i = 0; i < seeds->count; ++i) {
        const uint v = seeds->vertex[i];
        const float d = seeds->dist[i];
        if (!(d < radius)) continue;
        double pv[3];
        for (int k = 0; k < 3; ++k) pv[k] = positions[3 * (ulong)v + k];
        if (stamps[v] != stamp) {
            stamps[v] = stamp;
            flags[v] = 0;
            chord[v] = (float)cpc_distance3(pv, ps);
            ball[size++] = v;
        } else if (!(d < dist[v])) {
            continue;
        }
        dist[v] = d;
        const int corner = seeds->count == 3;
        src[3 * (ulong)v] = corner ? cpc_fmm_seed_angle(positions, corner_offsets, corner_pairs, corner_angles, fans,
                                                        ps, v, seeds->vertex[(i + 1) % 3], seeds->vertex[(i + 2) % 3])
                                   : 0.0;
        src[3 * (ulong)v + 1] = corner ? cpc_distance3(pv, ps) : 0.0;
        src[3 * (ulong)v + 2] = 0.0;
        for (int k = 0; k < 4; ++k) limits[4 * (ulong)v + k] = k % 2 ? 0.0f : CPC_FMM_OPEN;
        cpc_fmm_push(flags, near, far, &q, v, d);
    }
    for (;;) {
        if (q.count == 0) {
            if (q.far_size == 0) break;
            cpc_fmm_next_bucket(dist, flags, near, far, &q, radius, delta);
            continue;
        }
        const uint u = near[q.head];
        q.head = q.head + 1 == q.cap ? 0 : q.head + 1;
        q.count -= 1;
        flags[u] = (flags[u] & ~CPC_FMM_NEAR) | CPC_FMM_RELAXED;
        const int two = (flags[u] & CPC_FMM_SECOND) && !cpc_fmm_second_hidden(src, limits, &second, fans[u], u);
        for (int w = 0; w < 1 + two; ++w)
            cpc_fmm_relax_around(positions, corner_offsets, corner_pairs, corner_angles, fans, ps, radius, stamp,
                                 stamps, dist, chord, flags, src, limits, near, far, &q, ball, &size, &second, u, w);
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
