// SPDX-License-Identifier: Apache-2.0
// The device copy of a mesh: its CSR adjacency, areas, corners and keys
// uploaded once, in a locality-friendly (Morton) vertex order; the dense
// kernel's rows built from that copy; host buffers on huge pages.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"
#include "opencl/handles.hpp"

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace cpc::ocl {

// Room for n values, its whole 2 MiB blocks advised for transparent huge pages before they are
// first touched: a 655k texture's sums and ln Q otherwise fault in 2,560 small pages.
template <class T>
inline void reserve_huge(std::vector<T>& v, size_t n) {
    v.reserve(n);
#ifdef MADV_HUGEPAGE
    constexpr uintptr_t kBlock = uintptr_t(2) << 20;
    const uintptr_t begin = (reinterpret_cast<uintptr_t>(v.data()) + kBlock - 1) & ~(kBlock - 1);
    const uintptr_t end = (reinterpret_cast<uintptr_t>(v.data()) + sizeof(T) * n) & ~(kBlock - 1);
    if (v.empty() && end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

// A mesh as it lives on the device.
struct DeviceMesh {
    uint64_t mesh_id = 0;
    uint32_t n = 0;
    std::vector<uint32_t> input_index;  // internal vertex -> input vertex
    Buffer row_offsets, adjacency, areas, input_index_buffer;  // adjacency: (neighbour, length) pairs
    uint32_t edges = 0;  // directed edges in the adjacency
    // The same edges, a cache line per vertex (CPC_ROW in fronts.cl): built for the dense
    // kernel's graph fronts the first time a synthesis needs them.
    mutable Buffer rows;
    Buffer positions, corner_offsets, corner_pairs, corner_angles, triangles;  // for the fronts across triangles
    Buffer triangle_areas;                   // for centres on the surface
    Buffer vertex_keys, triangle_keys;       // what each vertex's and triangle's draws are keyed by
    uint32_t t = 0;                          // triangles
    std::vector<uint32_t> triangle_order;    // triangles by their first corner's internal index
    Buffer triangle_order_buffer;
    // Per-synthesis buffers, kept with the mesh so a sweep does not fault fresh pages in.
    struct Outputs {
        Buffer counts, sums;
        uint32_t items = 0;
    };
    mutable Outputs outputs;
    float table_inv_delta = 0;    // 1 / bucket width of the per-item table kernel: the longest edge, two live buckets
    float near_far_delta = 0;     // bucket width of the dense and work-group fronts: OpenCLTuning::delta_edges mean edges
    double area_per_vertex = 0;   // mean effective area of a used vertex
};

// The mesh as it lives on the device; delta_edges: the near-far bucket width in mean edges.
DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges);

// The dense kernel's rows, from the uploaded CSR (which a CPU device holds in host memory).
void upload_rows(const Memory& memory, const DeviceMesh& dm);

}  // namespace cpc::ocl
