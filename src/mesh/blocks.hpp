// SPDX-License-Identifier: Apache-2.0
// Spatial blocks of a mesh, for processes that each synthesise part of one
// texture: every vertex belongs to one block (recursive bisection, balanced by
// area, which is what predicts the work), and a block keeps the vertices
// within `halo` of its region, so every front from a centre it owns stays
// inside it when halo is at least the largest ball's reach.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

// The block of each vertex of `mesh` (count blocks); the same on every process.
std::vector<uint32_t> assign_blocks(const MeshData& mesh, uint32_t count);

// Block `index` of `owner` (from assign_blocks) with a halo of width `halo`:
// the vertices and triangles in the whole mesh's order, owning the vertices
// assigned to it and the triangles whose first corner it owns.
MeshData extract_block(const MeshData& mesh, const std::vector<uint32_t>& owner, uint32_t count, uint32_t index,
                       double halo);

}  // namespace cpc
