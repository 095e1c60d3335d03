// SPDX-License-Identifier: Apache-2.0
// A mesh's corners grouped by (vertex, uv): the vertices a file splits at uv seams.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

// One pair per distinct (vertex, uv) among the corners (uvs equal as doubles: -0 pairs with 0),
// ordered by vertex, then by the pair's first corner; vertices in no triangle have none.
struct CornerPairs {
    std::vector<uint32_t> first;    // each pair's first corner (its vertex is triangles[first])
    std::vector<uint32_t> of_corner;  // each corner's pair
};

// uv: 2 per corner (6 per triangle, as MeshData's).  Linear time but for vertices in very many
// triangles, which are sorted.
CornerPairs pair_corners(const MeshData& mesh, const std::vector<double>& uv);

}  // namespace cpc
