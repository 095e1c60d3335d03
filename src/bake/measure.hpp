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
// threads (0: every core), the same on any count.  Without count_texels the grid is not
// rasterised (efficiency and overlapping_texels stay 0): for a caller whose texel map
// (bake/texel_map.hpp) counts them in its own pass over the same texels.
AtlasQuality measure_atlas(const MeshData& mesh, const std::vector<double>& corner_uvs,
                           const std::vector<uint32_t>& triangle_chart, int resolution,
                           const Phase& phase = Phase(), int threads = 1, bool count_texels = true);

// Which charts hold each texel's centre, as far as it matters: none, one (which), or two or
// more.  add() is told of one triangle's chart holding texel j's centre and returns what
// that changed: kFirst (the texel's first chart), kShared (its second), or kSame.
class CentreCharts {
public:
    enum Change { kSame, kFirst, kShared };
    explicit CentreCharts(std::size_t texels) : holder_(texels, 0) {}
    Change add(std::size_t j, uint32_t chart) { return add_to(holder_[j], chart); }
    // The same on a cell of the caller's (0 when no chart holds it yet).
    static Change add_to(uint32_t& cell, uint32_t chart) {
        const uint32_t mine = chart + 1;
        if (cell == mine || cell == kMany) return kSame;
        if (cell == 0) return cell = mine, kFirst;
        return cell = kMany, kShared;
    }

private:
    static constexpr uint32_t kMany = 0xFFFFFFFFu;
    std::vector<uint32_t> holder_;  // 0, 1 + the chart, or kMany
};

}  // namespace cpc::bake
