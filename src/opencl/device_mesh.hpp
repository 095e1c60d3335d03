// SPDX-License-Identifier: Apache-2.0
// The device copy of a mesh: its CSR adjacency, areas, corners and keys
// uploaded once, in a locality-friendly (Morton) vertex order; the dense
// kernel's rows built from that copy; host buffers on huge pages.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"
#include "opencl/handles.hpp"

namespace cpc::ocl {

// Room for n values, on huge pages (see advise_huge): a 655k texture's sums and ln Q otherwise
// fault in 2,560 small pages.
template <class T>
inline void reserve_huge(std::vector<T>& v, size_t n) {
    v.reserve(n);
    if (v.empty()) advise_huge(v.data(), sizeof(T) * n);
}

// A mesh as it lives on the device.
struct DeviceMesh {
    uint64_t mesh_id = 0;
    uint32_t n = 0;
    std::vector<uint32_t> input_index;  // internal vertex -> input vertex
    Buffer areas, input_index_buffer;
    // The adjacency as CSR ((neighbour, length) pairs: the table kernels and euclidean fronts),
    // or a cache line per vertex (CPC_ROW in fronts.cl: the dense kernel's graph fronts), built
    // the first time a synthesis needs them (upload_csr, upload_rows).
    mutable Buffer row_offsets, adjacency, rows;
    Buffer positions;
    Buffer vertex_keys;  // what each vertex's draws are keyed by
    uint32_t t = 0;      // triangles
    // Uploaded the first time a synthesis needs them (upload_corners, upload_triangles): a graph
    // front from vertices reads none of them, and they are most of the mesh's bytes.
    mutable Buffer corner_offsets, corner_pairs, corner_angles;  // for the fmm fronts across triangles
    mutable Buffer triangles, triangle_areas, triangle_keys;     // for centres on the surface
    mutable std::vector<uint32_t> triangle_order;                // triangles by their first corner's internal index
    mutable Buffer triangle_order_buffer;
    // Per-synthesis buffers, kept with the mesh so a sweep does not fault fresh pages in.
    struct Outputs {
        Buffer counts, sums;
        uint32_t items = 0;
    };
    mutable Outputs outputs;
    float table_inv_delta = 0;    // 1 / bucket width of the per-item table kernel: the longest edge, two live buckets
    float near_far_delta = 0;     // bucket width of the dense and work-group fronts: OpenCLTuning::delta_edges mean edges
    float fmm_delta = 0;          // bucket width of the fmm fronts: the reference's (cpc_fmm_delta)
    double area_per_vertex = 0;   // mean effective area of a used vertex
};

// The mesh as it lives on the device; delta_edges: the near-far bucket width in mean edges.
DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges);

// The adjacency (CSR), each vertex's corners (fmm fronts), and the triangles (centres on the surface), of the mesh
// `dm` was uploaded from.
void upload_csr(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void upload_corners(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void upload_triangles(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);

// The dense kernel's rows of the mesh `dm` was uploaded from.
void upload_rows(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);

}  // namespace cpc::ocl
