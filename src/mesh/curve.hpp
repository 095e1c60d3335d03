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
#include <type_traits>
#include <utility>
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

// A large temporary of the mesh's build (`bytes` of memory it has faulted in, on huge pages),
// kept with the mesh instead of freed, until its first synthesis frees it just before making its
// own buffers (release_build_pages), which the kernel then fills with those pages first: memory
// fresh to the process costs far more on a machine that hands free memory back to its host (a
// first synthesis at 655k touches some 70 MB of it).  Where the mesh has no cache, or below a
// huge page, `storage` is freed now.
void keep_build_pages(const MeshData& mesh, std::shared_ptr<void> storage, std::size_t bytes);
template <class V>
void keep_build_pages(const MeshData& mesh, V&& v) {
    using Vector = std::decay_t<V>;
    const std::size_t bytes = sizeof(typename Vector::value_type) * v.size();  // those it wrote
    keep_build_pages(mesh, std::make_shared<Vector>(std::move(v)), bytes);
}
// Frees what the mesh's build kept (a synthesis calls it first); the bytes it keeps.
void release_build_pages(const MeshData& mesh);
std::size_t build_pages_kept(const MeshData& mesh);

}  // namespace cpc
