// SPDX-License-Identifier: Apache-2.0
// The islands of a given parameterisation (a mesh's own uvs): triangles
// joined across mesh edges whose two ends carry the same uvs on both sides,
// unless the uvs fold there (both triangles on one side of the edge in uv).
// Seams, mirrored halves (also those sharing the mirror line's uvs) and
// overlapping pieces then read as separate islands, so that measuring counts
// a fold's overlap as overlapping islands.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc::bake {

// The island of each triangle, numbered 0.. in order of each island's first
// triangle.  corner_uvs: 6 values per triangle, as in MeshData.
std::vector<uint32_t> uv_islands(const MeshData& mesh, const std::vector<double>& corner_uvs);

}  // namespace cpc::bake
