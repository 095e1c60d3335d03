// SPDX-License-Identifier: Apache-2.0
#include "opencl/device_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <utility>

#include "util/kernel_code.hpp"

namespace cpc::ocl {
namespace {

// 3 x 10-bit Morton code of a point in the unit cube: cells of 1/1024 of the box's side
// (about a mean edge on a 655k sphere), fine enough for consecutive fronts to share memory.
uint32_t morton(double x, double y, double z) {
    auto spread = [](uint32_t v) {  // bit i to bit 3i
        v = (v | v << 16) & 0x030000ffu;
        v = (v | v << 8) & 0x0300f00fu;
        v = (v | v << 4) & 0x030c30c3u;
        v = (v | v << 2) & 0x09249249u;
        return v;
    };
    auto q = [](double t) { return uint32_t(std::clamp(t, 0.0, 1.0) * 1023.0); };
    return spread(q(x)) | spread(q(y)) << 1 | spread(q(z)) << 2;
}

// A vector of n T on huge pages: the upload's temporaries otherwise fault in a small page each
// 4 KiB (a third of the upload's time at 655k).
template <class T>
std::vector<T> huge_vector(size_t n) {
    std::vector<T> v;
    reserve_huge(v, n);
    v.resize(n);
    return v;
}

// The vertices along a Morton curve (positions from `low`, scaled by 1 / extent), equal codes in
// input order: a stable radix sort of the codes, ten bits a pass (at 655k some 0.01 s of CPU
// where sorting 63-bit codes took 0.05 s).
std::vector<uint32_t> morton_order(const double* positions, uint32_t n, const double* low, double extent) {
    std::vector<uint32_t> code = huge_vector<uint32_t>(n), order = huge_vector<uint32_t>(n);
    std::vector<uint32_t> code_out = huge_vector<uint32_t>(n), order_out = huge_vector<uint32_t>(n);
    for (uint32_t v = 0; v < n; ++v) {
        const double* p = positions + 3 * size_t(v);
        code[v] = morton((p[0] - low[0]) / extent, (p[1] - low[1]) / extent, (p[2] - low[2]) / extent);
        order[v] = v;
    }
    for (int shift = 0; shift < 30; shift += 10) {
        uint32_t start[1025] = {};
        for (uint32_t v = 0; v < n; ++v) ++start[((code[v] >> shift) & 1023u) + 1];
        for (int d = 1; d <= 1024; ++d) start[d] += start[d - 1];
        for (uint32_t v = 0; v < n; ++v) {
            const uint32_t at = start[(code[v] >> shift) & 1023u]++;
            code_out[at] = code[v];
            order_out[at] = order[v];
        }
        code.swap(code_out);
        order.swap(order_out);
    }
    return order;
}

// The mesh's adjacency, renumbered, as the dense kernel's rows of kRow (neighbour, length
// bits) edges (CPC_ROW in fronts.cl): padded with infinite lengths; a longer row keeps kRow - 1
// edges and, in its last slot, a NaN length and the place of a count and the rest, after all rows.
constexpr uint32_t kRow = 8;

// Words the rows take (two per edge slot): the same in any vertex order.
size_t dense_rows_words(const uint32_t* offsets, size_t n) {
    size_t extra = 0;
    for (size_t v = 0; v < n; ++v) {
        const uint32_t degree = offsets[v + 1] - offsets[v];
        if (degree > kRow) extra += 1 + degree - (kRow - 1);
    }
    if (n * kRow + extra > std::numeric_limits<uint32_t>::max())
        fail(CPC_ERROR_TOO_MUCH_WORK, "the mesh's adjacency rows do not fit 32-bit indices");
    return 2 * (n * kRow + extra);
}

// Writes the rows (dense_rows_words words) of the internal vertices to `rows`, straight from
// the mesh's own CSR (input order; internal(u) renumbers).
template <class Internal>
void dense_rows(const MeshData& mesh, const DeviceMesh& dm, const Internal& internal, uint32_t* rows) {
    const size_t n = dm.n;
    uint32_t inf_bits = 0, nan_bits = 0;
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&inf_bits, &inf, sizeof inf);
    std::memcpy(&nan_bits, &nan, sizeof nan);
    size_t rest = n * kRow;  // where the next long row's rest goes, in edges
    auto put = [&](size_t slot, uint32_t to, uint32_t length_bits) {
        rows[2 * slot] = to;
        rows[2 * slot + 1] = length_bits;
    };
    auto edge = [&](size_t slot, uint32_t e) {
        uint32_t bits;
        std::memcpy(&bits, &mesh.edge_lengths[e], sizeof bits);
        put(slot, internal(mesh.neighbours[e]), bits);
    };
    for (size_t v = 0; v < n; ++v) {
        const uint32_t u = dm.input_vertex(uint32_t(v));
        const uint32_t begin = mesh.row_offsets[u], degree = mesh.row_offsets[u + 1] - begin;
        const uint32_t in_row = degree > kRow ? kRow - 1 : degree;
        for (uint32_t k = 0; k < kRow; ++k) {
            if (k < in_row) edge(v * kRow + k, begin + k);
            else put(v * kRow + k, uint32_t(v), inf_bits);
        }
        if (degree > kRow) {
            put(v * kRow + kRow - 1, uint32_t(rest), nan_bits);
            put(rest, degree - in_row, 0);
            for (uint32_t k = in_row; k < degree; ++k) edge(++rest, begin + k);
            ++rest;
        }
    }
}

// input vertex -> internal vertex
std::vector<uint32_t> internal_index(const DeviceMesh& dm) {
    std::vector<uint32_t> internal = huge_vector<uint32_t>(dm.n);
    for (uint32_t v = 0; v < dm.n; ++v) internal[dm.input_vertex(v)] = v;
    return internal;
}

// A read-only buffer holding `v` (at least one element's room), part `part` of dm: `v` itself
// where dm holds the mesh in place (no bytes written: a CPU device reads the mesh's memory),
// else a copy.
template <class T>
Buffer mesh_array(const Memory& memory, const DeviceMesh& dm, unsigned part, const std::vector<T>& v) {
    if (dm.in_place) {
        dm.in_place_parts |= part;
        if (!v.empty())
            return memory.buffer(CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, sizeof(T) * v.size(), const_cast<T*>(v.data()));
    }
    Filling<T> copy(memory, v.size());
    std::copy(v.begin(), v.end(), copy.data());
    return copy.done();
}

// A buffer of `values`, copied.
Buffer copied(const Memory& memory, const std::vector<uint32_t>& values) {
    Filling<uint32_t> copy(memory, values.size());
    std::copy(values.begin(), values.end(), copy.data());
    return copy.done();
}

// The buffer of the keys of `count` items (key(i) for item i): 0, 1, 2, ... unless the mesh is a block.
template <class Key>
Buffer item_keys(const Memory& memory, const MeshData& mesh, size_t count, const Key& key) {
    Filling<uint32_t> keys(memory, count);
    if (mesh.block) {
        for (size_t i = 0; i < count; ++i) keys[i] = key(uint32_t(i));
    } else {
        std::iota(keys.data(), keys.data() + count, 0u);
    }
    return keys.done();
}

// Input order: the per-vertex buffers, the mesh's own arrays where they can be used in place.
void vertices_in_input_order(const Memory& memory, const MeshData& mesh, DeviceMesh& dm) {
    dm.areas = mesh_array(memory, dm, kAreas, mesh.vertex_areas);  // 0 at unused vertices: no triangle adds to them
    dm.vertex_keys = item_keys(memory, mesh, dm.n, [&](uint32_t v) { return mesh.vertex_key(v); });
    Filling<uint32_t> identity(memory, dm.n);  // merge_sums' input_index
    std::iota(identity.data(), identity.data() + dm.n, 0u);
    dm.input_index_buffer = identity.done();
    dm.vertex_order_buffer = copied(memory, dm.vertex_order);
}

// Morton order: each vertex's values gathered along the curve, in one pass (the positions when
// a synthesis reads them: upload_positions).
void vertices_along_curve(const Memory& memory, const MeshData& mesh, DeviceMesh& dm) {
    const uint32_t n = dm.n;
    Filling<double> areas(memory, n);
    Filling<uint32_t> input_index(memory, n), vertex_keys(memory, n);
    for (uint32_t v = 0; v < n; ++v) {
        const uint32_t u = dm.input_index[v];
        areas[v] = mesh.used[u] ? mesh.vertex_areas[u] : 0.0;
        input_index[v] = u;
        vertex_keys[v] = mesh.vertex_key(u);
    }
    dm.areas = areas.done();
    dm.input_index_buffer = input_index.done();
    dm.vertex_keys = vertex_keys.done();
}

// A per-vertex CSR of the mesh (`offsets`, input order) renumbered: writes its offsets in the
// internal order to `out`, then calls f(i, o) for each entry i of each vertex's run
// and its place o in the new CSR.
template <class F>
void renumber_runs(const std::vector<uint32_t>& offsets, const DeviceMesh& dm, uint32_t* out, const F& f) {
    out[0] = 0;
    for (uint32_t v = 0; v < dm.n; ++v) {
        const uint32_t u = dm.input_vertex(v);
        out[v + 1] = out[v] + (offsets[u + 1] - offsets[u]);
    }
    for (uint32_t v = 0; v < dm.n; ++v) {
        const uint32_t u = dm.input_vertex(v);
        for (uint32_t i = offsets[u], o = out[v]; i < offsets[u + 1]; ++i, ++o) f(i, o);
    }
}

}  // namespace

DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges, Storage storage) {
    DeviceMesh dm;
    dm.mesh_id = mesh.id;
    const uint32_t n = uint32_t(mesh.vertex_count());
    dm.n = n;
    // Fronts along a Morton curve walk memory a neighbour front has just walked.
    const MeshReport& rep = mesh.report;
    const double extent = std::max({rep.bbox_max[0] - rep.bbox_min[0], rep.bbox_max[1] - rep.bbox_min[1],
                                    rep.bbox_max[2] - rep.bbox_min[2], 1e-300});
    std::vector<uint32_t> curve = morton_order(mesh.positions.data(), n, rep.bbox_min, extent);
    dm.input_order = storage == Storage::InputOrder;
    if (dm.input_order) {
        // Where the device reads host memory; not on Oclgrind, whose uninitialized-value check
        // counts a buffer on host memory as never written.
        dm.in_place = (memory.fill_flags & CL_MEM_ALLOC_HOST_PTR) && !memory.whole_host_writes;
        dm.vertex_order = std::move(curve);
        vertices_in_input_order(memory, mesh, dm);
    } else {
        dm.input_index = std::move(curve);
        vertices_along_curve(memory, mesh, dm);
    }
    const size_t used = std::accumulate(mesh.used.begin(), mesh.used.end(), size_t(0));
    float longest = 0;
    for (const float length : mesh.edge_lengths) longest = std::max(longest, length);
    // Bucket widths.  The per-item table kernel keeps two live buckets, so its width is the longest
    // edge.  The near-far fronts (dense, work-group) take any width: wide buckets (many mean
    // edges) cost few bucket switches (for work-groups, few barriers) and, on meshes, almost
    // no re-relaxation (cpc-bench; on PoCL, work-group fronts on the spheres relax a ball
    // vertex 1.002 times at 16 mean edges).
    dm.table_inv_delta = longest > 0 ? float(1.0 / (double(longest) * (1.0 + 1e-6))) : 0.0f;
    const double mean_edge = mesh.report.mean_edge_length;
    // At least the least normal float: a device that flushes denormals still sees the width.
    dm.near_far_delta = mean_edge > 0 ? std::max(float(delta_edges * mean_edge), std::numeric_limits<float>::min())
                                      : std::numeric_limits<float>::infinity();
    dm.fmm_delta = kc::cpc_fmm_delta(mesh.whole_report().mean_edge_length);
    dm.area_per_vertex = used ? std::max(rep.area / used, 1e-300) : 1.0;
    dm.t = uint32_t(mesh.triangle_areas.size());
    return dm;
}

void upload_positions(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    if (dm.input_order) {
        dm.positions = mesh_array(memory, dm, kPositions, mesh.positions);
        return;
    }
    Filling<double> positions(memory, 3 * size_t(dm.n));
    for (uint32_t v = 0; v < dm.n; ++v)
        for (int k = 0; k < 3; ++k) positions[3 * size_t(v) + k] = mesh.positions[3 * size_t(dm.input_index[v]) + k];
    dm.positions = positions.done();
}

void upload_csr(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    const uint32_t n = dm.n;
    Filling<uint32_t> adjacency(memory, 2 * mesh.neighbours.size());
    auto pair = [&](uint32_t e, uint32_t o, uint32_t to) {
        adjacency[2 * size_t(o)] = to;
        std::memcpy(&adjacency[2 * size_t(o) + 1], &mesh.edge_lengths[e], sizeof(float));
    };
    if (dm.input_order) {
        dm.row_offsets = mesh_array(memory, dm, kRowOffsets, mesh.row_offsets);
        for (uint32_t e = 0; e < mesh.neighbours.size(); ++e) pair(e, e, mesh.neighbours[e]);
    } else {
        const std::vector<uint32_t> internal = internal_index(dm);
        Filling<uint32_t> offsets(memory, size_t(n) + 1);
        renumber_runs(mesh.row_offsets, dm, offsets.data(),
                      [&](uint32_t e, uint32_t o) { pair(e, o, internal[mesh.neighbours[e]]); });
        dm.row_offsets = offsets.done();
    }
    dm.adjacency = adjacency.done();
}

void upload_corners(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    if (dm.input_order) {  // the mesh's own tables
        dm.corner_offsets = mesh_array(memory, dm, kCorners, mesh.corner_offsets);
        dm.corner_pairs = mesh_array(memory, dm, kCorners, mesh.corner_pairs);
        dm.corner_angles = mesh_array(memory, dm, kCorners, mesh.corner_angles);
        return;
    }
    const uint32_t n = dm.n;
    const std::vector<uint32_t> internal = internal_index(dm);
    // Each vertex's triangles in the input's order, their corners with internal vertex ids.
    Filling<uint32_t> corner_offsets(memory, size_t(n) + 1), corner_pairs(memory, mesh.corner_pairs.size());
    Filling<float> corner_angles(memory, mesh.corner_angles.size());  // 4 per corner, then a fan per vertex
    const size_t corners = mesh.corner_pairs.size() / 2;
    renumber_runs(mesh.corner_offsets, dm, corner_offsets.data(), [&](uint32_t c, uint32_t o) {
        corner_pairs[2 * size_t(o)] = internal[mesh.corner_pairs[2 * size_t(c)]];
        corner_pairs[2 * size_t(o) + 1] = internal[mesh.corner_pairs[2 * size_t(c) + 1]];
        for (int k = 0; k < 4; ++k) corner_angles[4 * size_t(o) + k] = mesh.corner_angles[4 * size_t(c) + k];
    });
    for (uint32_t v = 0; v < n; ++v) corner_angles[4 * corners + v] = mesh.corner_angles[4 * corners + dm.input_index[v]];
    dm.corner_offsets = corner_offsets.done();
    dm.corner_pairs = corner_pairs.done();
    dm.corner_angles = corner_angles.done();
}

void upload_triangles(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    const uint32_t n = dm.n;
    // Each vertex's place on the curve.
    std::vector<uint32_t> place;
    if (dm.input_order) {
        place = huge_vector<uint32_t>(n);
        for (uint32_t k = 0; k < n; ++k) place[dm.vertex_order[k]] = k;
        dm.triangles = mesh_array(memory, dm, kTriangles, mesh.triangles);
    } else {
        const std::vector<uint32_t> internal = internal_index(dm);
        Filling<uint32_t> triangles(memory, mesh.triangles.size());  // with internal vertex ids
        for (size_t i = 0; i < mesh.triangles.size(); ++i) triangles[i] = internal[mesh.triangles[i]];
        dm.triangles = triangles.done();
        place = internal;  // the internal order is the curve's
    }
    dm.triangle_areas = mesh_array(memory, dm, kTriangles, mesh.triangle_areas);
    // Triangles by their first corner's place on the curve, in input order among equals (a counting sort).
    dm.triangle_order.resize(dm.t);
    {
        std::vector<uint32_t> start(size_t(n) + 1, 0);
        for (uint32_t t = 0; t < dm.t; ++t) ++start[size_t(place[mesh.triangles[3 * size_t(t)]]) + 1];
        for (uint32_t v = 0; v < n; ++v) start[v + 1] += start[v];
        for (uint32_t t = 0; t < dm.t; ++t) dm.triangle_order[start[place[mesh.triangles[3 * size_t(t)]]]++] = t;
    }
    dm.triangle_order_buffer = copied(memory, dm.triangle_order);
    dm.triangle_keys = item_keys(memory, mesh, dm.t, [&](uint32_t t) { return mesh.triangle_key(t); });
}

void upload_rows(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    Filling<uint32_t> rows(memory, dense_rows_words(mesh.row_offsets.data(), dm.n));
    if (dm.input_order) {
        dense_rows(mesh, dm, [](uint32_t u) { return u; }, rows.data());
    } else {
        const std::vector<uint32_t> internal = internal_index(dm);
        dense_rows(mesh, dm, [&](uint32_t u) { return internal[u]; }, rows.data());
    }
    dm.rows = rows.done();
}

void attach_in_place(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    auto attach = [&](unsigned part, Buffer& b, const auto& v) {
        if ((dm.in_place_parts & part) && !b.get()) b = mesh_array(memory, dm, part, v);
    };
    attach(kAreas, dm.areas, mesh.vertex_areas);
    attach(kPositions, dm.positions, mesh.positions);
    attach(kRowOffsets, dm.row_offsets, mesh.row_offsets);
    attach(kCorners, dm.corner_offsets, mesh.corner_offsets);
    attach(kCorners, dm.corner_pairs, mesh.corner_pairs);
    attach(kCorners, dm.corner_angles, mesh.corner_angles);
    attach(kTriangles, dm.triangles, mesh.triangles);
    attach(kTriangles, dm.triangle_areas, mesh.triangle_areas);
}

void release_in_place(const DeviceMesh& dm) {
    auto release = [&](unsigned part, Buffer& b) {
        if (dm.in_place_parts & part) b = Buffer();
    };
    release(kAreas, dm.areas);
    release(kPositions, dm.positions);
    release(kRowOffsets, dm.row_offsets);
    release(kCorners, dm.corner_offsets);
    release(kCorners, dm.corner_pairs);
    release(kCorners, dm.corner_angles);
    release(kTriangles, dm.triangles);
    release(kTriangles, dm.triangle_areas);
}

}  // namespace cpc::ocl
