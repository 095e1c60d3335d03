// SPDX-License-Identifier: Apache-2.0
// Curvature-adapted density: the Gaussian curvature from angle defects, the
// ball-area factor against the constant-curvature closed forms, the thinned
// process (counts and scales within their Poisson errors of the prediction),
// and the texture on a small sphere against the plane theory.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "cpc.h"
#include "engine/multipliers.hpp"
#include "mesh/differential.hpp"
#include "mesh/generators.hpp"
#include "mesh/maps.hpp"
#include "util/kernel_code.hpp"
#include "support.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;

// The factor from the closed forms of a spherical cap and a hyperbolic disk, clamped as documented.
double closed_form_factor(double K, double r) {
    // 2 (1 - cos t) / t^2 = (sin(t/2) / (t/2))^2, the second free of cancellation at small t.
    double ratio = 1.0;
    const double h = std::sqrt(std::fabs(K)) * r / 2;
    if (K > 0) ratio = h >= kPi / 2 ? 1.0 / (h * h) : std::pow(std::sin(h) / h, 2);
    if (K < 0) ratio = std::pow(std::sinh(h) / h, 2);
    return std::clamp(1.0 / ratio, 0.25, 4.0);
}

// int_a^b factor r^-3 dr by the midpoint rule in ln r.
double weighted_integral(double K, double a, double b) {
    const int steps = 2000;
    double sum = 0;
    for (int i = 0; i < steps; ++i) {
        const double r = a * std::pow(b / a, (i + 0.5) / steps);
        sum += closed_form_factor(K, r) / (r * r);
    }
    return sum * std::log(b / a) / steps;
}

std::shared_ptr<cpc::CurvatureDensity> curvature_of(const cpc::MeshData& mesh) {
    auto k = std::make_shared<cpc::CurvatureDensity>();
    k->vertex = cpc::gaussian_curvature(mesh);
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        const uint32_t* c = &mesh.triangles[3 * t];
        k->triangle.push_back((k->vertex[c[0]] + k->vertex[c[1]] + k->vertex[c[2]]) / 3.0);
    }
    return k;
}

}  // namespace

TEST_CASE("gaussian curvature: 1/R^2 on a sphere, the torus's closed form, 0 on a flat grid", "[curvature][mesh]") {
    const cpc::MeshData sphere = cpc::make_icosphere(2.0, 5);
    const std::vector<double> ks = cpc::gaussian_curvature(sphere);
    double mean = 0;
    for (double k : ks) mean += k;
    CHECK(mean / double(ks.size()) == Approx(0.25).epsilon(0.01));
    for (double k : ks) REQUIRE(k == Approx(0.25).epsilon(0.05));
    // Torus R = 1, r = 0.4: K = cos v / (r (R + r cos v)), positive outside, negative inside.
    const cpc::MeshData torus = cpc::make_torus(1.0, 0.4, 320, 160);
    const std::vector<double> kt = cpc::gaussian_curvature(torus);
    for (std::size_t v = 0; v < torus.vertex_count(); v += 37) {
        const double cos_v = (std::hypot(torus.positions[3 * v], torus.positions[3 * v + 1]) - 1.0) / 0.4;
        REQUIRE(kt[v] == Approx(cos_v / (0.4 * (1.0 + 0.4 * cos_v))).margin(0.03));
    }
    // Flat: interior angles sum to 2 pi; the boundary is not the surface's curvature.
    const cpc::MeshData grid = cpc::make_grid(1.0, 1.0, 40, 40, 0.3, true, 5);
    for (double k : cpc::gaussian_curvature(grid)) REQUIRE(std::fabs(k) < 1e-9);
}

TEST_CASE("curvature density: the factor is the plane's ball area over the curved one's, clamped to [1/4, 4]",
          "[curvature]") {
    for (double K : {-30.0, -4.0, -1.0, -1e-3, 1e-3, 0.5, 1.0, 3.0, 9.0, 40.0})
        for (double r : {0.05, 0.3, 0.9, 1.7, 3.0}) {
            INFO("K = " << K << ", r = " << r);
            REQUIRE(cpc::kc::cpc_curvature_density_factor(K * r * r) == Approx(closed_form_factor(K, r)).epsilon(1e-12));
        }
    CHECK(cpc::kc::cpc_curvature_density_factor(0.0) == 1.0);
    CHECK(cpc::kc::cpc_curvature_density_factor(1e-6) == Approx(1.0 + 1e-6 / 12).epsilon(1e-14));
    CHECK(cpc::kc::cpc_curvature_density_factor(16.0 + 1e-9) == 4.0);  // r past 4 / sqrt(K): clamped
    CHECK(cpc::kc::cpc_curvature_density_factor(-400.0) == 0.25);
    // Continuous where the ball becomes the whole sphere, r = pi / sqrt(K).
    CHECK(cpc::kc::cpc_ball_area_ratio(kPi * kPi * (1 - 1e-12)) == Approx(4 / (kPi * kPi)).epsilon(1e-10));
    // The bound over [l, L] is the larger end (the factor is monotone in r), and the mean lies within.
    CHECK(cpc::Cascade::curvature_bound(1.0, 0.5, 3.0) == cpc::kc::cpc_curvature_density_factor(9.0));
    CHECK(cpc::Cascade::curvature_bound(-1.0, 0.5, 3.0) == cpc::kc::cpc_curvature_density_factor(-0.25));
    // Smooth factors integrate to 1e-6; the clamp's kink (K = 5 reaches it at r = 1.79) costs more.
    for (double K : {-2.0, 1.0, 5.0})
        CHECK(cpc::Cascade::curvature_mean(K, 0.5, 3.0) ==
              Approx(weighted_integral(K, 0.5, 3.0) / ((4.0 - 1.0 / 9) / 2)).epsilon(K < 4 ? 1e-6 : 1e-3));
}

TEST_CASE("curvature density: kept multipliers on a sphere, their number and scales as predicted", "[curvature][stats]") {
    // R = 1, scales 0.5 to 3: the largest balls hold 0.44 of pi r^2, so the density grows up to 2.3 times.
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 3);
    const double l = 0.5, L = 3.0, c = 50.0, split = 1.5;
    for (bool surface : {true, false}) {
        INFO((surface ? "surface" : "vertex") << " centres");
        cpc::Cascade cascade;
        cascade.l = l;
        cascade.L = L;
        cascade.c = c;
        cascade.surface_centres = surface;
        cascade.curvature = curvature_of(mesh);
        cascade.validate();
        // The prediction item by item from the closed forms at each item's curvature estimate.
        const std::size_t items = cpc::multiplier_items(mesh, cascade);
        double expected = 0, expected_large = 0, plain = 0;
        for (uint32_t k = 0; k < items; ++k) {
            const double area = surface ? mesh.triangle_areas[k] : mesh.vertex_areas[k];
            const double K = surface ? cascade.curvature->triangle[k] : cascade.curvature->vertex[k];
            expected += c * area * weighted_integral(K, l, L);
            expected_large += c * area * weighted_integral(K, split, L);
            plain += c * area * (1 / (l * l) - 1 / (L * L)) / 2;
        }
        double kept = 0, large = 0;
        const int seeds = 40;
        for (uint64_t seed = 1; seed <= seeds; ++seed) {
            cascade.seed = seed;
            for (uint32_t k = 0; k < items; ++k)
                kept += cpc::visit_multipliers(mesh, cascade, k, [&](const cpc::kc::cpc_seeds&, const cpc::Multiplier& m) {
                    large += m.radius > split;
                });
        }
        expected *= seeds, expected_large *= seeds, plain *= seeds;
        CHECK(expected / plain > 1.08);  // the effect is far beyond the errors below
        CHECK(std::fabs(kept - expected) < 4 * std::sqrt(expected));
        CHECK(std::fabs(large - expected_large) < 4 * std::sqrt(expected_large));
        // The large scales gain the most: 0.086 of the plain process, 0.115 here.
        CHECK(expected_large / expected > 1.3 * (1 / (split * split) - 1 / (L * L)) / (1 / (l * l) - 1 / (L * L)));
    }
}

TEST_CASE("curvature density: on a small sphere coverage and ln Q match the plane theory, and fall short without",
          "[curvature][stats]") {
    // Unit sphere, l = 0.5, L = 3 (the seed's open point at its sharpest: balls wrap around the
    // sphere).  Per realisation: vertex updates per vertex (the coverage, pi c ln(L/l) on a plane),
    // the mean of ln Q and of (ln Q)^2 over the vertices; standard errors across seeds.
    cpc_context ctx = cpc_test::reference_context(1);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 3, &mesh) == CPC_SUCCESS);
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    const std::size_t n = info.vertex_count;
    const double l = 0.5, L = 3.0, sigma = 0.5;
    const double lambda = kPi * std::log(L / l), mean_log_w = -sigma * sigma / 2;
    const double mean_log_w2 = sigma * sigma + std::pow(sigma, 4) / 4;
    const double theory[3] = {lambda, lambda * mean_log_w, lambda * mean_log_w2 + std::pow(lambda * mean_log_w, 2)};
    // Without the correction the coverage falls short by the mean of 1 - ratio over ln r.
    double shortfall = 0;
    for (int i = 0; i < 2000; ++i) {
        const double r = l * std::pow(L / l, (i + 0.5) / 2000);
        shortfall += (1 - 2 * (1 - std::cos(r)) / (r * r)) / 2000;
    }
    const int seeds = 1000;
    double estimate[2][3], se[2][3];
    for (int adapted = 0; adapted < 2; ++adapted) {
        double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
        for (int s = 1; s <= seeds; ++s) {
            cpc_params p;
            cpc_params_init(&p);
            p.l = l, p.l_unit = CPC_UNIT_ABSOLUTE, p.L = L, p.L_unit = CPC_UNIT_ABSOLUTE;
            p.sigma = sigma;
            p.seed = uint64_t(s);
            p.curvature_density = adapted;
            cpc_field f = nullptr;
            REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &f) == CPC_SUCCESS);
            cpc_field_report rep;
            cpc_field_report_init(&rep);
            REQUIRE(cpc_field_get_report(f, &rep) == CPC_SUCCESS);
            std::vector<double> q(n);
            REQUIRE(cpc_field_get(f, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, q.data(), n) == CPC_SUCCESS);
            cpc_field_destroy(&f);
            double x[3] = {double(rep.vertex_updates) / double(n), 0, 0};
            for (double v : q) x[1] += v / double(n), x[2] += v * v / double(n);
            for (int k = 0; k < 3; ++k) sum[k] += x[k], sum2[k] += x[k] * x[k];
        }
        for (int k = 0; k < 3; ++k) {
            estimate[adapted][k] = sum[k] / seeds;
            se[adapted][k] = std::sqrt((sum2[k] / seeds - estimate[adapted][k] * estimate[adapted][k]) / (seeds - 1));
        }
    }
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    const char* names[3] = {"coverage", "E[ln Q]", "E[(ln Q)^2]"};
    for (int k = 0; k < 3; ++k) {
        INFO(names[k] << ": plain " << estimate[0][k] << " +- " << se[0][k] << ", adapted " << estimate[1][k] << " +- "
                      << se[1][k] << ", theory " << theory[k]);
        CHECK(std::fabs(estimate[1][k] - theory[k]) < 4 * se[1][k]);
        CHECK(std::fabs(estimate[1][k] - theory[k]) < std::fabs(estimate[0][k] - theory[k]));
    }
    INFO("shortfall " << shortfall);
    CHECK(std::fabs(estimate[0][0] - theory[0] * (1 - shortfall)) < 4 * se[0][0]);
    CHECK(theory[0] - estimate[0][0] > 8 * se[0][0]);
}

TEST_CASE("curvature density: on a flat grid it changes nothing; bad values are refused", "[curvature]") {
    cpc_context ctx = cpc_test::reference_context();
    cpc_mesh grid = nullptr;
    REQUIRE(cpc_mesh_create_grid(ctx, 1.0, 1.0, 60, 60, 0.3, 1, 4, &grid) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.seed = 9;
    std::vector<double> plain(61 * 61), adapted(61 * 61);
    cpc_field f = nullptr;
    REQUIRE(cpc_field_synthesize(ctx, grid, &p, &f) == CPC_SUCCESS);
    REQUIRE(cpc_field_get(f, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, plain.data(), plain.size()) == CPC_SUCCESS);
    cpc_field_destroy(&f);
    p.curvature_density = 1;
    REQUIRE(cpc_field_synthesize(ctx, grid, &p, &f) == CPC_SUCCESS);
    REQUIRE(cpc_field_get(f, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, adapted.data(), adapted.size()) == CPC_SUCCESS);
    cpc_field_destroy(&f);
    CHECK(plain == adapted);
    for (int32_t bad : {-1, 2, 1000}) {
        p.curvature_density = bad;
        CHECK(cpc_field_synthesize(ctx, grid, &p, &f) == CPC_ERROR_INVALID_PARAMETER);
        CHECK_THAT(cpc_last_error(), Catch::Contains("curvature_density"));
    }
    cpc_mesh_destroy(&grid);
    cpc_context_destroy(&ctx);
}
