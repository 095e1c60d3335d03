// The bounded Dijkstra front against brute force: the least fixpoint of
// single-precision Bellman-Ford relaxations (bit-exact) and all-pairs
// Floyd-Warshall in double precision.
#include <catch2/catch.hpp>

#include <limits>
#include <map>

#include "geodesic/bounded_dijkstra.hpp"
#include "mesh/generators.hpp"

namespace {

cpc::CsrGraph graph_of(const cpc::MeshData& m) {
    return {m.row_offsets.data(), m.neighbours.data(), m.edge_lengths.data(), m.vertex_count()};
}

std::map<uint32_t, float> bellman_ford(const cpc::MeshData& m, uint32_t source, float radius) {
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> d(m.vertex_count(), inf);
    d[source] = 0;
    for (bool changed = true; changed;) {
        changed = false;
        for (uint32_t u = 0; u < m.vertex_count(); ++u) {
            if (d[u] == inf) continue;
            for (uint32_t e = m.row_offsets[u]; e < m.row_offsets[u + 1]; ++e) {
                const float nd = d[u] + m.edge_lengths[e];
                if (nd < radius && nd < d[m.neighbours[e]]) d[m.neighbours[e]] = nd, changed = true;
            }
        }
    }
    std::map<uint32_t, float> out;
    for (uint32_t v = 0; v < m.vertex_count(); ++v)
        if (d[v] < radius) out[v] = d[v];
    return out;
}

std::map<uint32_t, float> dijkstra(cpc::BoundedDijkstra& solver, uint32_t source, float radius) {
    std::map<uint32_t, float> out;
    float last = 0;
    solver.run(source, radius, [&](uint32_t v, float d) {
        REQUIRE(out.count(v) == 0);  // each vertex visited once
        REQUIRE(d >= last);          // in order of distance
        REQUIRE(d < radius);
        last = d;
        out[v] = d;
    });
    return out;
}

std::vector<cpc::MeshData> suite() {
    std::vector<cpc::MeshData> s;
    s.push_back(cpc::make_grid(1.0, 1.0, 23, 17, 0.3, true, 4));
    s.push_back(cpc::make_icosphere(1.0, 3));
    s.push_back(cpc::make_torus(1.0, 0.35, 31, 13));
    // A non-manifold fin glued to a square, plus a separate triangle.
    s.push_back(cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1, 5, 5, 0, 6, 5, 0, 5, 6, 0},
                                     {0, 1, 2, 0, 2, 3, 0, 2, 4, 5, 6, 7}, {}));
    return s;
}

}  // namespace

TEST_CASE("bounded Dijkstra equals the Bellman-Ford fixpoint exactly", "[geodesic]") {
    for (const cpc::MeshData& m : suite()) {
        cpc::BoundedDijkstra solver(graph_of(m));
        const float diag = float(m.report.bbox_diagonal);
        for (uint32_t source = 0; source < m.vertex_count(); source += 1 + uint32_t(m.vertex_count() / 13)) {
            for (float radius : {0.05f * diag, 0.2f * diag, 0.6f * diag, 3.0f * diag}) {
                INFO("vertices " << m.vertex_count() << " source " << source << " radius " << radius);
                const auto expect = bellman_ford(m, source, radius);
                const auto got = dijkstra(solver, source, radius);  // reuses the solver: touched lists reset
                CHECK(got == expect);
            }
        }
    }
}

TEST_CASE("bounded Dijkstra agrees with double-precision all-pairs shortest paths", "[geodesic]") {
    const cpc::MeshData m = cpc::make_grid(1.0, 1.0, 9, 8, 0.25, true, 2);
    const std::size_t n = m.vertex_count();
    std::vector<double> D(n * n, std::numeric_limits<double>::infinity());
    for (std::size_t v = 0; v < n; ++v) {
        D[v * n + v] = 0;
        for (uint32_t e = m.row_offsets[v]; e < m.row_offsets[v + 1]; ++e) {
            const uint32_t w = m.neighbours[e];
            double d2 = 0;
            for (int k = 0; k < 3; ++k) d2 += std::pow(m.positions[3 * v + k] - m.positions[3 * w + k], 2);
            D[v * n + w] = std::sqrt(d2);
        }
    }
    for (std::size_t k = 0; k < n; ++k)
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = 0; j < n; ++j) D[i * n + j] = std::min(D[i * n + j], D[i * n + k] + D[k * n + j]);
    cpc::BoundedDijkstra solver(graph_of(m));
    for (uint32_t s = 0; s < n; s += 7) {
        const auto got = dijkstra(solver, s, 10.0f);
        REQUIRE(got.size() == n);
        for (const auto& [v, d] : got) CHECK(d == Approx(D[s * n + v]).epsilon(1e-6).margin(1e-7));
    }
}

TEST_CASE("the front stops strictly inside the radius", "[geodesic]") {
    // A path 0 - 1 - 2 with unit edges: radius 1 reaches only the source.
    const cpc::MeshData m = cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2}, {});
    cpc::BoundedDijkstra solver(graph_of(m));
    CHECK(dijkstra(solver, 0, 1.0f).size() == 1);
    CHECK(dijkstra(solver, 0, std::nextafter(1.0f, 2.0f)).size() == 3);
    CHECK(dijkstra(solver, 0, 0.0f).empty());
}
