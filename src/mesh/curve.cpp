// SPDX-License-Identifier: Apache-2.0
#include "mesh/curve.hpp"

#include <algorithm>
#include <array>
#include <mutex>

#include "util/huge_pages.hpp"

namespace cpc {

struct MeshCache {
    std::mutex mutex;
    std::shared_ptr<const VertexCurve> vertices;
    std::shared_ptr<const std::vector<uint32_t>> triangles;
};

std::shared_ptr<MeshCache> new_mesh_cache() { return std::make_shared<MeshCache>(); }

namespace {

// What mesh.cache keeps in `slot`, made by make() the first time (where the mesh has no
// cache, made each time).
template <class T, class Make>
std::shared_ptr<const T> cached(const MeshData& mesh, std::shared_ptr<const T> MeshCache::*slot, const Make& make) {
    if (!mesh.cache) return make();
    std::lock_guard<std::mutex> lock(mesh.cache->mutex);
    std::shared_ptr<const T>& kept = (*mesh.cache).*slot;
    if (!kept) kept = make();
    return kept;
}

// A stable counting sort: put(position, i) for every item i of [0, count), items of equal
// key(i) (< buckets) in the order of i.
template <class Key, class Put>
void counting_scatter(std::size_t count, std::size_t buckets, const Key& key, const Put& put) {
    std::vector<uint32_t> start(buckets, 0);
    for (std::size_t i = 0; i < count; ++i) ++start[key(i)];
    uint32_t at = 0;
    for (uint32_t& s : start) {
        const uint32_t c = s;
        s = at;
        at += c;
    }
    for (std::size_t i = 0; i < count; ++i) put(start[key(i)]++, i);
}

// Bit i of v to bit 3i.
uint32_t spread(uint32_t v) {
    v = (v | v << 16) & 0x030000ffu;
    v = (v | v << 8) & 0x0300f00fu;
    v = (v | v << 4) & 0x030c30c3u;
    v = (v | v << 2) & 0x09249249u;
    return v;
}

// Each vertex's Morton code above its index (code << 32 | v), so that one array moves.
std::vector<uint64_t> coded_vertices(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const MeshReport& rep = mesh.report;
    const double extent = std::max({rep.bbox_max[0] - rep.bbox_min[0], rep.bbox_max[1] - rep.bbox_min[1],
                                    rep.bbox_max[2] - rep.bbox_min[2], 1e-300});
    const double scale = 1.0 / extent;
    std::array<uint32_t, 1024> spread_bits;  // a table: the shifts cost more than the rest of the code
    for (uint32_t q = 0; q < 1024; ++q) spread_bits[q] = spread(q);
    std::vector<uint64_t> coded = huge_vector<uint64_t>(n);
    for (std::size_t v = 0; v < n; ++v) {
        const double* p = &mesh.positions[3 * v];
        uint64_t code = 0;
        for (int k = 0; k < 3; ++k) {
            const double t = std::clamp((p[k] - rep.bbox_min[k]) * scale, 0.0, 1.0);
            code |= uint64_t(spread_bits[uint32_t(t * 1023.0)]) << k;
        }
        coded[v] = code << 32 | v;
    }
    return coded;
}

VertexCurve make_vertex_curve(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    std::vector<uint64_t> coded = coded_vertices(mesh), sorted = huge_vector<uint64_t>(n);
    // A stable radix sort of the 30-bit codes, ten bits a pass: at 655k a few milliseconds where
    // sorting the codes with their indices took 0.05 s.
    for (int shift = 32; shift < 62; shift += 10) {
        counting_scatter(
            n, 1024, [&](std::size_t i) { return (coded[i] >> shift) & 1023u; },
            [&](uint32_t at, std::size_t i) { sorted[at] = coded[i]; });
        coded.swap(sorted);
    }
    VertexCurve curve;
    curve.vertices = huge_vector<uint32_t>(n);
    curve.place = huge_vector<uint32_t>(n);
    for (std::size_t k = 0; k < n; ++k) {
        const uint32_t v = uint32_t(coded[k]);
        curve.vertices[k] = v;
        curve.place[v] = uint32_t(k);
    }
    return curve;
}

std::vector<uint32_t> make_triangle_curve(const MeshData& mesh, const VertexCurve& curve) {
    const std::size_t t = mesh.triangles.size() / 3;
    std::vector<uint32_t> first = huge_vector<uint32_t>(t), order = huge_vector<uint32_t>(t);
    for (std::size_t i = 0; i < t; ++i) first[i] = curve.place[mesh.triangles[3 * i]];
    counting_scatter(
        t, mesh.vertex_count(), [&](std::size_t i) { return first[i]; },
        [&](uint32_t at, std::size_t i) { order[at] = uint32_t(i); });
    return order;
}

}  // namespace

std::shared_ptr<const VertexCurve> vertex_curve(const MeshData& mesh) {
    return cached(mesh, &MeshCache::vertices,
                  [&] { return std::make_shared<const VertexCurve>(make_vertex_curve(mesh)); });
}

std::shared_ptr<const std::vector<uint32_t>> triangle_curve(const MeshData& mesh) {
    const std::shared_ptr<const VertexCurve> curve = vertex_curve(mesh);  // before the lock: it takes it too
    return cached(mesh, &MeshCache::triangles,
                  [&] { return std::make_shared<const std::vector<uint32_t>>(make_triangle_curve(mesh, *curve)); });
}

}  // namespace cpc
