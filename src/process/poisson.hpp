// SPDX-License-Identifier: Apache-2.0
// Exact Poisson variates for any mean (kernels/cascade.cl: inversion below a
// mean of 10, Hormann's PTRS transformed rejection above).  No rounding of the mean.
#pragma once

#include <cstdint>

#include "util/philox.hpp"

namespace cpc {

inline uint64_t sample_poisson(double mean, PhiloxStream& rng) { return kc::cpc_poisson(mean, rng.raw()); }

}  // namespace cpc
