// SPDX-License-Identifier: Apache-2.0
// Flattening: each grown chart mapped to the plane by least-squares conformal
// maps (Levy et al. 2002) with Eigen's sparse solvers, and split in two until
// no triangle flips, no fan wraps, the boundary does not cross itself and
// area stretch stays bounded.
#pragma once

#include <cstdint>
#include <vector>

#include "bake/atlas.hpp"
#include "bake/charts.hpp"
#include "bake/phase.hpp"

namespace cpc::bake {

// Every grown chart flattened (and split) on all threads; the pieces come in
// grown order, the same on any thread count.  Uvs in surface units.  Reports
// the share of grown charts done.
std::vector<Chart> flatten_all(const Surface& s, std::vector<std::vector<uint32_t>> grown, const AtlasOptions& o,
                               const Phase& phase);

// The sum over the chart's interior vertices of |2 pi - the angles around
// it|: the total absolute curvature (radians) the flattening must absorb.
double total_curvature(const Surface& s, const std::vector<uint32_t>& faces);

// Faces without area join a chart holding one of their vertices, at that
// chart's uvs; those touching no chart become charts of their own, collapsed
// to a point.
void attach_degenerate(const Surface& s, std::vector<Chart>& charts);

}  // namespace cpc::bake
