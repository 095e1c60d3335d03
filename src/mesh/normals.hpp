// SPDX-License-Identifier: Apache-2.0
// Shading normals for renderers: area-weighted vertex normals, split only
// along the mesh's own creases so that smooth surfaces shade smooth across
// uv seams and sharp edges stay sharp.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

// Faces meeting at a larger angle between their normals than this form a
// crease: scans rarely bend this much between neighbours, machined edges do.
constexpr double kCreaseDegrees = 60.0;

struct CornerNormals {
    std::vector<std::array<double, 3>> normals;  // unit length, one per smooth fan of faces at a vertex
    std::vector<uint32_t> corner;                // normal of corner k of triangle t at [3t + k]
};

// Corners of faces joined across manifold, consistently oriented edges whose
// faces bend less than crease_degrees share one normal: the area-weighted mean
// of those faces' normals.  Corners with no area about them take the normal of
// their vertex's whole fan, or +z when that has none either.  Deterministic.
CornerNormals crease_normals(const MeshData& mesh, double crease_degrees = kCreaseDegrees);

}  // namespace cpc
