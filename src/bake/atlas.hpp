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

#include "bake/measure.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::bake {

struct AtlasOptions {
    int resolution = 2048;       // texels along each side of the square the atlas is packed for
    int padding = 4;             // texels kept free between charts and around the border
    double max_area_stretch = 2.0;  // charts exceeding this (or flipping) are split
    // Optional: told the share done, from inside each long loop (growing, flattening, packing,
    // measuring), on the calling thread; returning true stops (cpc::Error CANCELLED).
    std::function<bool(double)> progress;
    int threads = 0;             // charts flattened at once (0: every core); the atlas does not depend on it
    bool count_texels = true;    // efficiency and overlaps on the grid (false: 0, for a texel map to count)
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

}  // namespace cpc::bake
