// SPDX-License-Identifier: Apache-2.0
// Oriented patterns: a single multiplier's footprint is the ellipse asked for
// (axes, angle and area on a flat grid; area and extent measured in the
// surface on a sphere), anisotropy 1 is the round texture bit for bit, the
// texture is the same on any thread count, cancelling stops it, and bad
// orientations are refused.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#include "cpc.h"
#include "engine/engine.hpp"
#include "engine/orientation.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/differential.hpp"
#include "mesh/generators.hpp"
#include "support.hpp"
#include "white_box.hpp"

using cpc_test::code_of;

namespace {

const double kPi = 3.14159265358979323846;

// The vertex nearest to (x, y, z).
uint32_t nearest_vertex(const cpc::MeshData& m, double x, double y, double z) {
    uint32_t best = 0;
    double best_d = 1e300;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        const double dx = m.positions[3 * v] - x, dy = m.positions[3 * v + 1] - y, dz = m.positions[3 * v + 2] - z;
        const double d = dx * dx + dy * dy + dz * dz;
        if (d < best_d) best_d = d, best = v;
    }
    return best;
}

cpc::Cascade fmm_cascade(cpc::PatternKind pattern = cpc::PatternKind::Disk) {
    cpc::Cascade c;
    c.metric = int(cpc::MetricKind::Fmm);
    c.pattern = pattern;
    return c;
}

// The vertices one disk-pattern multiplier of radius r and ln W = 1 reaches.
std::vector<uint32_t> footprint(const cpc::MeshData& m, const cpc::Orientation& o, const cpc::kc::cpc_seeds& seeds, float r) {
    cpc::OrientedFootprint fp(m, fmm_cascade(), o);
    std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[m.vertex_count()]());
    const std::size_t reached = fp.add(seeds, cpc::Multiplier{r, 1.0f / r, 1.0f}, sums.get());
    std::vector<uint32_t> in;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        if (sums[v].load() == 0) continue;
        CHECK(sums[v].load() == cpc::to_fixed_point(1.0f));  // the disk pattern: f = 1 inside
        in.push_back(v);
    }
    CHECK(in.size() == reached);
    return in;
}

// The area-weighted second moments of a flat region of the z = 0 plane:
// semi-axes (2 sqrt of the covariance's eigenvalues, exact for a uniform
// ellipse), the long axis's angle (radians, in (-pi/2, pi/2]) and the area.
struct Ellipse {
    double long_axis, short_axis, angle, area;
};

Ellipse fit_ellipse(const cpc::MeshData& m, const std::vector<uint32_t>& vertices) {
    double w = 0, mx = 0, my = 0;
    for (uint32_t v : vertices) {
        const double a = m.vertex_areas[v];
        w += a;
        mx += a * m.positions[3 * v];
        my += a * m.positions[3 * v + 1];
    }
    mx /= w;
    my /= w;
    double sxx = 0, syy = 0, sxy = 0;
    for (uint32_t v : vertices) {
        const double a = m.vertex_areas[v], dx = m.positions[3 * v] - mx, dy = m.positions[3 * v + 1] - my;
        sxx += a * dx * dx;
        syy += a * dy * dy;
        sxy += a * dx * dy;
    }
    sxx /= w;
    syy /= w;
    sxy /= w;
    const double mean = (sxx + syy) / 2, spread = std::sqrt((sxx - syy) * (sxx - syy) / 4 + sxy * sxy);
    return {2 * std::sqrt(mean + spread), 2 * std::sqrt(mean - spread), 0.5 * std::atan2(2 * sxy, sxx - syy), w};
}

double angle_error(double a, double b) {  // between two axes (modulo pi)
    double d = std::fmod(std::fabs(a - b), kPi);
    return std::min(d, kPi - d);
}

std::vector<double> constant_vectors(const cpc::MeshData& m, double x, double y, double z) {
    std::vector<double> v;
    for (std::size_t i = 0; i < m.vertex_count(); ++i) v.insert(v.end(), {x, y, z});
    return v;
}

cpc::Cascade small_cascade(const cpc::MeshData& m, cpc::PatternKind pattern, uint64_t seed, bool surface) {
    cpc::Cascade c;
    c.l = 2 * m.report.mean_edge_length;
    c.L = 0.2 * m.report.bbox_diagonal;
    c.pattern = pattern;
    c.metric = int(cpc::MetricKind::Fmm);
    c.surface_centres = surface;
    c.law.kind = cpc::LawKind::Gamma;
    c.law.gamma_k = 2.0;
    c.seed = seed;
    return c;
}

}  // namespace

TEST_CASE("orientation: directions are unit tangents along the field, with a fallback along the normal", "[orientation]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    const auto o = cpc::make_orientation(m, {}, {0, 0, 1}, 3.0);
    REQUIRE(o->directions.size() == 3 * m.vertex_count());
    REQUIRE(o->normals.size() == 3 * m.vertex_count());
    CHECK(o->anisotropy == 3.0);
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        const double* d = &o->directions[3 * v];
        const double* n = &o->normals[3 * v];
        const double* p = &m.positions[3 * v];
        CHECK(std::hypot(d[0], d[1], d[2]) == Approx(1.0).epsilon(1e-12));
        CHECK(std::fabs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) < 1e-12);
        CHECK(n[0] * p[0] + n[1] * p[1] + n[2] * p[2] > 0.99);  // outward, like the sphere's
        // Away from the poles the direction is the axis's tangent part, so mostly along z.
        if (std::fabs(p[2]) < 0.9) CHECK(std::fabs(d[2]) > 0.4);
    }
    // A field along the normal everywhere (a flat grid and its z axis) leaves the fallback tangents.
    const cpc::MeshData grid = cpc::make_grid(1.0, 1.0, 8, 8, 0.2, true, 5);
    const auto flat = cpc::make_orientation(grid, constant_vectors(grid, 0, 0, 2), {1, 0, 0}, 2.0);
    for (uint32_t v = 0; v < grid.vertex_count(); ++v) {
        const double* d = &flat->directions[3 * v];
        CHECK(std::hypot(d[0], d[1], d[2]) == Approx(1.0).epsilon(1e-12));
        CHECK(std::fabs(d[2]) < 1e-12);
    }
}

TEST_CASE("orientation: a multiplier's footprint on a flat grid is the ellipse asked for", "[orientation]") {
    const double anisotropy = 4.0, r = 0.06, angle = 30.0 * kPi / 180.0;
    for (bool jittered : {false, true}) {
        INFO((jittered ? "jittered" : "regular") << " grid");
        const cpc::MeshData m = cpc::make_grid(1.0, 1.0, 300, 300, jittered ? 0.3 : 0.0, jittered, 11);
        const auto o = cpc::make_orientation(m, {}, {std::cos(angle), std::sin(angle), 0.0}, anisotropy);
        cpc::kc::cpc_seeds seeds;
        cpc::kc::cpc_seeds_at_vertex(m.positions.data(), nearest_vertex(m, 0.5, 0.5, 0), &seeds);
        const Ellipse e = fit_ellipse(m, footprint(m, *o, seeds, float(r)));
        INFO("semi-axes " << e.long_axis << " and " << e.short_axis << ", angle " << e.angle * 180 / kPi
                          << " degrees, area " << e.area);
        CHECK(e.long_axis == Approx(r * std::sqrt(anisotropy)).epsilon(0.03));
        CHECK(e.short_axis == Approx(r / std::sqrt(anisotropy)).epsilon(0.03));
        CHECK(angle_error(e.angle, angle) < 1.0 * kPi / 180.0);
        CHECK(e.area == Approx(kPi * r * r).epsilon(0.03));  // the disk's area
    }
    SECTION("a centre inside a triangle") {
        const cpc::MeshData m = cpc::make_grid(1.0, 1.0, 300, 300, 0.3, true, 12);
        const auto o = cpc::make_orientation(m, constant_vectors(m, -std::sin(angle), std::cos(angle), 0.0), {1, 0, 0},
                                             anisotropy);
        const uint32_t mid = nearest_vertex(m, 0.5, 0.5, 0);
        const uint32_t* t = m.triangles.data();  // the first triangle around mid
        while (t[0] != mid && t[1] != mid && t[2] != mid) t += 3;
        cpc::kc::cpc_seeds seeds;
        cpc::kc::cpc_seeds_in_triangle(m.positions.data(), t[0], t[1], t[2], 0.3, 0.3, &seeds);
        const Ellipse e = fit_ellipse(m, footprint(m, *o, seeds, float(r)));
        INFO("semi-axes " << e.long_axis << " and " << e.short_axis << ", angle " << e.angle * 180 / kPi);
        CHECK(e.long_axis == Approx(r * std::sqrt(anisotropy)).epsilon(0.03));
        CHECK(e.short_axis == Approx(r / std::sqrt(anisotropy)).epsilon(0.03));
        CHECK(angle_error(e.angle, angle + kPi / 2) < 1.0 * kPi / 180.0);
    }
}

TEST_CASE("orientation: on a sphere the footprint is measured in the surface", "[orientation]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 6);
    const double anisotropy = 2.0, r = 0.15;
    const auto o = cpc::make_orientation(m, {}, {0, 0, 1}, anisotropy);
    const uint32_t c = nearest_vertex(m, 1, 0, 0);
    const double* pc = &m.positions[3 * c];
    cpc::kc::cpc_seeds seeds;
    cpc::kc::cpc_seeds_at_vertex(m.positions.data(), c, &seeds);

    // The tangent coordinates' length is the great-circle distance.
    cpc::OrientedFootprint fp(m, fmm_cascade(), *o);
    double worst = 0;
    for (const cpc::TangentPoint& pt : fp.map(seeds, float(r * std::sqrt(anisotropy)))) {
        const double* p = &m.positions[3 * pt.vertex];
        const double arc = std::acos(std::min(1.0, p[0] * pc[0] + p[1] * pc[1] + p[2] * pc[2]));
        worst = std::max(worst, std::fabs(std::hypot(pt.along, pt.across) - arc));
    }
    INFO("worst |u| - geodesic distance: " << worst);
    CHECK(worst < 0.02 * r);

    // Area close to pi r^2, extent along and across the field as asked.
    const std::vector<uint32_t> in = footprint(m, *o, seeds, float(r));
    double area = 0, along = 0, across = 0;
    for (uint32_t v : in) {
        const double* p = &m.positions[3 * v];
        area += m.vertex_areas[v];
        // The field is along z here: the arc along it is the latitude, across it the longitude.
        along = std::max(along, std::fabs(std::asin(p[2])));
        across = std::max(across, std::fabs(std::atan2(p[1], p[0])));
    }
    INFO("area " << area << ", extent along " << along << ", across " << across);
    CHECK(area == Approx(kPi * r * r).epsilon(0.04));
    CHECK(along == Approx(r * std::sqrt(anisotropy)).epsilon(0.05));
    CHECK(across == Approx(r / std::sqrt(anisotropy)).epsilon(0.08));  // a few edges only
}

TEST_CASE("orientation: anisotropy 1 is the round texture bit for bit", "[orientation]") {
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 64, 32);
    for (bool surface : {false, true}) {
        INFO((surface ? "surface" : "vertex") << " centres");
        const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 5, surface);
        const auto o = cpc::make_orientation(m, {}, {0, 0, 1}, 1.0);
        const cpc::FieldData oriented = cpc::synthesise_oriented(m, c, *o, 2, nullptr);
        const cpc::FieldData round = cpc::make_reference_engine(2)->synthesise(m, c, nullptr);
        CHECK(oriented.log_q == round.log_q);
        CHECK(oriented.multipliers == round.multipliers);
        CHECK(oriented.vertex_updates == round.vertex_updates);
    }
}

TEST_CASE("orientation: the texture is the same for any thread count, and differs from the round one", "[orientation]") {
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 64, 32);
    for (bool surface : {false, true}) {
        INFO((surface ? "surface" : "vertex") << " centres");
        const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Cone, 9, surface);
        const auto o = cpc::make_orientation(m, {}, {0, 0, 1}, 3.0);
        const cpc::FieldData one = cpc::synthesise_oriented(m, c, *o, 1, nullptr);
        const cpc::FieldData two = cpc::synthesise_oriented(m, c, *o, 2, nullptr);
        CHECK(one.log_q == two.log_q);
        CHECK(one.vertex_updates == two.vertex_updates);
        CHECK(cpc::synthesise_oriented(m, c, *o, 3, nullptr).log_q == one.log_q);
        const cpc::FieldData round = cpc::make_reference_engine(2)->synthesise(m, c, nullptr);
        CHECK(one.multipliers == round.multipliers);
        CHECK(one.log_q != round.log_q);
        // The same area, so about as many updates as the round texture's (few vertices per pattern at l).
        CHECK(double(one.vertex_updates) == Approx(double(round.vertex_updates)).epsilon(0.2));
    }
}

TEST_CASE("orientation: a cancel from progress stops the synthesis", "[orientation]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 4);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 1, true);
    const auto o = cpc::make_orientation(m, {}, {0, 0, 1}, 4.0);
    std::vector<double> seen;
    cpc::synthesise_oriented(m, c, *o, 2, [&](double f) {
        seen.push_back(f);
        return false;
    });
    REQUIRE(!seen.empty());
    CHECK(seen.back() == 1.0);
    int calls = 0;
    CHECK(code_of([&] { cpc::synthesise_oriented(m, c, *o, 2, [&](double) { return ++calls >= 2; }); }) ==
          CPC_ERROR_CANCELLED);
    CHECK(calls == 2);
}

TEST_CASE("orientation: bad anisotropies, vectors and sizes are refused", "[orientation]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 1);
    const std::vector<double> good = constant_vectors(m, 1, 0, 0);
    auto make = [&](const std::vector<double>& vectors, std::array<double, 3> axis, double a) {
        return code_of([&] { cpc::make_orientation(m, vectors, axis, a); });
    };
    CHECK(make({}, {1, 0, 0}, 2.0) == CPC_SUCCESS);
    CHECK(make(good, {1, 0, 0}, 1.0) == CPC_SUCCESS);
    CHECK(make({}, {1, 0, 0}, 0.5) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(make({}, {1, 0, 0}, NAN) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(make({}, {1, 0, 0}, INFINITY) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(make({}, {NAN, 0, 0}, 2.0) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(make(std::vector<double>(good.begin(), good.end() - 3), {1, 0, 0}, 2.0) == CPC_ERROR_INVALID_PARAMETER);
    std::vector<double> bad = good;
    bad[7] = NAN;
    CHECK(make(bad, {1, 0, 0}, 2.0) == CPC_ERROR_INVALID_PARAMETER);
    try {
        cpc::make_orientation(m, {}, {1, 0, 0}, 0.5);
    } catch (const cpc::Error& e) {
        CHECK(std::string(e.what()).find("anisotropy") != std::string::npos);
    }
    // A hand-made orientation of the wrong size is refused by the synthesis too.
    cpc::Orientation wrong;
    wrong.anisotropy = 2.0;
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 1, false);
    CHECK(code_of([&] { cpc::synthesise_oriented(m, c, wrong, 1, nullptr); }) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("orientation: the public API synthesises oriented textures and refuses bad parameters", "[orientation]") {
    cpc_context_options options;
    cpc_context_options_init(&options);
    options.engine = CPC_ENGINE_REFERENCE;
    options.threads = 2;
    cpc_context context = nullptr;
    REQUIRE(cpc_context_create(&options, &context) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_torus(context, 1.0, 0.4, 64, 32, &mesh) == CPC_SUCCESS);
    cpc_params params;
    cpc_params_init(&params);
    params.anisotropy = 4.0;
    params.orientation_axis[0] = 0;
    params.orientation_axis[2] = 1;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(context, mesh, &params, &field) == CPC_SUCCESS);
    size_t n = 0;
    REQUIRE(cpc_field_get_vertex_count(field, &n) == CPC_SUCCESS);
    std::vector<double> log_q(n);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, log_q.data(), n) == CPC_SUCCESS);
    bool varies = false;
    for (double x : log_q) {
        CHECK(std::isfinite(x));
        varies = varies || x != log_q[0];
    }
    CHECK(varies);
    cpc_field_destroy(&field);

    params.anisotropy = 0.5;
    CHECK(cpc_field_synthesize(context, mesh, &params, &field) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(field == nullptr);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&context);
}

namespace {

// An open cylinder of radius 0.5 along z from -1 to 1, `around` x `along` quads, split by diagonals.
cpc::MeshData cylinder(uint32_t around, uint32_t along) {
    std::vector<double> p;
    std::vector<uint32_t> t;
    for (uint32_t j = 0; j <= along; ++j)
        for (uint32_t i = 0; i < around; ++i) {
            const double a = 2 * kPi * i / around;
            p.insert(p.end(), {0.5 * std::cos(a), 0.5 * std::sin(a), -1.0 + 2.0 * j / along});
        }
    auto id = [&](uint32_t i, uint32_t j) { return j * around + i % around; };
    for (uint32_t j = 0; j < along; ++j)
        for (uint32_t i = 0; i < around; ++i)
            t.insert(t.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    return cpc::build_mesh_data(std::move(p), std::move(t), {});
}

}  // namespace

TEST_CASE("orientation: principal curvature directions on a cylinder, and the footprint follows them", "[orientation][curvature]") {
    const uint32_t around = 96, along = 48;
    const cpc::MeshData m = cylinder(around, along);
    const std::vector<double> most = cpc::curvature_directions(m, true), least = cpc::curvature_directions(m, false);
    const double tolerance = std::sin(3.0 * kPi / 180);
    double worst_most = 0, worst_least = 0;
    for (uint32_t v = 2 * around; v < (along - 1) * around; ++v) {  // rows away from the rims
        const double* p = &m.positions[3 * v];
        const double radial[3] = {p[0] / 0.5, p[1] / 0.5, 0};
        const double* a = &most[3 * v];
        const double* b = &least[3 * v];
        REQUIRE(std::hypot(a[0], a[1], a[2]) == Approx(1.0));
        // Most bending: around (no axial or radial part); least: along the axis.
        worst_most = std::max({worst_most, std::fabs(a[2]), std::fabs(a[0] * radial[0] + a[1] * radial[1])});
        worst_least = std::max(worst_least, std::sqrt(std::max(0.0, 1 - b[2] * b[2])));
    }
    INFO("largest sine off: most " << worst_most << ", least " << worst_least);
    CHECK(worst_most < tolerance);
    CHECK(worst_least < tolerance);

    // An ellipse of axes 2r along the field and r/2 across it, from a vertex in the middle.
    const double r = 0.2, anisotropy = 4;
    const uint32_t c = along / 2 * around;
    cpc::kc::cpc_seeds seeds;
    cpc::kc::cpc_seeds_at_vertex(m.positions.data(), c, &seeds);
    const double edge = 2.0 / along;  // the longer of the two edge lengths of the grid
    for (bool bend : {false, true}) {
        INFO((bend ? "most" : "least") << " bending");
        const auto o = cpc::make_orientation(m, bend ? most : least, {1, 0, 0}, anisotropy);
        double axial = 0, arc = 0;
        for (uint32_t v : footprint(m, *o, seeds, float(r))) {
            const double* p = &m.positions[3 * v];
            axial = std::max(axial, std::fabs(p[2] - m.positions[3 * c + 2]));
            arc = std::max(arc, 0.5 * std::fabs(std::atan2(p[1], p[0])));
        }
        INFO("extent along the axis " << axial << ", around " << arc);
        CHECK(std::fabs((bend ? arc : axial) - r * std::sqrt(anisotropy)) < edge);
        CHECK(std::fabs((bend ? axial : arc) - r / std::sqrt(anisotropy)) < edge);
    }
}

TEST_CASE("orientation: curvature directions through the API, with bad requests refused", "[orientation][curvature]") {
    cpc_context ctx = cpc_test::reference_context();
    cpc_mesh torus = nullptr;
    REQUIRE(cpc_mesh_create_torus(ctx, 1.0, 0.4, 64, 32, &torus) == CPC_SUCCESS);
    std::vector<double> dirs(3 * 64 * 32);
    REQUIRE(cpc_mesh_get_curvature_directions(torus, CPC_CURVATURE_MAX, dirs.data(), dirs.size()) == CPC_SUCCESS);
    // Around the tube (|k| = 2.5) bends more than along the big circle (|k| <= 1.67), everywhere.
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 64, 32);
    double worst = 0;
    for (size_t v = 0; v < 64 * 32; ++v) {
        const double* d = &dirs[3 * v];
        const double* q = &m.positions[3 * v];
        REQUIRE(std::hypot(d[0], d[1], d[2]) == Approx(1.0));
        worst = std::max(worst, std::fabs(-q[1] * d[0] + q[0] * d[1]) / std::hypot(q[0], q[1]));
    }
    INFO("largest sine off the tube's circle: " << worst);
    CHECK(worst < std::sin(3.0 * kPi / 180));
    cpc_params p;
    cpc_params_init(&p);
    p.anisotropy = 4;
    p.orientation = dirs.data();
    p.map_length = 64 * 32;
    cpc_field f = nullptr;
    CHECK(cpc_field_synthesize(ctx, torus, &p, &f) == CPC_SUCCESS);
    cpc_field_destroy(&f);
    CHECK(cpc_mesh_get_curvature_directions(torus, 2, dirs.data(), dirs.size()) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_mesh_get_curvature_directions(torus, CPC_CURVATURE_MIN, dirs.data(), dirs.size() - 1) == CPC_ERROR_BUFFER_TOO_SMALL);
    CHECK(cpc_mesh_get_curvature_directions(torus, CPC_CURVATURE_MIN, nullptr, dirs.size()) == CPC_ERROR_NULL_ARGUMENT);
    cpc_mesh_destroy(&torus);
    cpc_context_destroy(&ctx);
}
