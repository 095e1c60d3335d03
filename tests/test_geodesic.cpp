// SPDX-License-Identifier: Apache-2.0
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

// ---- the metrics against exact distances ------------------------------------

#include "geodesic/bounded_front.hpp"
#include "mesh/loader.hpp"
#include "support.hpp"

namespace {

struct Accuracy {
    double mean = 0, max = 0;
    int count = 0;
};

uint32_t nearest_vertex(const cpc::MeshData& m, double x, double y, double z) {
    uint32_t best = 0;
    double bd = 1e300;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        const double d = std::hypot(m.positions[3 * v] - x, m.positions[3 * v + 1] - y, m.positions[3 * v + 2] - z);
        if (d < bd) bd = d, best = v;
    }
    return best;
}

// Relative error of a metric against `exact` for vertices 3 to 30 mean edges from the source.
template <class Exact>
Accuracy accuracy(const cpc::MeshData& m, cpc::MetricKind metric, uint32_t source, Exact exact) {
    const double h = m.report.mean_edge_length;
    cpc::BoundedFront front(m, metric);
    Accuracy a;
    double sum = 0;
    front.run(source, float(40 * h), [&](uint32_t v, float d) {
        const double e = exact(v);
        if (e < 3 * h || e > 30 * h) return;
        const double r = std::fabs(d - e) / e;
        sum += r, a.max = std::max(a.max, r), ++a.count;
    });
    a.mean = a.count ? sum / a.count : 0;
    return a;
}

}  // namespace

TEST_CASE("fmm distances are within 0.5% of exact geodesics on spheres and flat meshes", "[geodesic][metric]") {
    struct Case {
        const char* name;
        cpc::MeshData mesh;
        bool sphere;
    };
    std::vector<Case> cases;
    cases.push_back({"icosphere", cpc::make_icosphere(1.0, 6), true});
    cases.push_back({"regular grid, random diagonals", cpc::make_grid(1, 1, 160, 160, 0.0, true, 3), false});
    cases.push_back({"jittered grid, random diagonals", cpc::make_grid(1, 1, 160, 160, 0.3, true, 4), false});
    for (const Case& c : cases) {
        const cpc::MeshData& m = c.mesh;
        const uint32_t s = c.sphere ? nearest_vertex(m, 0, 0, 1) : nearest_vertex(m, 0.5, 0.5, 0);
        const double* p = m.positions.data();
        auto exact = [&](uint32_t v) {
            if (!c.sphere) return std::hypot(p[3 * v] - p[3 * s], p[3 * v + 1] - p[3 * s + 1], p[3 * v + 2] - p[3 * s + 2]);
            const double dot = p[3 * v] * p[3 * s] + p[3 * v + 1] * p[3 * s + 1] + p[3 * v + 2] * p[3 * s + 2];
            return std::acos(std::min(1.0, dot));  // R = 1
        };
        const Accuracy fmm = accuracy(m, cpc::MetricKind::Fmm, s, exact);
        const Accuracy graph = accuracy(m, cpc::MetricKind::Graph, s, exact);
        const Accuracy euclid = accuracy(m, cpc::MetricKind::Euclidean, s, exact);
        WARN(c.name << ": mean / max relative error: fmm " << 100 * fmm.mean << "% / " << 100 * fmm.max << "%, graph "
                    << 100 * graph.mean << "% / " << 100 * graph.max << "%, euclidean " << 100 * euclid.mean << "% / "
                    << 100 * euclid.max << "%");
        REQUIRE(fmm.count > 2000);
        CHECK(fmm.mean <= 0.005);
        CHECK(fmm.max <= 0.05);
        CHECK(graph.mean > 0.05);  // the seed's metric: the deficit this metric removes
        if (!c.sphere) CHECK(euclid.max < 1e-6);
    }
}

TEST_CASE("fmm is exact on flat grids of needle triangles with obtuse corners", "[geodesic][metric]") {
    // Cells 10 and 20 times wider than tall, jittered, random diagonals: triangles of aspect 10:1 to 20:1, many
    // obtuse, where a vertex the straight line reaches through its obtuse corner is nearer than both ends of the
    // edge it crosses.  The domain is flat and convex: exact distances are straight lines.  What is left: float
    // fan angles and distances (1e-6), and a vertex reached along an edge whose window the line misses by a hair
    // becomes the source of the lines beyond (1.2e-4 at one source here); the vertices left long behind obtuse
    // corners were 5e-4 to 1e-3.
    for (const double aspect : {10.0, 20.0}) {
        const cpc::MeshData m = cpc::make_grid(1.0, 1.0 / aspect, 41, 41, 0.3, true, 11);
        const double* p = m.positions.data();
        for (const double x : {0.3, 0.5, 0.7}) {
            const uint32_t s = nearest_vertex(m, x, 0.4 / aspect, 0);
            auto exact = [&](uint32_t v) {
                return std::hypot(p[3 * v] - p[3 * s], p[3 * v + 1] - p[3 * s + 1], p[3 * v + 2] - p[3 * s + 2]);
            };
            const Accuracy fmm = accuracy(m, cpc::MetricKind::Fmm, s, exact);
            INFO("aspect " << aspect << " source " << s << ": fmm mean " << fmm.mean << ", max " << fmm.max);
            REQUIRE(fmm.count > 500);
            CHECK(fmm.mean <= 1e-6);
            CHECK(fmm.max <= 2e-4);
        }
    }
}

TEST_CASE("an fmm front on a jittered mesh is round", "[geodesic][metric]") {
    const cpc::MeshData m = cpc::make_grid(1, 1, 200, 200, 0.3, true, 8);
    const uint32_t s = nearest_vertex(m, 0.5, 0.5, 0);
    const double* p = m.positions.data();
    const float radius = float(40 * m.report.mean_edge_length);
    auto roundness = [&](cpc::MetricKind metric) {
        std::vector<double> reach(72, 0.0);  // farthest reached vertex per 5-degree sector
        cpc::BoundedFront front(m, metric);
        front.run(s, radius, [&](uint32_t v, float) {
            const double dx = p[3 * v] - p[3 * s], dy = p[3 * v + 1] - p[3 * s + 1];
            const int sector = int((std::atan2(dy, dx) + M_PI) / (2 * M_PI) * 72) % 72;
            reach[sector] = std::max(reach[sector], std::hypot(dx, dy));
        });
        return *std::max_element(reach.begin(), reach.end()) / *std::min_element(reach.begin(), reach.end());
    };
    const double fmm = roundness(cpc::MetricKind::Fmm), graph = roundness(cpc::MetricKind::Graph);
    WARN("largest / smallest reached radius over directions: fmm " << fmm << ", graph " << graph);
    CHECK(fmm <= 1.05);
    CHECK(graph > fmm);
}

TEST_CASE("on a real scan with a boundary, fmm lies between the straight line and the graph", "[geodesic][metric][shared]") {
    const std::string path = cpc_test::shared_mesh("camelhead.obj");
    if (path.empty()) {
        cpc_test::cannot_run("shared mesh camelhead.obj not found");
        return;
    }
    const cpc::MeshData m = cpc::load_mesh_file(path);
    const double* p = m.positions.data();
    const float radius = float(0.3 * m.report.bbox_diagonal);
    for (uint32_t s : {0u, 1234u, 5555u, 11000u}) {
        std::vector<float> graph(m.vertex_count(), INFINITY), fmm(m.vertex_count(), INFINITY);
        cpc::BoundedFront(m, cpc::MetricKind::Graph).run(s, radius, [&](uint32_t v, float d) { graph[v] = d; });
        size_t reached = 0;
        cpc::BoundedFront(m, cpc::MetricKind::Fmm).run(s, radius, [&](uint32_t v, float d) {
            fmm[v] = d;
            ++reached;
            const double chord = std::hypot(p[3 * v] - p[3 * s], p[3 * v + 1] - p[3 * s + 1], p[3 * v + 2] - p[3 * s + 2]);
            REQUIRE(d >= chord * (1 - 1e-6));  // no path is shorter than the straight line
        });
        REQUIRE(reached > 100);
        for (size_t v = 0; v < m.vertex_count(); ++v)
            if (std::isfinite(graph[v])) REQUIRE(fmm[v] <= graph[v] * (1 + 1e-6));  // nor longer than edges
    }
}

// ---- the metrics against exact polyhedral geodesics on the shared scans ------

#include <filesystem>
#include <fstream>
#include <sstream>

#include "util/percentile.hpp"

namespace {

// Exact distances from ../shared/geodesics (its README): per source, vertex -> distance, and the
// mean edge length the file's bands are measured in.
struct ExactFile {
    double h = 0;
    std::map<uint32_t, std::map<uint32_t, double>> from;
};

ExactFile read_exact(const std::string& path) {
    std::ifstream in(path);
    ExactFile f;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        if (line[0] == '#') {
            const auto at = line.find("h = ");
            if (at != std::string::npos) f.h = std::stod(line.substr(at + 4));
            continue;
        }
        std::istringstream s(line);
        uint32_t source = 0, v = 0;
        double d = 0;
        if (s >> source >> v >> d) f.from[source][v] = d;
    }
    return f;
}

struct Errors {
    std::vector<double> rel;          // |relative error| of each vertex 3 to 30 edges out
    size_t below_chord = 0, above_graph = 0;
    double lo = 0, hi = 0;            // the most short and the most long (signed relative error)
    double band_signed[4] = {0, 0, 0, 0};  // mean signed relative error at 3-6, 6-10, 10-20, 20-30 edges
    size_t band_count[4] = {0, 0, 0, 0};
    double mean() const {
        double s = 0;
        for (double r : rel) s += r;
        return rel.empty() ? 0 : s / double(rel.size());
    }
    double percentile(double p) const {
        std::vector<double> sorted(rel);
        std::sort(sorted.begin(), sorted.end());
        return cpc::percentile_of(sorted, p);
    }
};

Errors errors_against(const cpc::MeshData& m, cpc::MetricKind metric, const ExactFile& exact) {
    Errors e;
    const double h = exact.h;
    const double* p = m.positions.data();
    for (const auto& from : exact.from) {
        const auto s = from.first;
        const auto& known = from.second; // named, not bound: lambdas capture it
        std::vector<float> graph(m.vertex_count(), INFINITY);
        cpc::BoundedFront(m, cpc::MetricKind::Graph).run(s, float(40 * h), [&](uint32_t v, float d) { graph[v] = d; });
        cpc::BoundedFront(m, metric).run(s, float(40 * h), [&](uint32_t v, float d) {
            const auto it = known.find(v);
            if (it == known.end() || it->second < 3 * h || it->second > 30 * h) return;
            const double x = it->second, rel = (d - x) / x;
            const double chord = std::hypot(p[3 * v] - p[3 * s], p[3 * v + 1] - p[3 * s + 1], p[3 * v + 2] - p[3 * s + 2]);
            e.below_chord += d < chord * (1 - 1e-6);
            e.above_graph += d > graph[v] * (1 + 1e-6);
            e.rel.push_back(std::fabs(rel));
            e.lo = std::min(e.lo, rel), e.hi = std::max(e.hi, rel);
            const int band = x < 6 * h ? 0 : x < 10 * h ? 1 : x < 20 * h ? 2 : 3;
            e.band_signed[band] += rel, ++e.band_count[band];
        });
    }
    return e;
}

// Every metric against exact distances on one mesh: fmm within the bounds of the default metric and
// never more than 0.25% short (its paths are surface paths but for the saddles' slacks, 0.03% each),
// nothing below the straight line, fmm never above the graph, the graph above exact.
void check_against_exact(const std::string& name, const std::string& mesh_path, const std::string& exact_path) {
    const ExactFile exact = read_exact(exact_path);
    if (exact.from.empty()) {
        cpc_test::cannot_run("exact geodesics of " + name + " not found");
        return;
    }
    const cpc::MeshData m = cpc::load_mesh_file(mesh_path);
    for (auto kind : {cpc::MetricKind::Graph, cpc::MetricKind::Euclidean}) {
        const Errors o = errors_against(m, kind, exact);
        WARN(name << ": " << cpc::metric_name(kind) << " against exact: mean |error| " << 100 * o.mean() << "%, p99 "
                  << 100 * o.percentile(99) << "%, max " << 100 * o.percentile(100) << "%");
        REQUIRE(o.rel.size() > 100);
        CHECK(o.below_chord == 0);
        if (kind == cpc::MetricKind::Graph) CHECK(o.band_signed[0] > 0);  // paths along edges: long
    }
    const Errors e = errors_against(m, cpc::MetricKind::Fmm, exact);
    std::ostringstream bands;
    for (int b = 0; b < 4; ++b) bands << " " << 100 * e.band_signed[b] / double(std::max<size_t>(1, e.band_count[b])) << "%";
    WARN(name << ": fmm against exact, " << e.rel.size() << " vertices 3 to 30 edges out: mean |error| " << 100 * e.mean()
              << "%, p99 " << 100 * e.percentile(99) << "%, max " << 100 * e.percentile(100)
              << "% (signed " << 100 * e.lo << "% to " << 100 * e.hi
              << "%); mean signed error at 3-6 / 6-10 / 10-20 / 20-30 edges:" << bands.str());
    REQUIRE(e.rel.size() > 100);
    CHECK(e.mean() <= 0.003);
    CHECK(e.percentile(99) <= 0.02);
    CHECK(e.percentile(100) <= 0.05);
    CHECK(e.lo >= -0.0025);
    CHECK(e.below_chord == 0);
    CHECK(e.above_graph == 0);
}

}  // namespace

TEST_CASE("fmm matches exact polyhedral geodesics on the shared scans", "[geodesic][metric][shared]") {
    for (const std::string name : {"bunny", "spot", "camelhead"}) {
        const std::string path = cpc_test::shared_mesh(name + ".obj");
        if (path.empty()) {
            cpc_test::cannot_run("shared mesh " + name + ".obj not found");
            return;
        }
        const auto geodesics = std::filesystem::path(path).parent_path().parent_path() / "geodesics";
        check_against_exact(name, path, (geodesics / (name + "-exact.txt")).string());
    }
}

// Exact references made by tools/exact_geodesics.py; the saddle is negatively curved at every vertex, the
// noisy sphere's vertices are sharp cones and saddles, the jittered torus has saddles of varied excess side
// by side, where lines pass saddles on the side their windows do not hold.
TEST_CASE("fmm matches exact polyhedral geodesics on a coarse torus, a low icosphere, a saddle, a bumpy sphere, a "
          "noisy sphere and a jittered coarse torus",
          "[geodesic][metric]") {
    const std::filesystem::path data = std::filesystem::path(CPC_SOURCE_DIR) / "tests" / "data" / "geodesics";
    for (const std::string name : {"torus", "icosphere", "saddle", "bumpy-sphere", "noisy-sphere", "jittered-torus"})
        check_against_exact(name, (data / (name + ".obj")).string(), (data / (name + "-exact.txt")).string());
}
