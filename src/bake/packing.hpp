// SPDX-License-Identifier: Apache-2.0
// Packing: flattened charts turned to their smallest bounding rectangle and
// dropped, largest first, at the lowest spot they fit in the square (any of
// four quarter turns; past the first 512 charts, on top of those placed),
// with the scale searched so that they fill it.
#pragma once

#include <cstdint>
#include <vector>

#include "bake/atlas.hpp"
#include "bake/charts.hpp"
#include "bake/phase.hpp"

namespace cpc::bake {

// Places the charts (uvs in surface units) in the unit square, all at one
// texel density, `padding` texels apart: writes the uv of corner k of each
// chart's triangle t at corner_uvs[6t + 2k, 6t + 2k + 2) and the triangle's
// chart at triangle_chart[t] (both sized by the caller).  The same result on
// any thread count.  Throws cpc::Error when the charts do not fit.  Reports
// after each chart placed, each trial packing an equal share.
void pack_charts(const std::vector<Chart>& charts, const AtlasOptions& o, std::vector<double>& corner_uvs,
                 std::vector<uint32_t>& triangle_chart, const Phase& phase);

}  // namespace cpc::bake
