// SPDX-License-Identifier: Apache-2.0
// Validation and flattening of a triangle soup into MeshData.
#include "mesh/mesh_data.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <numeric>
#include <string>
#include <system_error>

#include "mesh/corner_angles.hpp"
#include "mesh/curve.hpp"
#include "util/error.hpp"
#include "util/huge_pages.hpp"
#include "util/union_find.hpp"

namespace cpc {
namespace {

struct UndirectedEdge {
    uint32_t a, b;        // a < b
    uint32_t triangles;   // incident triangles
};

void validate(const std::vector<double>& positions, const std::vector<uint32_t>& triangles,
              const std::vector<double>& uvs, const std::vector<double>& corner_uvs) {
    const std::size_t n = positions.size() / 3;
    if (n == 0) fail(CPC_ERROR_EMPTY_MESH, "mesh has no vertices");
    if (triangles.empty()) fail(CPC_ERROR_EMPTY_MESH, "mesh has no triangles");
    if (n > UINT32_MAX - 1)
        fail(CPC_ERROR_INVALID_PARAMETER, "mesh has more than 2^32 - 2 vertices");
    // Triangle sides are counted in 32 bits.
    if (triangles.size() > UINT32_MAX)
        fail(CPC_ERROR_INVALID_PARAMETER, "mesh has more than 1,431,655,765 triangles");
    for (std::size_t i = 0; i < positions.size(); ++i)
        if (!std::isfinite(positions[i]))
            fail(CPC_ERROR_NONFINITE_VALUE, "vertex " + std::to_string(i / 3) +
                                                " has a non-finite coordinate");
    for (std::size_t i = 0; i < triangles.size(); ++i)
        if (triangles[i] >= n)
            fail(CPC_ERROR_INDEX_OUT_OF_RANGE,
                 "triangle " + std::to_string(i / 3) + " names vertex " +
                     std::to_string(triangles[i]) + " but the mesh has " + std::to_string(n) +
                     " vertices");
    if (!uvs.empty()) {
        if (uvs.size() != 2 * n) fail(CPC_ERROR_INTERNAL, "uv array size does not match vertices");
        for (std::size_t i = 0; i < uvs.size(); ++i)
            if (!std::isfinite(uvs[i]))
                fail(CPC_ERROR_NONFINITE_VALUE,
                     "vertex " + std::to_string(i / 2) + " has a non-finite uv");
    }
    if (!corner_uvs.empty()) {
        if (corner_uvs.size() != 2 * triangles.size())
            fail(CPC_ERROR_INTERNAL, "corner uv array size does not match triangles");
        for (std::size_t i = 0; i < corner_uvs.size(); ++i)
            if (!std::isfinite(corner_uvs[i]))
                fail(CPC_ERROR_NONFINITE_VALUE,
                     "triangle " + std::to_string(i / 6) + " has a non-finite corner uv");
    }
}

double distance(const std::vector<double>& p, uint32_t a, uint32_t b) {
    const double dx = p[3 * a] - p[3 * b], dy = p[3 * a + 1] - p[3 * b + 1],
                 dz = p[3 * a + 2] - p[3 * b + 2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double triangle_area(const std::vector<double>& p, uint32_t a, uint32_t b, uint32_t c) {
    const double u[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]};
    const double v[3] = {p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]};
    const double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2],
                 z = u[0] * v[1] - u[1] * v[0];
    return 0.5 * std::sqrt(x * x + y * y + z * z);
}

// Calls f(a, b) for each distinct side of triangle v with a < b (repeated corners make none or fewer).
template <class F>
void for_each_side(const uint32_t* v, F&& f) {
    uint32_t seen[3][2];
    int count = 0;
    for (int s = 0; s < 3; ++s) {
        uint32_t a = v[s], b = v[(s + 1) % 3];
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        bool repeat = false;
        for (int k = 0; k < count; ++k) repeat |= seen[k][0] == a && seen[k][1] == b;
        if (repeat) continue;
        seen[count][0] = a;
        seen[count][1] = b;
        ++count;
        f(a, b);
    }
}

// Vertex and triangle areas, degenerate triangles, and the undirected edges (a < b, sorted) with
// the number of triangles on each.
using EdgeList = std::vector<UndirectedEdge, HugeAllocator<UndirectedEdge>>;
EdgeList areas_and_edges(MeshData& m) {
    const std::size_t n = m.vertex_count();
    const std::size_t t = m.triangles.size() / 3;
    MeshReport& rep = m.report;
    m.vertex_areas.assign(n, 0.0);
    m.triangle_areas.assign(t, 0.0);
    m.used.assign(n, 0);
    // Undirected sides (a < b) bucketed by a, a counting sort: sides_from[a] .. sides_from[a + 1]
    // will hold the b of each triangle side whose smaller end is a.
    std::vector<uint32_t> sides_from(n + 1, 0);
    for (std::size_t i = 0; i < t; ++i) {
        const uint32_t v[3] = {m.triangles[3 * i], m.triangles[3 * i + 1], m.triangles[3 * i + 2]};
        for (uint32_t x : v) m.used[x] = 1;
        const bool repeated = v[0] == v[1] || v[1] == v[2] || v[0] == v[2];
        const double area = repeated ? 0.0 : triangle_area(m.positions, v[0], v[1], v[2]);
        double longest = 0.0;
        for (int s = 0; s < 3; ++s) longest = std::max(longest, distance(m.positions, v[s], v[(s + 1) % 3]));
        // Relative threshold: an area below rounding noise of the edge lengths is zero.
        if (repeated || area <= 1e-14 * longest * longest) ++rep.degenerate_triangles;
        rep.area += area;
        m.triangle_areas[i] = area;
        if (!repeated)
            for (uint32_t x : v) m.vertex_areas[x] += area / 3.0;
        for_each_side(v, [&](uint32_t a, uint32_t) { ++sides_from[a + 1]; });
    }
    for (std::size_t v = 0; v < n; ++v) sides_from[v + 1] += sides_from[v];
    HugeUninitVector<uint32_t> side_to(sides_from[n]);
    {
        std::vector<uint32_t> fill(sides_from.begin(), sides_from.end() - 1);
        for (std::size_t i = 0; i < t; ++i)
            for_each_side(&m.triangles[3 * i], [&](uint32_t a, uint32_t b) { side_to[fill[a]++] = b; });
    }
    // Each bucket sorted (a few entries), the sides are in (a, b) order: a run of equal b is one
    // edge, its length the number of triangles on it.  Sorting buckets instead of all 3t sides
    // at once was most of building a 10M-vertex mesh.
    for (std::size_t a = 0; a < n; ++a)
        std::sort(side_to.begin() + std::ptrdiff_t(sides_from[a]), side_to.begin() + std::ptrdiff_t(sides_from[a + 1]));
    EdgeList edges;
    edges.reserve(sides_from[n]);
    for (std::size_t a = 0; a < n; ++a)
        for (uint32_t i = sides_from[a]; i < sides_from[a + 1];) {
            uint32_t j = i;
            while (j < sides_from[a + 1] && side_to[j] == side_to[i]) ++j;
            edges.push_back({uint32_t(a), side_to[i], j - i});
            i = j;
        }
    keep_build_pages(m, std::move(side_to));  // 12 bytes a triangle (keep_build_pages)
    rep.edges = edges.size();
    if (2 * edges.size() > UINT32_MAX)  // the adjacency's offsets are 32-bit
        fail(CPC_ERROR_INVALID_PARAMETER, "mesh has " + std::to_string(edges.size()) +
                                              " edges; at most 2,147,483,647 fit the adjacency");

    return edges;
}

// The adjacency as CSR rows, each in ascending neighbour order, with the edges' lengths; the
// report's edge counts and mean length; uf joins the ends of every edge.
void build_rows(MeshData& m, const EdgeList& edges, UnionFind& uf) {
    const std::size_t n = m.vertex_count();
    MeshReport& rep = m.report;
    std::vector<uint32_t> degree(n, 0);
    double length_sum = 0.0;
    for (const UndirectedEdge& e : edges) {
        if (e.triangles == 1) ++rep.boundary_edges;
        if (e.triangles >= 3) ++rep.nonmanifold_edges;
        ++degree[e.a];
        ++degree[e.b];
        length_sum += distance(m.positions, e.a, e.b);
        uf.unite(e.a, e.b);
    }
    rep.mean_edge_length = edges.empty() ? 0.0 : length_sum / double(edges.size());

    m.row_offsets.assign(n + 1, 0);
    for (std::size_t v = 0; v < n; ++v) m.row_offsets[v + 1] = m.row_offsets[v] + degree[v];
    m.neighbours.resize(m.row_offsets[n]);
    m.edge_lengths.resize(m.row_offsets[n]);
    std::vector<uint32_t> fill(m.row_offsets.begin(), m.row_offsets.end() - 1);
    // Edges are sorted by (a, b), so each row receives its neighbours in ascending order
    // for the a side; the b side is sorted afterwards.
    for (const UndirectedEdge& e : edges) {
        const float len = float(distance(m.positions, e.a, e.b));
        m.report.longest_edge = std::max(m.report.longest_edge, len);
        m.neighbours[fill[e.a]] = e.b;
        m.edge_lengths[fill[e.a]++] = len;
        m.neighbours[fill[e.b]] = e.a;
        m.edge_lengths[fill[e.b]++] = len;
    }
    for (std::size_t v = 0; v < n; ++v) {
        const uint32_t begin = m.row_offsets[v], end = m.row_offsets[v + 1];
        std::vector<std::pair<uint32_t, float>> row;
        bool sorted = true;
        for (uint32_t e = begin + 1; e < end; ++e) sorted &= m.neighbours[e - 1] < m.neighbours[e];
        if (sorted) continue;
        for (uint32_t e = begin; e < end; ++e) row.emplace_back(m.neighbours[e], m.edge_lengths[e]);
        std::sort(row.begin(), row.end());
        for (uint32_t e = begin; e < end; ++e) {
            m.neighbours[e] = row[e - begin].first;
            m.edge_lengths[e] = row[e - begin].second;
        }
    }

}

void build_corners(MeshData& m) {
    const std::size_t n = m.vertex_count();
    const std::size_t t = m.triangles.size() / 3;
    // Vertex -> incident triangles (three distinct corners), for the fronts across triangles: the
    // two other corners inline, so a front reads one contiguous run per vertex.
    m.corner_offsets.assign(n + 1, 0);
    for (std::size_t i = 0; i < t; ++i) {
        const uint32_t* v = &m.triangles[3 * i];
        if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
        for (int k = 0; k < 3; ++k) ++m.corner_offsets[v[k] + 1];
    }
    for (std::size_t v = 0; v < n; ++v) m.corner_offsets[v + 1] += m.corner_offsets[v];
    m.corner_pairs.resize(2 * std::size_t(m.corner_offsets[n]));
    std::vector<uint32_t> corner_fill(m.corner_offsets.begin(), m.corner_offsets.end() - 1);
    for (std::size_t i = 0; i < t; ++i) {
        const uint32_t* v = &m.triangles[3 * i];
        if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
        for (int k = 0; k < 3; ++k) {
            const std::size_t c = corner_fill[v[k]]++;
            m.corner_pairs[2 * c] = v[(k + 1) % 3];
            m.corner_pairs[2 * c + 1] = v[(k + 2) % 3];
        }
    }
    m.corner_angles = corner_angles(m.positions, m.corner_offsets, m.corner_pairs);
}

// The used vertices' bounding box.
void bounding_box(MeshData& m) {
    const std::size_t n = m.vertex_count();
    MeshReport& rep = m.report;
    bool first = true;
    for (std::size_t v = 0; v < n; ++v) {
        if (!m.used[v]) continue;
        for (int k = 0; k < 3; ++k) {
            const double x = m.positions[3 * v + k];
            rep.bbox_min[k] = first ? x : std::min(rep.bbox_min[k], x);
            rep.bbox_max[k] = first ? x : std::max(rep.bbox_max[k], x);
        }
        first = false;
    }
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) d2 += (rep.bbox_max[k] - rep.bbox_min[k]) * (rep.bbox_max[k] - rep.bbox_min[k]);
    rep.bbox_diagonal = std::sqrt(d2);
}

// Isolated vertices and components.
void finish_report(MeshData& m, UnionFind& uf) {
    const std::size_t n = m.vertex_count();
    MeshReport& rep = m.report;
    for (std::size_t v = 0; v < n; ++v) {
        if (!m.used[v])
            ++rep.isolated_vertices;
        else if (uf.find(uint32_t(v)) == v)
            ++rep.components;
    }
}

// Meshes from this many vertices make their curves and corners on threads of their own.
constexpr std::size_t kThreadedBuildVertices = std::size_t(1) << 15;

// `make` run on a thread of its own beside the rest of the build where the mesh is large (and a
// thread is to be had), else here; the returned future joins it.
template <class Make>
std::future<void> beside_build(const MeshData& m, Make make) {
    if (m.vertex_count() >= kThreadedBuildVertices) {
        try {
            return std::async(std::launch::async, make);
        } catch (const std::system_error&) {  // no thread to be had: made here
        }
    }
    make();
    return {};
}

}  // namespace

double MeshReport::farthest_coordinate() const {
    double far = 0;
    for (int k = 0; k < 3; ++k) far = std::max({far, std::abs(bbox_min[k]), std::abs(bbox_max[k])});
    return far;
}

MeshData build_mesh_data(std::vector<double> positions, std::vector<uint32_t> triangles,
                         std::vector<double> uvs, std::vector<double> corner_uvs) {
    validate(positions, triangles, uvs, corner_uvs);
    if (corner_uvs.empty() && !uvs.empty()) {
        corner_uvs.resize(2 * triangles.size());
        for (std::size_t c = 0; c < triangles.size(); ++c) {
            corner_uvs[2 * c] = uvs[2 * triangles[c]];
            corner_uvs[2 * c + 1] = uvs[2 * triangles[c] + 1];
        }
    }
    static std::atomic<uint64_t> next_id{1};
    MeshData m;
    m.id = next_id++;
    m.cache = new_mesh_cache();
    m.positions = std::move(positions);
    m.triangles = std::move(triangles);
    m.uvs = std::move(uvs);
    m.corner_uvs = std::move(corner_uvs);
    const std::size_t n = m.vertex_count();
    const std::size_t t = m.triangles.size() / 3;
    MeshReport& rep = m.report;
    rep.vertices = n;
    rep.triangles = t;

    // The corners and their angles read the positions and triangles alone (their fans' angles
    // were a fifth of loading a 140k-vertex scan).
    std::future<void> corners = beside_build(m, [&m] { build_corners(m); });
    EdgeList edges = areas_and_edges(m);
    bounding_box(m);
    // The mesh's curves (mesh/curve.hpp), made with it rather than by the first synthesis on the
    // OpenCL engine, which waited on the sorts (at 655k vertices a third of its upload); they read
    // the positions, triangles and bounding box only.
    std::future<void> curves = beside_build(m, [&m] {
        triangle_curve(m);  // and the vertices' curve it is made from
    });
    UnionFind uf(n);
    build_rows(m, edges, uf);
    finish_report(m, uf);
    if (corners.valid()) corners.get();
    if (curves.valid()) curves.get();
    keep_build_pages(m, std::move(edges));
    return m;
}

}  // namespace cpc
