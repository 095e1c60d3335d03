// SPDX-License-Identifier: Apache-2.0
#include "mesh/curve.hpp"

#include <algorithm>
#include <array>
#include <functional>
#include <memory>
#include <mutex>
#include <utility>

#include "util/huge_pages.hpp"

namespace cpc {

struct MeshCache {
    std::mutex mutex;
    std::shared_ptr<const VertexCurve> vertices;
    std::shared_ptr<const std::vector<uint32_t>> triangles;
    std::shared_ptr<const HugeUninitVector<uint32_t>> rows;
    // keep_build_pages: a lock of their own, as the curves are kept while being made under `mutex`
    std::mutex pages_mutex;
    std::vector<std::shared_ptr<void>> build_pages;
    std::size_t build_bytes = 0;
};

std::shared_ptr<MeshCache> new_mesh_cache() { return std::make_shared<MeshCache>(); }

void keep_build_pages(const MeshData& mesh, std::shared_ptr<void> storage, std::size_t bytes) {
    if (!mesh.cache || bytes < HugeAllocator<char>::kBlock) return;
    std::lock_guard<std::mutex> lock(mesh.cache->pages_mutex);
    mesh.cache->build_pages.push_back(std::move(storage));
    mesh.cache->build_bytes += bytes;
}

void release_build_pages(const MeshData& mesh) {
    if (!mesh.cache) return;
    std::vector<std::shared_ptr<void>> pages;
    {
        std::lock_guard<std::mutex> lock(mesh.cache->pages_mutex);
        pages.swap(mesh.cache->build_pages);
        mesh.cache->build_bytes = 0;
    }
}  // freed here, outside the lock

std::size_t build_pages_kept(const MeshData& mesh) {
    if (!mesh.cache) return 0;
    std::lock_guard<std::mutex> lock(mesh.cache->pages_mutex);
    return mesh.cache->build_bytes;
}

bool curves_made(const MeshData& mesh) {
    if (!mesh.cache) return false;
    std::lock_guard<std::mutex> lock(mesh.cache->mutex);
    return mesh.cache->vertices && mesh.cache->triangles;
}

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

// n codes, uninitialised, on huge pages: every one is written before it is read, so no pass
// clears them first (at 655k that was 10 MB written twice).
HugeUninitVector<uint64_t> fresh_codes(std::size_t n) { return HugeUninitVector<uint64_t>(std::max<std::size_t>(n, 1)); }

// Each vertex's Morton code above its index (code << 32 | v), so that one array moves.
HugeUninitVector<uint64_t> coded_vertices(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const MeshReport& rep = mesh.report;
    const double extent = std::max({rep.bbox_max[0] - rep.bbox_min[0], rep.bbox_max[1] - rep.bbox_min[1],
                                    rep.bbox_max[2] - rep.bbox_min[2], 1e-300});
    const double scale = 1.0 / extent;
    std::array<uint32_t, 1024> spread_bits;  // a table: the shifts cost more than the rest of the code
    for (uint32_t q = 0; q < 1024; ++q) spread_bits[q] = spread(q);
    HugeUninitVector<uint64_t> coded = fresh_codes(n);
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

// Ten bits of a code, digit `d` (0 the lowest).
uint32_t digit(uint64_t coded, int d) { return uint32_t(coded >> (32 + 10 * d)) & 1023u; }

VertexCurve make_vertex_curve(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    HugeUninitVector<uint64_t> coded = coded_vertices(mesh), sorted = fresh_codes(n);
    // A stable radix sort of the 30-bit codes, ten bits a pass: at 655k a few milliseconds where
    // sorting the codes with their indices took 0.05 s.  The three digits are counted in one
    // read, and the last pass puts each vertex on the curve itself, not a code to read again.
    std::vector<uint32_t> start(3 * 1024, 0);
    for (std::size_t i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d) ++start[1024 * d + digit(coded[i], d)];
    for (int d = 0; d < 3; ++d) {
        uint32_t at = 0;
        for (uint32_t b = 0; b < 1024; ++b) at += std::exchange(start[1024 * d + b], at);
    }
    for (int d = 0; d < 2; ++d) {
        uint32_t* next = &start[1024 * d];
        for (std::size_t i = 0; i < n; ++i) sorted[next[digit(coded[i], d)]++] = coded[i];
        coded.swap(sorted);
    }
    VertexCurve curve;
    curve.vertices = huge_vector<uint32_t>(n);
    curve.place = huge_vector<uint32_t>(n);
    uint32_t* next = &start[2048];
    for (std::size_t i = 0; i < n; ++i) {
        const uint32_t v = uint32_t(coded[i]), k = next[digit(coded[i], 2)]++;
        curve.vertices[k] = v;
        curve.place[v] = k;
    }
    keep_build_pages(mesh, std::move(coded));  // the codes: 16 bytes a vertex
    keep_build_pages(mesh, std::move(sorted));
    return curve;
}

std::vector<uint32_t> make_triangle_curve(const MeshData& mesh, const VertexCurve& curve) {
    const std::size_t t = mesh.triangles.size() / 3;
    std::vector<uint32_t> first = huge_vector<uint32_t>(t), order = huge_vector<uint32_t>(t);
    for (std::size_t i = 0; i < t; ++i) first[i] = curve.place[mesh.triangles[3 * i]];
    counting_scatter(
        t, mesh.vertex_count(), [&](std::size_t i) { return first[i]; },
        [&](uint32_t at, std::size_t i) { order[at] = uint32_t(i); });
    keep_build_pages(mesh, std::move(first));
    return order;
}

}  // namespace

std::shared_ptr<const VertexCurve> vertex_curve(const MeshData& mesh) {
    return cached(mesh, &MeshCache::vertices,
                  [&] { return std::make_shared<const VertexCurve>(make_vertex_curve(mesh)); });
}

std::shared_ptr<const HugeUninitVector<uint32_t>> curve_rows(const MeshData& mesh,
                                                        const std::function<HugeUninitVector<uint32_t>()>& make) {
    return cached(mesh, &MeshCache::rows, [&] { return std::make_shared<const HugeUninitVector<uint32_t>>(make()); });
}

std::shared_ptr<const std::vector<uint32_t>> triangle_curve(const MeshData& mesh) {
    const std::shared_ptr<const VertexCurve> curve = vertex_curve(mesh);  // before the lock: it takes it too
    return cached(mesh, &MeshCache::triangles,
                  [&] { return std::make_shared<const std::vector<uint32_t>>(make_triangle_curve(mesh, *curve)); });
}

}  // namespace cpc
