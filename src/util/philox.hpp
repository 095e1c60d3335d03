// Philox4x32-10 (Salmon et al., SC'11): a counter-based generator, so every
// random number is a pure function of (key, counter).  The same arithmetic is
// written in kernels/philox.cl for the device engine.
#pragma once

#include <array>
#include <cstdint>

namespace cpc {

using PhiloxCounter = std::array<uint32_t, 4>;
using PhiloxKey = std::array<uint32_t, 2>;

inline PhiloxCounter philox4x32_10(PhiloxCounter ctr, PhiloxKey key) {
    constexpr uint32_t M0 = 0xD2511F53u, M1 = 0xCD9E8D57u;
    constexpr uint32_t W0 = 0x9E3779B9u, W1 = 0xBB67AE85u;
    for (int round = 0; round < 10; ++round) {
        const uint64_t p0 = uint64_t(M0) * ctr[0];
        const uint64_t p1 = uint64_t(M1) * ctr[2];
        ctr = {uint32_t(p1 >> 32) ^ ctr[1] ^ key[0], uint32_t(p1), uint32_t(p0 >> 32) ^ ctr[3] ^ key[1],
               uint32_t(p0)};
        key[0] += W0;
        key[1] += W1;
    }
    return ctr;
}

// A uniform double in the open interval (0, 1) from two 32-bit words.
inline double uniform_open(uint32_t hi, uint32_t lo) {
    // 52 bits so that bits + 0.5 is exact: the result is never 0 or 1.
    const uint64_t bits = ((uint64_t(hi) << 32) | lo) >> 12;
    return (double(bits) + 0.5) * (1.0 / 4503599627370496.0);
}

// A stream of uniforms for one purpose: the counter's first three words name
// it (e.g. vertex, multiplier, purpose), the fourth counts blocks.
class PhiloxStream {
public:
    PhiloxStream(uint64_t seed, uint32_t a, uint32_t b, uint32_t c)
        : key_{uint32_t(seed), uint32_t(seed >> 32)}, ctr_{a, b, c, 0} {}

    double uniform() {
        if (used_ == 4) refill();
        const uint32_t hi = block_[used_], lo = block_[used_ + 1];
        used_ += 2;
        return uniform_open(hi, lo);
    }

private:
    void refill() {
        block_ = philox4x32_10(ctr_, key_);
        ++ctr_[3];
        used_ = 0;
    }

    PhiloxKey key_;
    PhiloxCounter ctr_;
    PhiloxCounter block_{};
    int used_ = 4;
};

}  // namespace cpc
