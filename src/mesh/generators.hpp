// SPDX-License-Identifier: Apache-2.0
// Built-in meshes: an icosphere, a torus and a flat grid (optionally jittered,
// with random diagonals), for the demo and the tests.
#pragma once

#include <cstdint>

#include "mesh/mesh_data.hpp"

namespace cpc {

MeshData make_icosphere(double radius, uint32_t subdivisions);
MeshData make_torus(double major_radius, double minor_radius, uint32_t segments_u, uint32_t segments_v);
MeshData make_grid(double width, double height, uint32_t nx, uint32_t ny, double jitter,
                   bool random_diagonals, uint64_t seed);

}  // namespace cpc
