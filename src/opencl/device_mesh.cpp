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

// 3 x 21-bit Morton code of a point in the unit cube.
uint64_t morton(double x, double y, double z) {
    auto spread = [](uint64_t v) {
        v &= 0x1fffff;
        v = (v | v << 32) & 0x1f00000000ffffull;
        v = (v | v << 16) & 0x1f0000ff0000ffull;
        v = (v | v << 8) & 0x100f00f00f00f00full;
        v = (v | v << 4) & 0x10c30c30c30c30c3ull;
        v = (v | v << 2) & 0x1249249249249249ull;
        return v;
    };
    auto q = [](double t) { return uint64_t(std::clamp(t, 0.0, 1.0) * 2097151.0); };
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
// input order: the order of sorting (code, index) pairs, as buckets by the codes' top bits
// (a stable counting pass), each sorted on its own in cache (at 655k, with the temporaries on
// huge pages, 0.05 s instead of 0.08 s of CPU for the whole upload_mesh).
std::vector<uint32_t> morton_order(const double* positions, uint32_t n, const double* low, double extent) {
    constexpr int kTop = 11, kShift = 63 - kTop;
    struct Keyed {
        uint64_t code;
        uint32_t index;
        bool operator<(const Keyed& o) const { return code != o.code ? code < o.code : index < o.index; }
    };
    std::vector<Keyed> a = huge_vector<Keyed>(n), b = huge_vector<Keyed>(n);
    for (uint32_t v = 0; v < n; ++v) {
        const double* p = positions + 3 * size_t(v);
        a[v] = {morton((p[0] - low[0]) / extent, (p[1] - low[1]) / extent, (p[2] - low[2]) / extent), v};
    }
    std::vector<size_t> start((size_t(1) << kTop) + 1, 0);
    for (const Keyed& e : a) ++start[(e.code >> kShift) + 1];
    for (size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
    std::vector<size_t> next(start.begin(), start.end() - 1);
    for (const Keyed& e : a) b[next[e.code >> kShift]++] = e;
    std::vector<uint32_t> order = huge_vector<uint32_t>(n);
    for (size_t d = 0; d + 1 < start.size(); ++d) std::sort(b.begin() + start[d], b.begin() + start[d + 1]);
    for (uint32_t v = 0; v < n; ++v) order[v] = b[v].index;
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
// the mesh's own CSR (input order; `internal` renumbers).
void dense_rows(const MeshData& mesh, const DeviceMesh& dm, const std::vector<uint32_t>& internal, uint32_t* rows) {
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
        put(slot, internal[mesh.neighbours[e]], bits);
    };
    for (size_t v = 0; v < n; ++v) {
        const uint32_t u = dm.input_index[v];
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
    for (uint32_t v = 0; v < dm.n; ++v) internal[dm.input_index[v]] = v;
    return internal;
}

// A per-vertex CSR of the mesh (`offsets`, input order) renumbered: writes its offsets in the
// internal order to `out`, then calls f(i, o) for each entry i of each vertex's run
// and its place o in the new CSR.
template <class F>
void renumber_runs(const std::vector<uint32_t>& offsets, const DeviceMesh& dm, uint32_t* out, const F& f) {
    out[0] = 0;
    for (uint32_t v = 0; v < dm.n; ++v) {
        const uint32_t u = dm.input_index[v];
        out[v + 1] = out[v] + (offsets[u + 1] - offsets[u]);
    }
    for (uint32_t v = 0; v < dm.n; ++v) {
        const uint32_t u = dm.input_index[v];
        for (uint32_t i = offsets[u], o = out[v]; i < offsets[u + 1]; ++i, ++o) f(i, o);
    }
}

}  // namespace

DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges) {
    DeviceMesh dm;
    dm.mesh_id = mesh.id;
    const uint32_t n = uint32_t(mesh.vertex_count());
    dm.n = n;
    // Vertices along a Morton curve: a front then walks contiguous memory.
    const MeshReport& rep = mesh.report;
    const double extent = std::max({rep.bbox_max[0] - rep.bbox_min[0], rep.bbox_max[1] - rep.bbox_min[1],
                                    rep.bbox_max[2] - rep.bbox_min[2], 1e-300});
    dm.input_index = morton_order(mesh.positions.data(), n, rep.bbox_min, extent);
    // Each vertex's values gathered along the curve, in one pass.
    Filling<double> areas(memory, n), positions(memory, 3 * size_t(n));
    Filling<uint32_t> input_index(memory, n), vertex_keys(memory, n);
    for (uint32_t v = 0; v < n; ++v) {
        const uint32_t u = dm.input_index[v];
        areas[v] = mesh.used[u] ? mesh.vertex_areas[u] : 0.0;
        for (int k = 0; k < 3; ++k) positions[3 * size_t(v) + k] = mesh.positions[3 * size_t(u) + k];
        input_index[v] = u;
        vertex_keys[v] = mesh.vertex_key(u);
    }
    const size_t used = std::accumulate(mesh.used.begin(), mesh.used.end(), size_t(0));
    dm.areas = areas.done();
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
    dm.positions = positions.done();
    dm.t = uint32_t(mesh.triangle_areas.size());
    dm.input_index_buffer = input_index.done();
    dm.vertex_keys = vertex_keys.done();
    return dm;
}

void upload_csr(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    const uint32_t n = dm.n;
    const std::vector<uint32_t> internal = internal_index(dm);
    Filling<uint32_t> offsets(memory, size_t(n) + 1), adjacency(memory, 2 * mesh.neighbours.size());
    renumber_runs(mesh.row_offsets, dm, offsets.data(), [&](uint32_t e, uint32_t o) {
        adjacency[2 * size_t(o)] = internal[mesh.neighbours[e]];
        std::memcpy(&adjacency[2 * size_t(o) + 1], &mesh.edge_lengths[e], sizeof(float));
    });
    dm.row_offsets = offsets.done();
    dm.adjacency = adjacency.done();
}

void upload_corners(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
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
    const std::vector<uint32_t> internal = internal_index(dm);
    Filling<uint32_t> triangles(memory, mesh.triangles.size());  // with internal vertex ids
    for (size_t i = 0; i < mesh.triangles.size(); ++i) triangles[i] = internal[mesh.triangles[i]];
    dm.triangle_areas = memory.buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(double) * std::max<size_t>(1, dm.t),
                                      const_cast<double*>(mesh.triangle_areas.data()));
    // Triangles by their first corner's place on the curve, in input order among equals (a counting sort).
    dm.triangle_order.resize(dm.t);
    {
        std::vector<uint32_t> start(size_t(n) + 1, 0);
        for (uint32_t t = 0; t < dm.t; ++t) ++start[size_t(triangles[3 * size_t(t)]) + 1];
        for (uint32_t v = 0; v < n; ++v) start[v + 1] += start[v];
        for (uint32_t t = 0; t < dm.t; ++t) dm.triangle_order[start[triangles[3 * size_t(t)]]++] = t;
    }
    dm.triangles = triangles.done();
    dm.triangle_order_buffer =
        memory.buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(uint32_t) * dm.t, dm.triangle_order.data());
    Filling<uint32_t> triangle_keys(memory, dm.t);
    for (uint32_t t = 0; t < dm.t; ++t) triangle_keys[t] = mesh.triangle_key(t);
    dm.triangle_keys = triangle_keys.done();
}

void upload_rows(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    Filling<uint32_t> rows(memory, dense_rows_words(mesh.row_offsets.data(), dm.n));
    dense_rows(mesh, dm, internal_index(dm), rows.data());
    dm.rows = rows.done();
}

}  // namespace cpc::ocl
