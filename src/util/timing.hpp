// SPDX-License-Identifier: Apache-2.0
// Wall-clock seconds for the timings the info structs report.
#pragma once

#include <chrono>

namespace cpc {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace cpc
