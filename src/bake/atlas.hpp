// SPDX-License-Identifier: Apache-2.0
// UV atlases for meshes that have none: charts grown over nearly flat
// regions, each flattened by least-squares conformal maps (Lévy et al. 2002)
// with Eigen's sparse solvers, split until no triangle flips and area stretch
// stays bounded, then packed into the unit square with gutters.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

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

struct AtlasOptions {
    int resolution = 2048;       // texels along each side of the square the atlas is packed for
    int padding = 4;             // texels kept free between charts and around the border
    double max_area_stretch = 2.0;  // charts exceeding this (or flipping) are split
    // Optional: told the share done between phases; returning true stops (cpc::Error CANCELLED).
    std::function<bool(double)> progress;
    int threads = 0;             // charts flattened at once (0: every core); the atlas does not depend on it
};

struct Atlas {
    std::vector<double> corner_uvs;      // uv of corner k of triangle t at [6t + 2k, 6t + 2k + 2), in [0, 1]
    std::vector<uint32_t> triangle_chart;  // chart of each triangle
    AtlasQuality quality;
};

// Generates an atlas for the mesh.  Deterministic: the same mesh gives the
// same atlas, on any thread count.  Triangles without surface area join a chart sharing one of
// their vertices, at that chart's uvs.  Throws cpc::Error when the mesh
// cannot be parameterised or the charts do not fit the resolution.
Atlas generate_atlas(const MeshData& mesh, const AtlasOptions& options);

// The quality of any per-corner parameterisation of the mesh (its own uvs
// included, with their islands as charts: bake/uv_islands.hpp), efficiency
// and overlaps counted on a resolution x resolution grid; triangle_chart may
// be empty (one orientation for the whole mesh is then taken from the
// area-weighted majority, and `charts` is reported as 0).  Each chart's
// orientation is the one holding most of its area: a mirrored chart counts
// once as mirrored, its triangles not as flipped.  Triangles with no surface
// area are counted for efficiency only.
AtlasQuality measure_atlas(const MeshData& mesh, const std::vector<double>& corner_uvs,
                           const std::vector<uint32_t>& triangle_chart, int resolution);

}  // namespace cpc::bake
