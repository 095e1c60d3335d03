// SPDX-License-Identifier: Apache-2.0
/*
 * cascade.cl - the random process of a compound Poisson cascade, written once
 * for both engines: OpenCL C 1.2 (with cl_khr_fp64) for the device engine, and
 * C++17 for the reference engine (src/process/kernel_code.hpp includes this
 * file).  Counter-based Philox4x32-10 streams, portable log/exp made of IEEE
 * operations that are correctly rounded everywhere (+ - * / sqrt), exact
 * Poisson counts, the multiplier laws, the patterns and the fixed point.
 * Identical source and FP_CONTRACT OFF give bit-identical multipliers on every
 * device.
 */
#ifndef CPC_CASCADE_CL
#define CPC_CASCADE_CL

#ifdef __OPENCL_VERSION__
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF
#define CPC_FN static inline
#define CPC_PRIVATE __private
#define CPC_CONSTANT __constant
#define CPC_GLOBAL __global
#define cpc_as_ulong(x) as_ulong(x)
#define cpc_as_double(x) as_double(x)
#define cpc_sqrt(x) sqrt(x)
#define cpc_round_to_long(x) convert_long_rte(x)
#endif

/* ---- Philox4x32-10 (Salmon, Moraes, Dror, Shaw, SC'11) ---------------- */

typedef struct cpc_stream {
    uint key0, key1;
    uint c0, c1, c2, c3; /* counter: c0..c2 name the use, c3 counts blocks */
    uint b[4];           /* the current block of output */
    int used;
} cpc_stream;

CPC_FN void cpc_philox(uint ctr[4], uint k0, uint k1, uint out[4]) {
    uint x0 = ctr[0], x1 = ctr[1], x2 = ctr[2], x3 = ctr[3];
    for (int round = 0; round < 10; ++round) {
        const ulong p0 = (ulong)0xD2511F53u * x0;
        const ulong p1 = (ulong)0xCD9E8D57u * x2;
        const uint y0 = (uint)(p1 >> 32) ^ x1 ^ k0;
        const uint y2 = (uint)(p0 >> 32) ^ x3 ^ k1;
        x1 = (uint)p1;
        x3 = (uint)p0;
        x0 = y0;
        x2 = y2;
        k0 += 0x9E3779B9u;
        k1 += 0xBB67AE85u;
    }
    out[0] = x0;
    out[1] = x1;
    out[2] = x2;
    out[3] = x3;
}

CPC_FN void cpc_stream_init(CPC_PRIVATE cpc_stream* s, ulong seed, uint a, uint b, uint c) {
    s->key0 = (uint)seed;
    s->key1 = (uint)(seed >> 32);
    s->c0 = a;
    s->c1 = b;
    s->c2 = c;
    s->c3 = 0;
    s->used = 4;
}

/* A uniform in the open interval (0, 1): 52 random bits plus one half, exact. */
CPC_FN double cpc_uniform(CPC_PRIVATE cpc_stream* s) {
    if (s->used == 4) {
        uint ctr[4];
        ctr[0] = s->c0;
        ctr[1] = s->c1;
        ctr[2] = s->c2;
        ctr[3] = s->c3;
        cpc_philox(ctr, s->key0, s->key1, s->b);
        s->c3 += 1;
        s->used = 0;
    }
    const ulong bits = ((((ulong)s->b[s->used]) << 32) | (ulong)s->b[s->used + 1]) >> 12;
    s->used += 2;
    return ((double)bits + 0.5) * (1.0 / 4503599627370496.0);
}

/* ---- portable math: only correctly rounded IEEE operations ------------ */

#define CPC_LN2_HI 6.93147180369123816490e-01 /* high bits of ln 2, exact in k * hi */
#define CPC_LN2_LO 1.90821492927058770002e-10
#define CPC_SQRT2 1.41421356237309504880

/* ln x for finite x > 0 (the callers never pass other values). */
CPC_FN double cpc_log(double x) {
    ulong bits = cpc_as_ulong(x);
    int e = (int)((bits >> 52) & 0x7ff);
    if (e == 0) { /* subnormal: scale up by 2^54 */
        x = x * 18014398509481984.0;
        bits = cpc_as_ulong(x);
        e = (int)((bits >> 52) & 0x7ff) - 54;
    }
    e -= 1023;
    double m = cpc_as_double((bits & 0x000fffffffffffffUL) | 0x3ff0000000000000UL); /* [1, 2) */
    if (m > CPC_SQRT2) {
        m = m * 0.5;
        e += 1;
    }
    /* ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.1716 */
    const double s = (m - 1.0) / (m + 1.0);
    const double z = s * s;
    double p = 1.0 / 25.0;
    p = p * z + 1.0 / 23.0;
    p = p * z + 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z + 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z + 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z + 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z + 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    const double lm = 2.0 * s + 2.0 * s * z * p;
    const double k = (double)e;
    return k * CPC_LN2_HI + (lm + k * CPC_LN2_LO);
}

/* e^x; 0 below -745, +inf above 709.78. */
CPC_FN double cpc_exp(double x) {
    if (x < -745.0) return 0.0;
    if (x > 709.78) return cpc_as_double(0x7ff0000000000000UL); /* +inf */
    const double kf = x * 1.44269504088896340736;
    const double k = (double)(long)(kf < 0.0 ? kf - 0.5 : kf + 0.5);
    const double r = (x - k * CPC_LN2_HI) - k * CPC_LN2_LO; /* |r| <= 0.347 */
    double p = 1.0 / 6227020800.0;                         /* 1/13! */
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    /* 2^k in two steps so that k down to -1074 stays representable */
    const long ki = (long)k;
    const long k1 = ki / 2, k2 = ki - k1;
    const double s1 = cpc_as_double((ulong)(k1 + 1023) << 52);
    const double s2 = cpc_as_double((ulong)(k2 + 1023) << 52);
    return p * s1 * s2;
}

/* ln k! : the sum of logs for small k, Stirling's series beyond. */
CPC_FN double cpc_log_factorial(double k) {
    if (k < 16.0) {
        double s = 0.0;
        for (double i = 2.0; i <= k; i += 1.0) s += cpc_log(i);
        return s;
    }
    const double x = k + 1.0, ix = 1.0 / x, ix2 = ix * ix;
    const double series = ix * (1.0 / 12.0 - ix2 * (1.0 / 360.0 - ix2 * (1.0 / 1260.0 - ix2 / 1680.0)));
    return (x - 0.5) * cpc_log(x) - x + 0.91893853320467274178 + series;
}

/* ---- exact Poisson variates ------------------------------------------- */

/* Inversion of the uniform u, for 0 < mean < 10. */
CPC_FN ulong cpc_poisson_inversion(double mean, double u) {
    /* e^-mean >= 1 - mean: most draws at the tiny per-vertex means end here, without exp */
    if (u <= 1.0 - mean) return 0;
    double p = cpc_exp(-mean), cdf = p;
    ulong k = 0;
    while (u > cdf) {
        k += 1;
        p = p * mean / (double)k;
        const double next = cdf + p;
        if (next == cdf) break; /* the tail is below double resolution */
        cdf = next;
    }
    return k;
}

/* Inversion for means below 10 (one uniform), Hormann's PTRS (1993) above. */
CPC_FN ulong cpc_poisson(double mean, CPC_PRIVATE cpc_stream* s) {
    if (!(mean > 0.0)) return 0;
    if (mean < 10.0) return cpc_poisson_inversion(mean, cpc_uniform(s));
    const double slam = cpc_sqrt(mean), loglam = cpc_log(mean);
    const double b = 0.931 + 2.53 * slam;
    const double a = -0.059 + 0.02483 * b;
    const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
    const double vr = 0.9277 - 3.6224 / (b - 2.0);
    for (;;) {
        const double u = cpc_uniform(s) - 0.5;
        const double v = cpc_uniform(s);
        const double us = 0.5 - (u < 0.0 ? -u : u);
        const double kf = (2.0 * a / us + b) * u + mean + 0.43;
        if (kf < 0.0) continue;
        const double k = (double)(long)kf; /* floor for kf >= 0 */
        if (us >= 0.07 && v <= vr) return (ulong)k;
        if (us < 0.013 && v > us) continue;
        if (cpc_log(v) + cpc_log(inv_alpha) - cpc_log(a / (us * us) + b) <=
            -mean + k * loglam - cpc_log_factorial(k))
            return (ulong)k;
    }
}

/* ---- multiplier laws (MODEL.md §3) -------------------------------------- */

#define KC_LAW_LOGNORMAL 0
#define KC_LAW_LOGPOISSON 1
#define KC_LAW_GAMMA 2
#define KC_LAW_UNIFORM 3
#define KC_LAW_TWOPOINT 4

/* The law as the sampler needs it; the host derives every constant once.
 * p[0..5] by law: lognormal (sigma, -sigma^2/2); logpoisson (lambda,
 * lambda (1 - beta), ln beta); gamma (k, ln k); uniform (1 - a, 2 a);
 * twopoint (p, ln w1, ln w2).  The samplers read a private copy: an item
 * with maps has its own. */
typedef struct cpc_law_desc {
    int kind;
    double p[6];
} cpc_law_desc;

/* Marsaglia's polar method: a standard normal from uniforms, no trigonometry. */
CPC_FN double cpc_normal(CPC_PRIVATE cpc_stream* s) {
    for (;;) {
        const double v1 = 2.0 * cpc_uniform(s) - 1.0, v2 = 2.0 * cpc_uniform(s) - 1.0;
        const double q = v1 * v1 + v2 * v2;
        if (q < 1.0 && q > 0.0) return v1 * cpc_sqrt(-2.0 * cpc_log(q) / q);
    }
}

/* ln of a Gamma(k, 1) variate: Marsaglia and Tsang (2000), boosted for k < 1. */
CPC_FN double cpc_log_gamma_variate(double k, CPC_PRIVATE cpc_stream* s) {
    double boost = 0.0;
    if (k < 1.0) {
        boost = cpc_log(cpc_uniform(s)) / k;
        k = k + 1.0;
    }
    const double d = k - 1.0 / 3.0, c = 1.0 / cpc_sqrt(9.0 * d);
    for (;;) {
        double x, v;
        do {
            x = cpc_normal(s);
            v = 1.0 + c * x;
        } while (v <= 0.0);
        v = v * v * v;
        const double u = cpc_uniform(s);
        if (cpc_log(u) < 0.5 * x * x + d - d * v + d * cpc_log(v)) return cpc_log(d * v) + boost;
    }
}

CPC_FN double cpc_sample_log_w(int kind, CPC_PRIVATE const double* p, CPC_PRIVATE cpc_stream* s) {
    if (kind == KC_LAW_LOGNORMAL) return p[1] + p[0] * cpc_normal(s);
    if (kind == KC_LAW_LOGPOISSON) return p[1] + (double)cpc_poisson(p[0], s) * p[2];
    if (kind == KC_LAW_GAMMA) return cpc_log_gamma_variate(p[0], s) - p[1];
    if (kind == KC_LAW_UNIFORM) return cpc_log(p[0] + p[1] * cpc_uniform(s));
    return cpc_uniform(s) < p[0] ? p[1] : p[2];
}

/* ---- the cascade ---------------------------------------------------------- */

#define CPC_STREAM_COUNT 0x636f756eu
#define CPC_STREAM_MULTIPLIER 0x6d756c74u

/* A Poisson count drawn from the stream (seed, item, 0, purpose). */
CPC_FN uint cpc_count(ulong seed, uint item, uint purpose, double mean) {
    cpc_stream s;
    cpc_stream_init(&s, seed, item, 0u, purpose);
    const ulong n = cpc_poisson(mean, &s);
    return n > 0xffffffffUL ? 0xffffffffu : (uint)n;
}

/* Number of multipliers centred at vertex `vertex` (its input index). */
CPC_FN uint cpc_count_at(ulong seed, uint vertex, double mean) { return cpc_count(seed, vertex, CPC_STREAM_COUNT, mean); }

/* The index-th multiplier of vertex `vertex`: its radius r (float), 1/r
 * (float, rounded once from double) and ln W (float).  inv_l2 = l^-2 and
 * span = l^-2 - L^-2: r = (l^-2 - u span)^(-1/2). */
CPC_FN void cpc_draw_radius(CPC_PRIVATE cpc_stream* s, double inv_l2, double span, CPC_PRIVATE float* radius,
                            CPC_PRIVATE float* inv_radius) {
    const double u = cpc_uniform(s);
    const double q = cpc_sqrt(inv_l2 - u * span);
    *radius = (float)(1.0 / q);
    *inv_radius = (float)q;
}

CPC_FN void cpc_multiplier_at(ulong seed, uint vertex, uint index, double inv_l2, double span, int law,
                              CPC_PRIVATE const double* law_p, CPC_PRIVATE float* radius,
                              CPC_PRIVATE float* inv_radius, CPC_PRIVATE float* log_w) {
    cpc_stream s;
    cpc_stream_init(&s, seed, vertex, index, CPC_STREAM_MULTIPLIER);
    cpc_draw_radius(&s, inv_l2, span, radius, inv_radius);
    *log_w = (float)cpc_sample_log_w(law, law_p, &s);
}

/* Centres on the surface: the count of triangle `triangle` (mean = density x
 * its area), and its index-th multiplier with a uniform point inside it,
 * barycentric (b1, b2) for the corners 1 and 2. */
#define CPC_STREAM_TRIANGLE_COUNT 0x74636e74u
#define CPC_STREAM_TRIANGLE_MULTIPLIER 0x746d756cu

CPC_FN uint cpc_count_in_triangle(ulong seed, uint triangle, double mean) {
    return cpc_count(seed, triangle, CPC_STREAM_TRIANGLE_COUNT, mean);
}

CPC_FN void cpc_multiplier_in_triangle(ulong seed, uint triangle, uint index, double inv_l2, double span, int law,
                                       CPC_PRIVATE const double* law_p, CPC_PRIVATE float* radius,
                                       CPC_PRIVATE float* inv_radius, CPC_PRIVATE float* log_w,
                                       CPC_PRIVATE double* b1, CPC_PRIVATE double* b2) {
    cpc_stream s;
    cpc_stream_init(&s, seed, triangle, index, CPC_STREAM_TRIANGLE_MULTIPLIER);
    cpc_draw_radius(&s, inv_l2, span, radius, inv_radius);
    double x = cpc_uniform(&s), y = cpc_uniform(&s);
    if (x + y > 1.0) { /* fold the square onto the triangle: uniform in area */
        x = 1.0 - x;
        y = 1.0 - y;
    }
    *b1 = x;
    *b2 = y;
    *log_w = (float)cpc_sample_log_w(law, law_p, &s);
}

/* ---- curvature-adapted density ------------------------------------------ */

/* The area of a geodesic ball of radius r where the Gaussian curvature is K,
 * over the plane's pi r^2, as a function of x = K r^2: on the surface of
 * constant curvature K it is (sin t / t)^2 with t = sqrt(x) / 2 (K > 0; the
 * whole sphere, 4 / x, once r passes pi / sqrt(K)) and (sinh t / t)^2 (K < 0),
 * 1 - x/12 + ... either way.  A series in -x/4 and cpc_exp only, so every
 * device gets the same bits. */
CPC_FN double cpc_ball_area_ratio(double x) {
    if (x >= 9.86960440108935862) return 4.0 / x; /* pi^2 */
    const double z = -0.25 * x;                   /* -t^2 for spheres, t^2 for saddles */
    if (z > 2.5) {
        const double t = cpc_sqrt(z);
        const double s = (cpc_exp(t) - cpc_exp(-t)) * 0.5 / t;
        return s * s;
    }
    /* sin t / t or sinh t / t = 1 + z/(2 3) (1 + z/(4 5) (1 + ...)); |z| <= 2.5, 12 terms: below 1e-17 */
    double p = 1.0;
    for (int n = 12; n >= 1; --n) p = 1.0 + z * p / (double)((2 * n) * (2 * n + 1));
    return p * p;
}

/* The density factor that gives a ball of radius r the plane's expected
 * coverage: the inverse of the area ratio, kept within [1/4, 4] so that a
 * vertex's noisy curvature estimate cannot run away. */
CPC_FN double cpc_curvature_density_factor(double x) {
    const double f = 1.0 / cpc_ball_area_ratio(x);
    return f > 4.0 ? 4.0 : (f < 0.25 ? 0.25 : f);
}

/* The uniform that thins the index-th candidate multiplier of an item down
 * to the curvature-adapted density: its own stream, so the multipliers kept
 * are the ones the plain cascade would draw. */
#define CPC_STREAM_THINNING 0x7468696eu

CPC_FN double cpc_thinning_uniform(ulong seed, uint item, uint index) {
    cpc_stream s;
    cpc_stream_init(&s, seed, item, index, CPC_STREAM_THINNING);
    return cpc_uniform(&s);
}

/* ---- patterns and the fixed point ----------------------------------------- */

#define KC_PATTERN_DISK 0
#define KC_PATTERN_CONE 1
#define KC_PATTERN_SMOOTH 2
#define KC_PATTERN_GAUSSIAN 3

CPC_FN float cpc_pattern(int kind, float rho) {
    if (kind == KC_PATTERN_DISK) return 1.0f;
    if (kind == KC_PATTERN_CONE) return 1.0f - rho;
    if (kind == KC_PATTERN_SMOOTH) {
        const float t = 1.0f - rho * rho;
        return t * t;
    }
    return (float)cpc_exp(-4.5 * (double)(rho * rho));
}

/* ln W f(d/r) in units of 2^-32, rounded to nearest even: order-free sums. */
CPC_FN long cpc_fixed_point(float contribution) {
    return cpc_round_to_long(contribution * 4294967296.0f);
}

#endif /* CPC_CASCADE_CL */
