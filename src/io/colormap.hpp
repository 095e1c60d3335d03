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
    struct Lab {
        double L, a, b;
    };
    static Lab lab(uint8_t r, uint8_t g, uint8_t b);
    std::vector<Lab> anchors_;
};

// The standard map.
std::array<uint8_t, 3> colormap(double t);

// A linear channel value (clamped to [0, 1]) as 8-bit sRGB: srgb8 looks it up among thresholds,
// srgb8_formula rounds 255 times the sRGB curve; they agree on every double.
uint8_t srgb8(double linear);
uint8_t srgb8_formula(double linear);

}  // namespace cpc
