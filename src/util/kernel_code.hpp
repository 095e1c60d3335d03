// The shared process code of kernels/cascade.cl compiled as C++, so the
// reference engine draws exactly what the device engine draws.  The OpenCL
// built-ins the file relies on are provided here with identical semantics.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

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
inline double cpc_sqrt(double x) { return std::sqrt(x); }          // correctly rounded (IEEE 754)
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
