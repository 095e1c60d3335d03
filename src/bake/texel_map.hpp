// SPDX-License-Identifier: Apache-2.0
// Which surface point each texel of an atlas shows: the triangle that owns
// it and barycentric coordinates there.  A texel whose centre lies in a
// triangle belongs to it (the lowest index where triangles share an edge);
// a texel only touched by triangles (conservative coverage along edges)
// belongs to the nearest and shows the nearest point of it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "bake/phase.hpp"
#include "mesh/mesh_data.hpp"
#include "util/default_init.hpp"

namespace cpc::bake {

struct TexelMap {
    int width = 0, height = 0;
    // The texel-sized buffers are written in full by bands of rows on all threads: not zeroed first.
    UninitVector<int32_t> owner;     // triangle per texel (row-major, row 0 at the top), -1 for none
    UninitVector<float> bary;        // barycentric coordinates (b1, b2) of corners 1 and 2, 2 per texel
    UninitVector<uint8_t> inside;    // 1 if the texel centre lies in its triangle
    std::size_t covered = 0;         // texels with an owner
    std::size_t centres_inside = 0;  // of which the centre lies in the triangle
    std::size_t overlapping_texels = 0;  // centres inside triangles of two or more charts (when told the charts)
};

// corner_uvs: 6 per triangle (mesh/mesh_data.hpp).  Throws INVALID_PARAMETER
// on sizes that do not match.  Rasterised on `threads` threads (0: every
// core), the same map on any count; reports the share of the rows done.  Given each
// triangle's chart, it also counts overlapping_texels as measure_atlas does, in the same
// pass over the texels (measuring's own pass then need not run).
TexelMap build_texel_map(const MeshData& mesh, const std::vector<double>& corner_uvs, int width, int height,
                         const Phase& phase = Phase(), int threads = 1,
                         const std::vector<uint32_t>* triangle_chart = nullptr);

// The covered texels listed by owner, each triangle's in texel order: what the texel bake
// visits.  Made only where it is asked for, from the owners (the vertex bake needs none).
struct TexelLists {
    std::vector<uint32_t> offsets;  // texels owned by triangle t at texels[offsets[t], offsets[t+1])
    UninitVector<uint32_t> texels;
};
TexelLists list_texels(const TexelMap& map, std::size_t triangles);

}  // namespace cpc::bake
