// SPDX-License-Identifier: Apache-2.0
// The mesh along a Morton curve: the order engines take fronts in, so that
// consecutive fronts walk memory a neighbour front has just walked.  Made with
// the mesh (build_mesh_data; on one thread: on a busy machine the passes are too
// short to gain from more) and kept with it (shared by its copies, which have its
// id), so no synthesis or context on the mesh sorts it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "mesh/mesh_data.hpp"
#include "util/huge_pages.hpp"

namespace cpc {

struct VertexCurve {
    std::vector<uint32_t> vertices;  // the vertices along the curve
    std::vector<uint32_t> place;     // each vertex's place on it: vertices[place[v]] == v
};

// The vertices by the 3 x 10-bit Morton code of their cell (1/1024 of the bounding box's
// longest side: about a mean edge on a 655k sphere), input order within a cell.
std::shared_ptr<const VertexCurve> vertex_curve(const MeshData& mesh);

// The triangles by their first corner's place on the curve, input order among equals.
std::shared_ptr<const std::vector<uint32_t>> triangle_curve(const MeshData& mesh);

// The adjacency as rows along the curve (the OpenCL dense fronts' layout, made by make() the
// first time a device that reads host memory needs it): kept with the mesh, so that a second
// context or engine on it does not build them again.
std::shared_ptr<const HugeUninitVector<uint32_t>> curve_rows(const MeshData& mesh,
                                                        const std::function<HugeUninitVector<uint32_t>()>& make);

// Whether the mesh keeps both its curves already (build_mesh_data makes them).
bool curves_made(const MeshData& mesh);

// An empty cache for a newly built mesh.
std::shared_ptr<MeshCache> new_mesh_cache();

}  // namespace cpc
