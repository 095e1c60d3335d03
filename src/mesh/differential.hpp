// SPDX-License-Identifier: Apache-2.0
// The differential geometry of a mesh, in one place: normals (per vertex, and
// per corner split at creases for renderers), curvatures (mean and Gaussian)
// and principal curvature directions.  Callers pick what they need: the obj
// writer's shading normals, the oriented patterns' tangent planes, the
// curvature maps and fields.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

// Area-weighted unit vertex normals, 3 per vertex (zero for a vertex in no triangle).
std::vector<double> vertex_normals(const MeshData& mesh);

// Faces meeting at a larger angle between their normals than this form a
// crease: scans rarely bend this much between neighbours, machined edges do.
constexpr double kCreaseDegrees = 60.0;

// Shading normals for renderers: area-weighted vertex normals, split only
// along the mesh's own creases so that smooth surfaces shade smooth across
// uv seams and sharp edges stay sharp.
struct CornerNormals {
    std::vector<std::array<double, 3>> normals;  // unit length, one per smooth fan of faces at a vertex
    std::vector<uint32_t> corner;                // normal of corner k of triangle t at [3t + k]
};

// Corners of faces joined across manifold, consistently oriented edges whose
// faces bend less than crease_degrees share one normal: the area-weighted mean
// of those faces' normals.  Corners with no area about them take the normal of
// their vertex's whole fan, or +z when that has none either.  Deterministic.
CornerNormals crease_normals(const MeshData& mesh, double crease_degrees = kCreaseDegrees);

// Signed mean curvature H per vertex (1/R on a sphere of radius R, positive
// where the surface bends away from its normals), from the cotangent
// Laplacian of the positions over the vertex's mixed Voronoi area; 0 at
// vertices without area.  Meshes oriented inside out give the opposite sign.
std::vector<double> mean_curvature(const MeshData& mesh);

// Gaussian curvature K per vertex (1/R^2 on a sphere of radius R): the angle
// defect over the mixed Voronoi area; 0 on boundaries, at non-manifold
// vertices and at vertices without area.
std::vector<double> gaussian_curvature(const MeshData& mesh);

// Principal curvature directions: per vertex the unit tangent along which the surface bends
// most (or least), |normal curvature|, from a least-squares quadric over the one-ring in the
// tangent plane; zero where the ring cannot fix one (fewer than three neighbours, degenerate).
std::vector<double> curvature_directions(const MeshData& mesh, bool most);

}  // namespace cpc
