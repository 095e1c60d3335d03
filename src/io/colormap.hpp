// SPDX-License-Identifier: Apache-2.0
// Perceptually ordered colour maps for ln Q: a few anchor colours
// interpolated in OKLab (Ottosson 2020), so equal steps in value look like
// equal steps in colour.  Named maps, or a caller's gradient of sRGB anchors.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cpc {

// A colour in OKLab.
struct LabColour {
    double L, a, b;
};

class ColourMap {
public:
    // "flame" (dark blue through magenta and orange to pale yellow, the default),
    // "sea", "earth", "ice", "grey", or "#rrggbb,#rrggbb[,...]" (low to high).
    // Throws INVALID_PARAMETER naming the maps and the gradient form.
    static ColourMap parse(const std::string& spec);
    static const ColourMap& standard();

    // t in [0, 1] (clamped; NaN to the low end) to 8-bit sRGB.
    std::array<uint8_t, 3> operator()(double t) const;

private:
    friend class ColourLut;
    static LabColour lab(uint8_t r, uint8_t g, uint8_t b);
    LabColour at(double t) const;  // the colour at t, clamped as operator() does
    std::vector<LabColour> anchors_;
};

// A colour map's bytes tabulated over t in buckets of 2^-16: the same bytes as the map's for
// every t.  A bucket holds its colour where no channel's byte can change within it (the
// channels' spread over the bucket bounded from its ends and their curvature); the rest, the
// few where a byte changes, and t outside (0, 1), ask the map.  For millions of texels.
class ColourLut {
public:
    explicit ColourLut(const ColourMap& map);
    std::array<uint8_t, 3> operator()(double t) const {
        if (t > 0 && t < 1) {  // t * kBuckets is exact: its bucket, below kBuckets
            const uint32_t e = entries_[std::size_t(t * kBuckets)];
            if (e & kHeld) return {uint8_t(e), uint8_t(e >> 8), uint8_t(e >> 16)};
        }
        return map_(t);
    }
    double held_share() const;  // of the buckets

private:
    static constexpr int kBuckets = 1 << 16;
    static constexpr uint32_t kHeld = 1u << 24;
    ColourMap map_;
    std::vector<uint32_t> entries_;  // r | g << 8 | b << 16, and kHeld where the bucket holds one colour
};

// The standard map.
std::array<uint8_t, 3> colormap(double t);

// A linear channel value (clamped to [0, 1]) as 8-bit sRGB: srgb8 looks it up among thresholds,
// srgb8_formula rounds 255 times the sRGB curve; they agree on every double.
uint8_t srgb8(double linear);
uint8_t srgb8_formula(double linear);

}  // namespace cpc
