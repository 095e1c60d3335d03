// SPDX-License-Identifier: Apache-2.0
// The device copy of a mesh: its CSR adjacency, areas, corners and keys
// uploaded once.  Where the device shares host memory, the vertices stay in the
// input's order and the mesh's own arrays serve as buffers in place; elsewhere
// they are copied in a locality-friendly (Morton) order.  Either way fronts are
// taken along the Morton curve, which the mesh keeps (mesh/curve.hpp).  The
// dense kernel's rows are built from the mesh (where the device reads host
// memory, once: the mesh keeps them for every context); host buffers on huge pages.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mesh/curve.hpp"
#include "mesh/mesh_data.hpp"
#include "opencl/handles.hpp"

namespace cpc::ocl {

using cpc::reserve_huge;

// How a mesh is stored on the device.
enum class Storage {
    InputOrder,  // vertices in the input's order: the mesh's own arrays in place where the device's
                 // buffers live in host memory (else copies in that order)
    Morton,      // vertices along the Morton curve, every array copied and renumbered (a GPU's memory)
};

// The mesh's own arrays a device mesh may hold in place.
enum InPlacePart : unsigned { kAreas = 1, kPositions = 2, kRowOffsets = 4, kCorners = 8, kTriangles = 16 };

// A mesh as it lives on the device.
struct DeviceMesh {
    uint64_t mesh_id = 0;
    uint32_t n = 0;
    bool input_order = false;  // Storage::InputOrder: internal vertex = input vertex
    // Input order on a device that reads host memory: the parts (InPlacePart) whose buffers are
    // the mesh's own arrays (CL_MEM_USE_HOST_PTR).  The mesh lives only as long as a synthesis,
    // so those buffers are made for each one (attach_in_place) and dropped after it
    // (release_in_place); making them writes nothing.
    bool in_place = false;
    mutable unsigned in_place_parts = 0;
    // The device reads host memory (and is not Oclgrind): the curve's arrays, which dm keeps
    // alive, serve as buffers in place, for as long as dm lives.
    bool host_reads = false;
    // The mesh's curve: in input order the order fronts are taken in; along the curve the
    // input vertex of each internal one (vertices) and the internal one of each input vertex (place).
    std::shared_ptr<const VertexCurve> curve;
    mutable Buffer areas;
    Buffer input_index_buffer, vertex_order_buffer;
    // The adjacency as CSR ((neighbour, length) pairs: the table kernels and euclidean fronts),
    // or a cache line per vertex (CPC_ROW in fronts.cl: the dense kernel's graph fronts), built
    // the first time a synthesis needs them (upload_csr, upload_rows).
    mutable Buffer row_offsets, adjacency, rows;
    // The rows along the curve the mesh keeps, where `rows` is a buffer on them (host_reads).
    mutable std::shared_ptr<const HugeUninitVector<uint32_t>> kept_rows;
    mutable Buffer positions;  // all but the dense kernel's graph fronts from vertices read them
    Buffer vertex_keys;  // what each vertex's draws are keyed by
    uint32_t t = 0;      // triangles
    // Uploaded the first time a synthesis needs them (upload_corners, upload_triangles): a graph
    // front from vertices reads none of them, and they are most of the mesh's bytes.
    mutable Buffer corner_offsets, corner_pairs, corner_angles;  // for the fmm fronts across triangles
    mutable Buffer triangles, triangle_areas, triangle_keys;     // for centres on the surface
    // Triangles by their first corner's place on the curve (the mesh's triangle_curve).
    struct Order {
        std::shared_ptr<const std::vector<uint32_t>> of;
        uint32_t operator[](size_t k) const { return (*of)[k]; }
    };
    mutable Order triangle_order;
    mutable Buffer triangle_order_buffer;
    // Per-synthesis buffers, kept with the mesh so a sweep does not fault fresh pages in.
    struct Outputs {
        Buffer counts, sums;
        uint32_t items = 0;
        // The sums' buffer (n longs), made the first time a synthesis needs one.
        const Buffer& sums_buffer(const Memory& memory, uint32_t n) {
            if (!sums.get()) sums = memory.scratch(sizeof(int64_t) * n);
            return sums;
        }
    };
    mutable Outputs outputs;
    float table_inv_delta = 0;    // 1 / bucket width of the per-item table kernel: the longest edge, two live buckets
    float near_far_delta = 0;     // bucket width of the dense and work-group fronts: OpenCLTuning::delta_edges mean edges
    float fmm_delta = 0;          // bucket width of the fmm fronts: the reference's (cpc_fmm_delta)
    double area_per_vertex = 0;   // mean effective area of a used vertex

    // The input vertex stored at internal index v.
    uint32_t input_vertex(uint32_t v) const { return input_order ? v : curve->vertices[v]; }
    // The internal vertex k-th along the Morton curve.
    uint32_t curve_vertex(uint32_t k) const { return input_order ? curve->vertices[k] : k; }
    // The order fronts from items are taken in (triangles, or vertices), or null: by index.
    cl_mem item_order(bool surface) const {
        return surface ? triangle_order_buffer.get() : vertex_order_buffer.get();
    }
};

// The mesh as it lives on the device; delta_edges: the near-far bucket width in mean edges.
DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges, Storage storage);

// The positions, the adjacency (CSR), each vertex's corners (fmm fronts), and the triangles (centres on the
// surface), of the mesh `dm` was uploaded from.
void upload_positions(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void upload_csr(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void upload_corners(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void upload_triangles(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);

// The dense kernel's rows of the mesh `dm` was uploaded from.
void upload_rows(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);

// The buffers of dm's parts in place, on `mesh`'s arrays (the mesh dm was uploaded from, alive
// until release_in_place); release_in_place drops them, after the queue's work is done.
void attach_in_place(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm);
void release_in_place(const DeviceMesh& dm);

}  // namespace cpc::ocl
