// SPDX-License-Identifier: Apache-2.0
// Chart growing: the mesh's faces grouped into charts over nearly flat
// regions, on the surface's per-face geometry and adjacency.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bake/chart_geometry.hpp"
#include "bake/phase.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::bake {

// Surface: per-face geometry and adjacency across manifold, consistently
// oriented edges between faces with area.
struct Surface {
    const MeshData& mesh;
    std::size_t faces;
    std::vector<uint8_t> measured;                 // has area
    std::vector<Vec3> normals, centroids;
    std::vector<std::array<uint32_t, 3>> across;   // neighbour across edge (k, k+1), or kNone
};

Surface make_surface(const MeshData& m);

// Charts grown from seeds taken in face order, nearest faces first (so that
// charts come out round), each face admitted while its normal stays within
// the cone around the chart's mean normal; then their boundaries straightened.
// Faces without area belong to none.  Reports the share of seeds tried.
std::vector<std::vector<uint32_t>> grow_charts(const Surface& s, const Phase& phase);

// A chart with its uvs: grown, flattened, then placed.
struct Chart {
    std::vector<uint32_t> faces;
    std::vector<Vec2> uv;  // 3 per face, in the order of faces
    double area = 0;       // surface area
};

}  // namespace cpc::bake
