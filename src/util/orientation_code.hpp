// SPDX-License-Identifier: Apache-2.0
// kernels/orientation.cl (the oriented patterns' exponential map) compiled as
// C++ beside kernel_code.hpp's process code and built-ins, so the reference's
// oriented fronts are the device's, bit for bit.  Apart from kernel_code.hpp
// so that only the oriented fronts' sources depend on the file.
#pragma once

#include <cmath>

#include "util/kernel_code.hpp"

namespace cpc::kc {

#define CPC_FN inline
#define CPC_PRIVATE
#define CPC_GLOBAL
#include "orientation.cl"
#undef CPC_FN
#undef CPC_PRIVATE
#undef CPC_GLOBAL

}  // namespace cpc::kc
