// Exact Poisson variates for any mean: inversion for small means, Hormann's
// PTRS transformed rejection (1993) for large ones.  No rounding of the mean.
#pragma once

#include <cstdint>

#include "util/philox.hpp"

namespace cpc {

uint64_t sample_poisson(double mean, PhiloxStream& rng);

}  // namespace cpc
