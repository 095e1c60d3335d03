// SPDX-License-Identifier: Apache-2.0
// Parameters that vary over the surface: the multiplier process follows the
// maps (counts per region within their Poisson errors), the texture follows
// the local parameters (exact expectations for the graph metric, as in
// test_statistics.cpp), K is the local one, and bad maps are refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "engine/engine.hpp"
#include "geodesic/bounded_dijkstra.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/differential.hpp"
#include "mesh/generators.hpp"
#include "mesh/loader.hpp"
#include "mesh/maps.hpp"
#include "support.hpp"
#include "white_box.hpp"

using cpc_test::code_of;

namespace {

// Factors a (x < 0.5) and b (x >= 0.5) per vertex, and the triangles' means.
std::shared_ptr<cpc::ParameterMaps> halves(const cpc::MeshData& m, double a, double b, std::vector<double> cpc::ParameterMaps::*vertex,
                                           std::vector<double> cpc::ParameterMaps::*triangle) {
    auto maps = std::make_shared<cpc::ParameterMaps>();
    std::vector<double>& f = (*maps).*vertex;
    f.resize(m.vertex_count());
    for (std::size_t v = 0; v < f.size(); ++v) f[v] = m.positions[3 * v] < 0.5 ? a : b;
    std::vector<double>& g = (*maps).*triangle;
    g.resize(m.triangles.size() / 3);
    for (std::size_t t = 0; t < g.size(); ++t)
        g[t] = (f[m.triangles[3 * t]] + f[m.triangles[3 * t + 1]] + f[m.triangles[3 * t + 2]]) / 3.0;
    return maps;
}

}  // namespace

TEST_CASE("maps: multiplier counts follow the local density, region by region", "[maps]") {
    const cpc::MeshData mesh = cpc::make_grid(1.0, 1.0, 100, 100, 0.2, true, 3);
    for (bool surface : {false, true}) {
        INFO((surface ? "surface" : "vertex") << " centres");
        for (int which = 0; which < 2; ++which) {  // a c map, then an l map
            cpc::Cascade c;
            c.l = 0.02;
            c.L = 0.2;
            c.surface_centres = surface;
            c.maps = which == 0 ? halves(mesh, 1.0, 3.0, &cpc::ParameterMaps::c, &cpc::ParameterMaps::c_tri)
                                : halves(mesh, 1.0, 0.5, &cpc::ParameterMaps::l, &cpc::ParameterMaps::l_tri);
            c.validate();
            double observed[2] = {0, 0}, expected[2] = {0, 0};
            for (uint64_t seed = 1; seed <= 20; ++seed) {
                c.seed = seed;
                if (surface) {
                    for (uint32_t t = 0; t < mesh.triangles.size() / 3; ++t) {
                        const int side = c.maps->c_tri.empty() ? (c.maps->l_tri[t] == 1.0 ? 0 : c.maps->l_tri[t] == 0.5 ? 1 : -1)
                                                               : (c.maps->c_tri[t] == 1.0 ? 0 : c.maps->c_tri[t] == 3.0 ? 1 : -1);
                        if (side < 0) continue;  // triangles across the divide
                        observed[side] += c.count_in_triangle(t, mesh.triangle_areas[t]);
                        expected[side] += c.in_triangle(t).density() * mesh.triangle_areas[t];
                    }
                } else {
                    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
                        const int side = mesh.positions[3 * v] < 0.5 ? 0 : 1;
                        observed[side] += c.count_at(v, mesh.vertex_areas[v]);
                        expected[side] += c.at_vertex(v).density() * mesh.vertex_areas[v];
                    }
                }
            }
            for (int side : {0, 1}) {
                INFO("side " << side << ": " << observed[side] << " observed, " << expected[side] << " expected");
                CHECK(std::abs(observed[side] - expected[side]) < 4 * std::sqrt(expected[side]));  // Poisson
            }
            // The ratio the map asks for: 3 for c; (0.5^-2 l^-2 - L^-2) / (l^-2 - L^-2) for l.
            const double want = which == 0 ? 3.0 : (1 / (0.01 * 0.01) - 1 / 0.04) / (1 / (0.02 * 0.02) - 1 / 0.04);
            CHECK(expected[1] / expected[0] == Approx(want).epsilon(0.05));
            CHECK(observed[1] / observed[0] == Approx(want).epsilon(0.1));
        }
    }
}

TEST_CASE("maps: E[ln Q] follows the local c and sigma exactly (graph metric)", "[maps][stats]") {
    const uint32_t cells = 120;
    const cpc::MeshData mesh = cpc::make_grid(1.0, 1.0, cells, cells, 0.25, true, 77);
    cpc::Cascade c;
    c.l = 2.0 / cells;
    c.L = 0.08;
    c.metric = int(cpc::MetricKind::Graph);
    auto maps = halves(mesh, 1.0, 2.5, &cpc::ParameterMaps::c, &cpc::ParameterMaps::c_tri);
    maps->law.resize(mesh.vertex_count());
    for (std::size_t v = 0; v < maps->law.size(); ++v) maps->law[v] = 1.0 + mesh.positions[3 * v + 1];  // sigma grows with y
    c.maps = maps;
    c.validate();
    // E[ln Q(m)] = sum_k c_k A_k (max(l, d_km)^-2 - L^-2) / 2 E[ln W_k], W_k with sigma_k.
    std::vector<uint32_t> window[2];
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const double x = mesh.positions[3 * v], y = mesh.positions[3 * v + 1];
        if (y < c.L || y > 1 - c.L) continue;
        if (x > c.L && x < 0.5 - c.L) window[0].push_back(v);
        if (x > 0.5 + c.L && x < 1 - c.L) window[1].push_back(v);
    }
    cpc::BoundedDijkstra solver(
        {mesh.row_offsets.data(), mesh.neighbours.data(), mesh.edge_lengths.data(), mesh.vertex_count()});
    double expect[2] = {0, 0};
    for (int side : {0, 1}) {
        for (uint32_t m : window[side])
            solver.run(m, float(c.L), [&](uint32_t k, float d) {
                const cpc::LocalParameters p = c.at_vertex(k);
                const double r = std::max(p.l, double(d));
                expect[side] += p.c * mesh.vertex_areas[k] * (1.0 / (r * r) - 1.0 / (p.L * p.L)) / 2.0 * p.law.mean_log();
            });
        expect[side] /= double(window[side].size());
    }
    const auto engine = cpc::make_reference_engine(0);
    std::vector<double> means[2];
    for (uint64_t seed = 1; seed <= 40; ++seed) {
        c.seed = seed;
        const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
        for (int side : {0, 1}) {
            double a = 0;
            for (uint32_t m : window[side]) a += f.log_q[m];
            means[side].push_back(a / double(window[side].size()));
        }
    }
    for (int side : {0, 1}) {
        double mean = 0, var = 0;
        for (double x : means[side]) mean += x;
        mean /= double(means[side].size());
        for (double x : means[side]) var += (x - mean) * (x - mean);
        const double se = std::sqrt(var / double(means[side].size() - 1) / double(means[side].size()));
        INFO("side " << side << ": E[ln Q] " << mean << " +- " << se << ", expected " << expect[side]);
        CHECK(std::abs(mean - expect[side]) < 4 * se);
        CHECK(se < 0.05 * std::abs(expect[side]));
    }
    // The right half has 2.5 times the intensity.
    CHECK(expect[1] / expect[0] > 2.0);
}

TEST_CASE("maps: K is the local one, vertex by vertex", "[maps]") {
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 2);
    cpc::Cascade c;
    c.l = 0.05;
    c.L = 0.5;
    c.pattern = cpc::PatternKind::Smooth;
    auto maps = std::make_shared<cpc::ParameterMaps>();
    const std::size_t n = mesh.vertex_count();
    for (std::size_t v = 0; v < n; ++v) {
        const double z = mesh.positions[3 * v + 2];
        maps->c.push_back(1.5 + z);
        maps->law.push_back(1.2 - 0.5 * z);
        maps->l.push_back(1.0 + 0.3 * z);
        maps->L.push_back(1.1);
    }
    c.maps = maps;
    c.validate();
    const std::vector<double> K = c.normalisations(n);
    for (std::size_t v = 0; v < n; v += 7) {
        cpc::Cascade uniform = c;
        uniform.maps = nullptr;
        const cpc::LocalParameters p = c.at_vertex(uint32_t(v));
        uniform.c = p.c, uniform.l = p.l, uniform.L = p.L, uniform.law = p.law;
        REQUIRE(K[v] == Approx(uniform.normalisation()).epsilon(1e-5));
    }
}

TEST_CASE("maps: bad factors and impossible local parameters are refused by vertex", "[maps]") {
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 1);
    cpc::Cascade c;
    c.l = 0.1;
    c.L = 0.5;
    auto maps = std::make_shared<cpc::ParameterMaps>();
    maps->c.assign(mesh.vertex_count(), 1.0);
    maps->c[5] = -1.0;
    c.maps = maps;
    CHECK(code_of([&] { c.validate(); }) == CPC_ERROR_INVALID_PARAMETER);
    maps->c[5] = 1.0;
    maps->l.assign(mesh.vertex_count(), 1.0);
    maps->l[7] = 6.0;  // l = 0.6 > L there
    try {
        c.validate();
        FAIL("l >= L was accepted");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_INVALID_PARAMETER);
        CHECK_THAT(e.what(), Catch::Contains("vertex 7"));
    }
    maps->l.clear();
    maps->law.assign(mesh.vertex_count(), 1.0);
    c.law.kind = cpc::LawKind::Gamma;
    CHECK(code_of([&] { c.validate(); }) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("maps from the mesh: height, distance and the file's own scalars", "[maps][mesh]") {
    const cpc::MeshData sphere = cpc::make_icosphere(2.0, 2);
    cpc::MapSpec spec;
    spec.axis = 2;
    spec.low = 0.5;
    spec.high = 2.0;
    const std::vector<double> h = cpc::make_map(sphere, spec);
    for (std::size_t v = 0; v < h.size(); ++v)
        REQUIRE(h[v] == Approx(0.5 + 1.5 * (sphere.positions[3 * v + 2] + 2.0) / 4.0));
    spec.source = cpc::MapSource::Distance;
    spec.point = {0, 0, 2};
    const std::vector<double> d = cpc::make_map(sphere, spec);
    double lowest = 1e9;
    for (double x : d) lowest = std::min(lowest, x);
    CHECK(lowest == Approx(0.5));  // the point is a vertex of the sphere
    spec.axis = 5;
    spec.source = cpc::MapSource::Height;
    CHECK(code_of([&] { cpc::make_map(sphere, spec); }) == CPC_ERROR_INVALID_PARAMETER);

    const std::string dir = cpc_test::temp_dir("maps");
    cpc_test::write_text(dir + "/q.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "property float quality\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0 10\n1 0 0 20\n0 1 0 30\n3 0 1 2\n");
    const cpc::MeshData q = cpc::load_mesh_file(dir + "/q.ply");
    spec.source = cpc::MapSource::Property;
    spec.property = "quality";
    spec.low = 1, spec.high = 3;
    CHECK(cpc::make_map(q, spec) == std::vector<double>{1.0, 2.0, 3.0});
    spec.property = "confidence";
    try {
        cpc::make_map(q, spec);
        FAIL("an unknown property was accepted");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_INVALID_PARAMETER);
        CHECK_THAT(e.what(), Catch::Contains("quality"));  // names what the mesh has
    }
}

TEST_CASE("mean curvature: 1/R on a sphere, the torus's outer and inner equators", "[maps][mesh]") {
    const cpc::MeshData sphere = cpc::make_icosphere(2.0, 5);
    const std::vector<double> hs = cpc::mean_curvature(sphere);
    double mean = 0;
    for (double h : hs) mean += h;
    mean /= double(hs.size());
    CHECK(mean == Approx(0.5).epsilon(0.01));
    for (double h : hs) REQUIRE(h == Approx(0.5).epsilon(0.05));
    // Torus R = 1, r = 0.4: H = (R + 2 r cos v) / (2 r (R + r cos v)).
    const cpc::MeshData torus = cpc::make_torus(1.0, 0.4, 320, 160);
    const std::vector<double> ht = cpc::mean_curvature(torus);
    for (std::size_t vtx = 0; vtx < torus.vertex_count(); vtx += 37) {
        const double cos_v = (std::hypot(torus.positions[3 * vtx], torus.positions[3 * vtx + 1]) - 1.0) / 0.4;
        const double expected = (1.0 + 0.8 * cos_v) / (0.8 * (1.0 + 0.4 * cos_v));
        REQUIRE(ht[vtx] == Approx(expected).margin(0.03));
    }
    // As a map source: high on the outer equator, low on the inner one.
    cpc::MapSpec spec;
    spec.source = cpc::MapSource::Curvature;
    spec.low = 1;
    spec.high = 2;
    const std::vector<double> map = cpc::make_map(torus, spec);
    for (std::size_t vtx = 0; vtx < torus.vertex_count(); ++vtx) {
        const double rho = std::hypot(torus.positions[3 * vtx], torus.positions[3 * vtx + 1]);
        if (rho > 1.39) REQUIRE(map[vtx] > 1.95);
        if (rho < 0.61) REQUIRE(map[vtx] < 1.05);
    }
}
