// SPDX-License-Identifier: Apache-2.0
// Measuring: how faithful a parameterisation is (stretch, flips, mirrored
// charts) and how well it fills its square (efficiency, overlaps).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "bake/phase.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::bake {

// How faithful a parameterisation is.  Stretch is measured per triangle with
// the atlas scaled so that its total uv area equals the mesh's area:
// area stretch max(a_uv / a_3d, a_3d / a_uv) (1 = area kept), angle stretch
// sigma_max / sigma_min of the map's Jacobian (1 = conformal); means weighted
// by surface area.  Degenerate triangles (no surface area) are not measured.
struct AtlasQuality {
    std::size_t charts = 0;
    double efficiency = 0;  // share of the square's texels whose centre lies in a triangle
    std::size_t flipped_triangles = 0;  // uv orientation opposite to the chart's
    std::size_t mirrored_charts = 0;    // charts whose uvs run clockwise: mirror images of the surface
    std::size_t overlapping_texels = 0; // texel centres inside triangles of two or more charts
    double area_stretch_mean = 1, area_stretch_max = 1;
    double angle_stretch_mean = 1, angle_stretch_max = 1;
};

// The quality of any per-corner parameterisation of the mesh (its own uvs
// included, with their islands as charts: bake/uv_islands.hpp), efficiency
// and overlaps counted on a resolution x resolution grid; triangle_chart may
// be empty (one orientation for the whole mesh is then taken from the
// area-weighted majority, and `charts` is reported as 0).  Each chart's
// orientation is the one holding most of its area: a mirrored chart counts
// once as mirrored, its triangles not as flipped.  Triangles with no surface
// area are counted for efficiency only.  The texels are counted on `threads`
// threads (0: every core), the same on any count.
AtlasQuality measure_atlas(const MeshData& mesh, const std::vector<double>& corner_uvs,
                           const std::vector<uint32_t>& triangle_chart, int resolution,
                           const Phase& phase = Phase(), int threads = 1);

}  // namespace cpc::bake
