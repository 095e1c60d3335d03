// A perceptually ordered colour map for ln Q: a handful of anchor colours
// interpolated in OKLab (Ottosson 2020), so equal steps in value look like
// equal steps in colour.  Dark blue (low) through magenta and orange to pale
// yellow (high).
#pragma once

#include <array>
#include <cstdint>

namespace cpc {

// t in [0, 1] (clamped) to 8-bit sRGB.
std::array<uint8_t, 3> colormap(double t);

}  // namespace cpc
