// SPDX-License-Identifier: Apache-2.0
// The shared process code of kernels/cascade.cl compiled as C++, so the
// reference engine draws exactly what the device engine draws.  The OpenCL
// built-ins the file relies on are provided here with identical semantics.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace cpc::kc {

typedef uint32_t uint;
typedef uint64_t ulong;
static_assert(sizeof(long) == 8, "OpenCL long is 64 bits");

inline ulong cpc_as_ulong(double x) {
    ulong u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}
inline double cpc_as_double(ulong u) {
    double x;
    std::memcpy(&x, &u, sizeof x);
    return x;
}
// Correctly rounded (IEEE 754).  On SSE2 the instruction itself: std::sqrt keeps
// a branch to set errno for negative arguments, a cost in the fronts' inner loop.
#ifdef __SSE2__
inline double cpc_sqrt(double x) { return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x))); }
#else
inline double cpc_sqrt(double x) { return std::sqrt(x); }
#endif
inline long cpc_round_to_long(float x) { return long(std::nearbyint(x)); }  // round to nearest even

#define CPC_FN inline
#define CPC_PRIVATE
#define CPC_CONSTANT
#define CPC_GLOBAL
#include "cascade.cl"
#include "metric.cl"
#undef CPC_FN
#undef CPC_PRIVATE
#undef CPC_CONSTANT
#undef CPC_GLOBAL

}  // namespace cpc::kc
