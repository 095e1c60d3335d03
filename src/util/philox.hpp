// SPDX-License-Identifier: Apache-2.0
// Philox4x32-10 streams for host code, from the shared kernels/cascade.cl:
// every random number is a pure function of (key, counter).
#pragma once

#include <array>
#include <cstdint>

#include "util/kernel_code.hpp"

namespace cpc {

using PhiloxCounter = std::array<uint32_t, 4>;
using PhiloxKey = std::array<uint32_t, 2>;

inline PhiloxCounter philox4x32_10(PhiloxCounter ctr, PhiloxKey key) {
    PhiloxCounter out;
    kc::cpc_philox(ctr.data(), key[0], key[1], out.data());
    return out;
}

// A stream of uniforms in (0, 1) for one purpose: the counter's first three
// words name it (e.g. vertex, multiplier, purpose), the fourth counts blocks.
class PhiloxStream {
public:
    PhiloxStream(uint64_t seed, uint32_t a, uint32_t b, uint32_t c) { kc::cpc_stream_init(&s_, seed, a, b, c); }
    double uniform() { return kc::cpc_uniform(&s_); }
    kc::cpc_stream* raw() { return &s_; }

private:
    kc::cpc_stream s_;
};

}  // namespace cpc
