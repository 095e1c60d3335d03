// SPDX-License-Identifier: Apache-2.0
#include "opencl/device_mesh.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <utility>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "util/kernel_code.hpp"
#include "util/parallel.hpp"

namespace cpc::ocl {
namespace {

// The mesh's adjacency, renumbered, as the dense kernel's rows of kRow (neighbour, length
// bits) edges (CPC_ROW in fronts.cl): padded with infinite lengths; a longer row keeps kRow - 1
// edges and, in its last slot, a NaN length and the place of a count and the rest, after all rows.
constexpr uint32_t kRow = 8;

uint32_t float_bits(float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return bits;
}

// A row's cache line to its place, past the caches where the CPU can: the rows are written
// once, far apart, and read only by the kernels, later.
void store_line(uint32_t* to, const uint32_t (&line)[2 * kRow]) {
#ifdef __SSE2__
    if (reinterpret_cast<std::uintptr_t>(to) % 16 == 0) {
        for (int q = 0; q < 4; ++q)
            _mm_stream_si128(reinterpret_cast<__m128i*>(to) + q, _mm_loadu_si128(reinterpret_cast<const __m128i*>(line) + q));
        return;
    }
#endif
    std::memcpy(to, line, sizeof line);
}
// The streamed lines in memory before the buffer is unmapped (run on each thread that streamed).
void fence_lines() {
#ifdef __SSE2__
    _mm_sfence();
#endif
}

// Input vertices per chunk of the rows' build: chunks are what threads take, and where each
// chunk's long rows put their rests is fixed by the chunk alone, so the rows are the same on
// any number of threads.
constexpr uint32_t kRowChunk = 1u << 14;

// The end of chunk c of n vertices.
uint32_t chunk_end(uint32_t c, uint32_t n) { return uint32_t(std::min<size_t>(n, size_t(c + 1) * kRowChunk)); }

// The chunks of n vertices.
uint32_t chunk_count(uint32_t n) { return uint32_t((size_t(n) + kRowChunk - 1) / kRowChunk); }

// job(c) for every chunk c of n vertices, on every thread, each taking chunks as they come: a
// team, not run_chunks, whose 5 ms polls would be much of a pass of milliseconds.  A first
// upload's passes write fresh memory, so each thread also faults in its own share of it.
template <class Job>
void over_chunks(uint32_t n, const Job& job) {
    const uint32_t chunks = chunk_count(n);
    std::atomic<uint32_t> next{0};
    Team team(int(std::clamp<size_t>(chunks, 1, size_t(resolve_threads(0)))));
    team.run([&](int) {
        for (uint32_t c = next++; c < chunks; c = next++) job(c, c * kRowChunk, chunk_end(c, n));
    });
}

// Edge slots input vertex u takes past the rows: for a long row its count and its rest.
uint32_t rest_slots(const MeshData& mesh, uint32_t u) {
    const uint32_t degree = mesh.row_offsets[u + 1] - mesh.row_offsets[u];
    return degree > kRow ? 1 + degree - (kRow - 1) : 0;
}

// Writes the row of input vertex u at `row` (two words an edge slot) and its rest, if it has
// one, at edge slot `rest` of `rows`; internal(u) renumbers.  Returns the slots the rest took.
template <class Internal>
uint32_t dense_row(const MeshData& mesh, const Internal& internal, uint32_t u, uint32_t* row, uint32_t* rows,
                   size_t rest) {
    static const uint32_t inf_bits = float_bits(std::numeric_limits<float>::infinity()),
                          nan_bits = float_bits(std::numeric_limits<float>::quiet_NaN());
    auto put = [](uint32_t* at, size_t slot, uint32_t to, uint32_t length_bits) {
        at[2 * slot] = to;
        at[2 * slot + 1] = length_bits;
    };
    auto edge = [&](uint32_t* at, size_t slot, uint32_t e) {
        put(at, slot, internal(mesh.neighbours[e]), float_bits(mesh.edge_lengths[e]));
    };
    const uint32_t first = mesh.row_offsets[u], degree = mesh.row_offsets[u + 1] - first;
    const uint32_t in_row = degree > kRow ? kRow - 1 : degree;
    uint32_t line[2 * kRow];
    for (uint32_t k = 0; k < in_row; ++k) edge(line, k, first + k);
    for (uint32_t k = in_row; k < kRow; ++k) put(line, k, internal(u), inf_bits);
    if (degree > kRow) {
        put(line, kRow - 1, uint32_t(rest), nan_bits);
        put(rows, rest, degree - in_row, 0);
        for (uint32_t k = in_row; k < degree; ++k) edge(rows, rest + 1 + k - in_row, first + k);
    }
    store_line(row, line);
    return degree > kRow ? 1 + degree - in_row : 0;
}

// Each chunk's first edge slot past the rows for its long rows' rests; the last, all the slots.
std::vector<size_t> rest_offsets(const MeshData& mesh, uint32_t n) {
    const uint32_t chunks = chunk_count(n);
    std::vector<size_t> rest_at(size_t(chunks) + 1, size_t(n) * kRow);
    for (uint32_t c = 0; c < chunks; ++c) {
        size_t extra = 0;
        for (uint32_t u = c * kRowChunk; u < chunk_end(c, n); ++u) extra += rest_slots(mesh, u);
        rest_at[c + 1] = rest_at[c] + extra;
    }
    if (rest_at[chunks] > std::numeric_limits<uint32_t>::max())
        fail(CPC_ERROR_TOO_MUCH_WORK, "the mesh's adjacency rows do not fit 32-bit indices");
    return rest_at;
}

// The rows (CPC_ROW in fronts.cl), the long rows' rests after them (rest_offsets), to `rows`,
// straight from the mesh's own CSR (input order; internal(u) renumbers), on every thread.  The
// CSR is read in its own order and each row streamed to where it goes: read along the curve,
// the mesh's runs came at random and the build waited on memory (at 655k two to three times the
// CPU time, on one thread).
template <class Internal>
void fill_rows(const MeshData& mesh, uint32_t n, const Internal& internal, const std::vector<size_t>& rest_at,
               uint32_t* rows) {
    over_chunks(n, [&](uint32_t c, uint32_t begin, uint32_t end) {
        size_t rest = rest_at[c];
        for (uint32_t u = begin; u < end; ++u)
            rest += dense_row(mesh, internal, u, rows + 2 * kRow * size_t(internal(u)), rows, rest);
        fence_lines();
    });
}

// The rows' buffer, filled in place.
template <class Internal>
Buffer dense_rows_buffer(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm, const Internal& internal) {
    const std::vector<size_t> rest_at = rest_offsets(mesh, dm.n);
    Filling<uint32_t> filling(memory, 2 * rest_at.back());
    fill_rows(mesh, dm.n, internal, rest_at, filling.data());
    return filling.done();
}

// The rows along the curve where the device reads host memory: the mesh's own (curve_rows), made
// the first time any context needs them and the buffer on them, so a second context or engine on
// the mesh writes nothing (at 655k 42 MB, 0.03 s of a first upload).
Buffer kept_rows_buffer(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    const uint32_t* internal = dm.curve->place.data();
    dm.kept_rows = curve_rows(mesh, [&] {
        const std::vector<size_t> rest_at = rest_offsets(mesh, dm.n);
        HugeUninitVector<uint32_t> rows(2 * rest_at.back());  // every word written by fill_rows
        fill_rows(mesh, dm.n, [internal](uint32_t u) { return internal[u]; }, rest_at, rows.data());
        return rows;
    });
    return memory.buffer(CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, sizeof(uint32_t) * dm.kept_rows->size(),
                         const_cast<uint32_t*>(dm.kept_rows->data()));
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

// A read-only buffer of `values`, an array of the curve dm keeps: the array itself where the
// device reads host memory (nothing written; it lives as long as dm), else a copy.
Buffer curve_array(const Memory& memory, const DeviceMesh& dm, const std::vector<uint32_t>& values) {
    if (dm.host_reads && !values.empty())
        return memory.buffer(CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, sizeof(uint32_t) * values.size(),
                             const_cast<uint32_t*>(values.data()));
    Filling<uint32_t> copy(memory, values.size());
    std::copy(values.begin(), values.end(), copy.data());
    return copy.done();
}

// Another handle on b's buffer.
Buffer shared(const Buffer& b) {
    check(clRetainMemObject(b.get()), "clRetainMemObject");
    return Buffer(b.get());
}

// The buffer of the keys of `count` items (key(i) for item i).
template <class Key>
Buffer item_keys(const Memory& memory, size_t count, const Key& key) {
    Filling<uint32_t> keys(memory, count);
    for (size_t i = 0; i < count; ++i) keys[i] = key(uint32_t(i));
    return keys.done();
}

// 0, 1, ..., count - 1.
Buffer identity(const Memory& memory, size_t count) {
    Filling<uint32_t> ids(memory, count);
    std::iota(ids.data(), ids.data() + count, 0u);
    return ids.done();
}

// Input order: the per-vertex buffers, the mesh's own arrays where they can be used in place.
// Unless the mesh is a block an item's key is its index: one identity serves as merge_sums'
// input_index and as the vertices' and the triangles' keys.
void vertices_in_input_order(const Memory& memory, const MeshData& mesh, DeviceMesh& dm) {
    dm.areas = mesh_array(memory, dm, kAreas, mesh.vertex_areas);  // 0 at unused vertices: no triangle adds to them
    dm.input_index_buffer = identity(memory, mesh.block ? dm.n : std::max(dm.n, dm.t));
    dm.vertex_keys = mesh.block ? item_keys(memory, dm.n, [&](uint32_t v) { return mesh.vertex_key(v); })
                                : shared(dm.input_index_buffer);
    dm.vertex_order_buffer = curve_array(memory, dm, dm.curve->vertices);
}

// Morton order: the areas gathered along the curve (the positions when a synthesis reads them:
// upload_positions); the curve is the input index, and unless the mesh is a block the keys.
void vertices_along_curve(const Memory& memory, const MeshData& mesh, DeviceMesh& dm) {
    const uint32_t n = dm.n;
    const std::vector<uint32_t>& input = dm.curve->vertices;
    Filling<double> areas(memory, n);
    double* to = areas.data();
    over_chunks(n, [&](uint32_t, uint32_t begin, uint32_t end) {  // at 655k 5 ms on one thread
        for (uint32_t v = begin; v < end; ++v) to[v] = mesh.used[input[v]] ? mesh.vertex_areas[input[v]] : 0.0;
    });
    dm.areas = areas.done();
    dm.input_index_buffer = curve_array(memory, dm, input);
    dm.vertex_keys = mesh.block ? item_keys(memory, n, [&](uint32_t v) { return mesh.vertex_key(input[v]); })
                                : shared(dm.input_index_buffer);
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

// The mesh's longest edge and its used vertices' count: from its report where build_mesh_data
// filled it, else counted.
std::pair<float, size_t> longest_and_used(const MeshData& mesh) {
    const MeshReport& rep = mesh.report;
    if (rep.vertices == mesh.vertex_count() && rep.edges == mesh.neighbours.size() / 2)
        return {rep.longest_edge, rep.vertices - rep.isolated_vertices};
    float longest = 0;
    for (const float length : mesh.edge_lengths) longest = std::max(longest, length);
    return {longest, std::accumulate(mesh.used.begin(), mesh.used.end(), size_t(0))};
}

}  // namespace

DeviceMesh upload_mesh(const Memory& memory, const MeshData& mesh, double delta_edges, Storage storage) {
    DeviceMesh dm;
    dm.mesh_id = mesh.id;
    dm.n = uint32_t(mesh.vertex_count());
    dm.t = uint32_t(mesh.triangle_areas.size());
    // Fronts along a Morton curve walk memory a neighbour front has just walked.
    dm.curve = vertex_curve(mesh);
    // Not on Oclgrind, whose uninitialized-value check counts a buffer on host memory as never written.
    dm.host_reads = (memory.fill_flags & CL_MEM_ALLOC_HOST_PTR) && !memory.whole_host_writes;
    dm.input_order = storage == Storage::InputOrder;
    if (dm.input_order) {
        dm.in_place = dm.host_reads;
        vertices_in_input_order(memory, mesh, dm);
    } else {
        vertices_along_curve(memory, mesh, dm);
    }
    const auto [longest, used] = longest_and_used(mesh);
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
    dm.area_per_vertex = used ? std::max(mesh.report.area / used, 1e-300) : 1.0;
    return dm;
}

void upload_positions(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    if (dm.input_order) {
        dm.positions = mesh_array(memory, dm, kPositions, mesh.positions);
        return;
    }
    Filling<double> positions(memory, 3 * size_t(dm.n));
    for (uint32_t v = 0; v < dm.n; ++v)
        for (int k = 0; k < 3; ++k) positions[3 * size_t(v) + k] = mesh.positions[3 * size_t(dm.input_vertex(v)) + k];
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
        const std::vector<uint32_t>& internal = dm.curve->place;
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
    const std::vector<uint32_t>& internal = dm.curve->place;
    // Each vertex's triangles in the input's order, their corners with internal vertex ids.
    Filling<uint32_t> corner_offsets(memory, size_t(n) + 1), corner_pairs(memory, mesh.corner_pairs.size());
    Filling<float> corner_angles(memory, mesh.corner_angles.size());  // 4 per corner, then a fan per vertex
    const size_t corners = mesh.corner_pairs.size() / 2;
    renumber_runs(mesh.corner_offsets, dm, corner_offsets.data(), [&](uint32_t c, uint32_t o) {
        corner_pairs[2 * size_t(o)] = internal[mesh.corner_pairs[2 * size_t(c)]];
        corner_pairs[2 * size_t(o) + 1] = internal[mesh.corner_pairs[2 * size_t(c) + 1]];
        for (int k = 0; k < 4; ++k) corner_angles[4 * size_t(o) + k] = mesh.corner_angles[4 * size_t(c) + k];
    });
    for (uint32_t v = 0; v < n; ++v) corner_angles[4 * corners + v] = mesh.corner_angles[4 * corners + dm.input_vertex(v)];
    dm.corner_offsets = corner_offsets.done();
    dm.corner_pairs = corner_pairs.done();
    dm.corner_angles = corner_angles.done();
}

void upload_triangles(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    if (dm.input_order) {
        dm.triangles = mesh_array(memory, dm, kTriangles, mesh.triangles);
    } else {
        const std::vector<uint32_t>& internal = dm.curve->place;
        Filling<uint32_t> triangles(memory, mesh.triangles.size());  // with internal vertex ids
        for (size_t i = 0; i < mesh.triangles.size(); ++i) triangles[i] = internal[mesh.triangles[i]];
        dm.triangles = triangles.done();
    }
    dm.triangle_areas = mesh_array(memory, dm, kTriangles, mesh.triangle_areas);
    dm.triangle_order.of = triangle_curve(mesh);
    dm.triangle_order_buffer = curve_array(memory, dm, *dm.triangle_order.of);
    if (mesh.block)
        dm.triangle_keys = item_keys(memory, dm.t, [&](uint32_t t) { return mesh.triangle_key(t); });
    else  // in input order the identity covers the triangles too
        dm.triangle_keys = dm.input_order ? shared(dm.input_index_buffer) : identity(memory, dm.t);
}

void upload_rows(const Memory& memory, const MeshData& mesh, const DeviceMesh& dm) {
    if (dm.host_reads && !dm.input_order && mesh.cache) {
        dm.rows = kept_rows_buffer(memory, mesh, dm);
    } else if (dm.input_order) {
        dm.rows = dense_rows_buffer(memory, mesh, dm, [](uint32_t u) { return u; });
    } else {
        const uint32_t* internal = dm.curve->place.data();
        dm.rows = dense_rows_buffer(memory, mesh, dm, [internal](uint32_t u) { return internal[u]; });
    }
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
