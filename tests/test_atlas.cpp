// SPDX-License-Identifier: Apache-2.0
// UV atlases: charts flattened without flips and with bounded stretch, packed
// without overlap into the unit square, deterministically; on the built-in
// meshes and the real scans.  And measure_atlas on hand-made and the scans'
// own uvs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "bake/atlas.hpp"
#include "bake/charts.hpp"
#include "bake/flattening.hpp"
#include "bake/footprints.hpp"
#include "bake/key_ids.hpp"
#include "bake/raster.hpp"
#include "bake/uv_islands.hpp"
#include "mesh/generators.hpp"
#include "mesh/loader.hpp"
#include "mesh/mesh_data.hpp"
#include "support.hpp"
#include "white_box.hpp"
#include "util/error.hpp"

using cpc::MeshData;
using cpc::bake::Atlas;
using cpc::bake::AtlasOptions;
using cpc::bake::AtlasQuality;

namespace {

using cpc_test::code_of;

std::string describe(const std::string& name, const AtlasQuality& q, double seconds) {
    return name + ": " + std::to_string(q.charts) + " charts, efficiency " + std::to_string(q.efficiency) +
           ", area stretch mean " + std::to_string(q.area_stretch_mean) + " max " +
           std::to_string(q.area_stretch_max) + ", angle stretch mean " + std::to_string(q.angle_stretch_mean) +
           " max " + std::to_string(q.angle_stretch_max) + ", flipped " + std::to_string(q.flipped_triangles) +
           ", " + std::to_string(seconds) + " s";
}

// Triangles with surface area: the ones the atlas is measured on.
std::vector<bool> with_area(const MeshData& m) {
    std::vector<bool> out(m.triangles.size() / 3);
    for (std::size_t t = 0; t < out.size(); ++t) {
        const uint32_t* v = &m.triangles[3 * t];
        double longest2 = 0;
        for (int k = 0; k < 3; ++k) {
            double d2 = 0;
            for (int c = 0; c < 3; ++c) {
                const double d = m.positions[3 * v[k] + c] - m.positions[3 * v[(k + 1) % 3] + c];
                d2 += d * d;
            }
            longest2 = std::max(longest2, d2);
        }
        out[t] = m.triangle_areas[t] > 1e-14 * longest2;
    }
    return out;
}

// Every texel centre of the grid belongs to at most one chart, and within a
// chart to at most one triangle unless it lies on an edge they share.
struct Overlaps {
    std::size_t between_charts = 0, folds = 0;
};

Overlaps find_overlaps(const MeshData& m, const Atlas& atlas, int resolution) {
    const std::vector<bool> measured = with_area(m);
    const std::size_t cells = std::size_t(resolution) * resolution;
    std::vector<uint32_t> owner(cells, UINT32_MAX);
    std::vector<uint8_t> strictly(cells, 0);  // the owner holds the centre off its edges
    Overlaps o;
    for (std::size_t t = 0; t < m.triangles.size() / 3; ++t) {
        if (!measured[t]) continue;  // no surface: covers nothing of the texture
        cpc::bake::Pixel tri[3];
        for (int k = 0; k < 3; ++k)
            tri[k] = cpc::bake::uv_to_pixel(atlas.corner_uvs[6 * t + 2 * k], atlas.corner_uvs[6 * t + 2 * k + 1],
                                            resolution, resolution);
        cpc::bake::rasterize_conservative(tri, resolution, resolution, [&](int x, int y, const cpc::bake::TexelHit& h) {
            if (!h.inside) return;
            const std::size_t i = std::size_t(y) * resolution + x;
            const bool off_edges = std::min({h.bary[0], h.bary[1], h.bary[2]}) > 1e-9;
            if (owner[i] == UINT32_MAX) {
                owner[i] = uint32_t(t);
                strictly[i] = off_edges;
                return;
            }
            if (atlas.triangle_chart[owner[i]] != atlas.triangle_chart[t])
                ++o.between_charts;
            else if (off_edges && strictly[i])
                ++o.folds;
        });
    }
    return o;
}

// Gaps of `padding` texels: no two charts touch texels (conservatively) that
// are `padding` or fewer texels apart, and none comes within `padding` of the border.
std::size_t padding_violations(const MeshData& m, const Atlas& atlas, int resolution, int padding) {
    const std::size_t cells = std::size_t(resolution) * resolution;
    std::vector<uint32_t> chart(cells, UINT32_MAX);
    std::size_t bad = 0;
    for (std::size_t t = 0; t < m.triangles.size() / 3; ++t) {
        cpc::bake::Pixel tri[3];
        for (int k = 0; k < 3; ++k)
            tri[k] = cpc::bake::uv_to_pixel(atlas.corner_uvs[6 * t + 2 * k], atlas.corner_uvs[6 * t + 2 * k + 1],
                                            resolution, resolution);
        cpc::bake::rasterize_conservative(tri, resolution, resolution, [&](int x, int y, const cpc::bake::TexelHit&) {
            if (x < padding || y < padding || x >= resolution - padding || y >= resolution - padding) ++bad;
            chart[std::size_t(y) * resolution + x] = atlas.triangle_chart[t];
        });
    }
    // Sweeping each texel's (padding + 1)-square towards +x and +y finds every pair.
    for (int y = 0; y < resolution; ++y)
        for (int x = 0; x < resolution; ++x) {
            const uint32_t c = chart[std::size_t(y) * resolution + x];
            if (c == UINT32_MAX) continue;
            for (int dy = 0; dy <= padding && y + dy < resolution; ++dy)
                for (int dx = -padding; dx <= padding; ++dx) {
                    if (dy == 0 && dx <= 0) continue;
                    if (x + dx < 0 || x + dx >= resolution) continue;
                    const uint32_t d = chart[std::size_t(y + dy) * resolution + x + dx];
                    if (d != UINT32_MAX && d != c) ++bad;
                }
        }
    return bad;
}

// The product requirements, checked on any mesh.
AtlasQuality check_atlas(const std::string& name, const MeshData& m, const AtlasOptions& o, double min_efficiency) {
    const auto start = std::chrono::steady_clock::now();
    const Atlas atlas = cpc::bake::generate_atlas(m, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const AtlasQuality& q = atlas.quality;
    WARN(describe(name, q, seconds));
    INFO(describe(name, q, seconds));

    const std::size_t faces = m.triangles.size() / 3;
    REQUIRE(atlas.corner_uvs.size() == 6 * faces);
    REQUIRE(atlas.triangle_chart.size() == faces);
    for (double x : atlas.corner_uvs) {
        REQUIRE(std::isfinite(x));
        REQUIRE(x >= 0.0);
        REQUIRE(x <= 1.0);
    }
    for (uint32_t c : atlas.triangle_chart) REQUIRE(c < q.charts);

    CHECK(q.flipped_triangles == 0);
    CHECK(q.mirrored_charts == 0);
    CHECK(q.overlapping_texels == 0);
    CHECK(q.area_stretch_max <= o.max_area_stretch);
    CHECK(q.area_stretch_mean >= 1.0);
    CHECK(q.area_stretch_mean <= q.area_stretch_max);
    CHECK(std::isfinite(q.angle_stretch_max));
    CHECK(q.efficiency >= min_efficiency);

    // The quality the atlas reports is what measure_atlas finds.
    const AtlasQuality again = cpc::bake::measure_atlas(m, atlas.corner_uvs, atlas.triangle_chart, o.resolution);
    CHECK(again.efficiency == q.efficiency);
    CHECK(again.area_stretch_max == q.area_stretch_max);

    const Overlaps overlaps = find_overlaps(m, atlas, o.resolution);
    CHECK(overlaps.between_charts == 0);
    CHECK(overlaps.folds == 0);
    CHECK(padding_violations(m, atlas, o.resolution, o.padding) == 0);
    return q;
}

MeshData shared_or_empty(const char* name) {
    const std::string path = cpc_test::shared_mesh(name);
    if (path.empty()) return {};
    return cpc::load_mesh_file(path);
}

}  // namespace

TEST_CASE("measure_atlas on hand-made parameterisations", "[atlas]") {
    // Two triangles of a unit square, mapped onto the unit square.
    const MeshData square = cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3}, {});
    const std::vector<double> identity = {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1};
    SECTION("an isometry: no stretch, the whole square covered") {
        const AtlasQuality q = cpc::bake::measure_atlas(square, identity, {0, 0}, 64);
        CHECK(q.charts == 1);
        CHECK(q.flipped_triangles == 0);
        CHECK(q.area_stretch_mean == Approx(1.0));
        CHECK(q.area_stretch_max == Approx(1.0));
        CHECK(q.angle_stretch_max == Approx(1.0));
        CHECK(q.efficiency == Approx(1.0));
    }
    SECTION("uniform scaling is normalised away; a shear is not") {
        std::vector<double> half = identity;
        for (double& x : half) x *= 0.5;
        const AtlasQuality q = cpc::bake::measure_atlas(square, half, {}, 64);
        CHECK(q.area_stretch_max == Approx(1.0));
        CHECK(q.angle_stretch_max == Approx(1.0));
        CHECK(q.efficiency == Approx(0.25));
        CHECK(q.charts == 0);  // none given

        // v halved on both triangles: same area ratio everywhere, aspect 2.
        std::vector<double> stretched = {0, 0, 1, 0, 1, 0.5, 0, 0, 1, 0.5, 0, 0.5};
        const AtlasQuality s = cpc::bake::measure_atlas(square, stretched, {0, 0}, 64);
        CHECK(s.area_stretch_max == Approx(1.0));  // uniform: both halved
        CHECK(s.angle_stretch_max == Approx(2.0));
    }
    SECTION("a mirrored triangle counts as flipped against its chart") {
        // Triangle 1's corners (0, 0), (1, 1), (0, 1) mapped to (0, 0), (1, 1), (1, 0).
        const AtlasQuality q = cpc::bake::measure_atlas(square, {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 1, 0}, {0, 0}, 64);
        CHECK(q.flipped_triangles == 1);
        const AtlasQuality split = cpc::bake::measure_atlas(square, {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 1, 0}, {0, 1}, 64);
        CHECK(split.flipped_triangles == 0);  // each its own chart: each its own orientation
        CHECK(split.charts == 2);
    }
    SECTION("bad input is refused") {
        CHECK(code_of([&] { cpc::bake::measure_atlas(square, {0, 0}, {}, 64); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([&] { cpc::bake::measure_atlas(square, identity, {0}, 64); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([&] { cpc::bake::measure_atlas(square, identity, {}, 0); }) == CPC_ERROR_INVALID_PARAMETER);
        std::vector<double> nan = identity;
        nan[3] = NAN;
        CHECK(code_of([&] { cpc::bake::measure_atlas(square, nan, {}, 64); }) == CPC_ERROR_NONFINITE_VALUE);
    }
}

TEST_CASE("atlas options are validated", "[atlas]") {
    const MeshData m = cpc::make_icosphere(1.0, 1);
    AtlasOptions o;
    o.resolution = 4;
    CHECK(code_of([&] { cpc::bake::generate_atlas(m, o); }) == CPC_ERROR_INVALID_PARAMETER);
    o = AtlasOptions{};
    o.padding = -1;
    CHECK(code_of([&] { cpc::bake::generate_atlas(m, o); }) == CPC_ERROR_INVALID_PARAMETER);
    o = AtlasOptions{};
    o.max_area_stretch = NAN;
    CHECK(code_of([&] { cpc::bake::generate_atlas(m, o); }) == CPC_ERROR_INVALID_PARAMETER);
    o = AtlasOptions{};
    o.max_area_stretch = 0.5;
    CHECK(code_of([&] { cpc::bake::generate_atlas(m, o); }) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("atlases of the built-in meshes", "[atlas]") {
    // Few, large charts here: the scans' 0.70 target is for many charts.
    AtlasOptions o;
    o.resolution = 1024;
    o.padding = 4;
    SECTION("icosphere") { check_atlas("icosphere(4)", cpc::make_icosphere(1.0, 4), o, 0.45); }
    SECTION("torus") { check_atlas("torus", cpc::make_torus(1.0, 0.3, 96, 48), o, 0.45); }
    SECTION("flat grid: one chart, almost no stretch") {
        // A 2:1 rectangle fills at most half of the square.
        const AtlasQuality q = check_atlas("grid", cpc::make_grid(2.0, 1.0, 40, 20, 0.0, false, 1), o, 0.45);
        CHECK(q.charts == 1);
        CHECK(q.area_stretch_max == Approx(1.0).epsilon(1e-6));
        CHECK(q.angle_stretch_max == Approx(1.0).epsilon(1e-6));
    }
    SECTION("jittered grid with random diagonals") {
        check_atlas("jittered grid", cpc::make_grid(1.0, 1.0, 30, 30, 0.3, true, 7), o, 0.5);
    }
    SECTION("small resolution, no padding") {
        AtlasOptions small;
        small.resolution = 256;
        small.padding = 0;
        check_atlas("icosphere(2) at 256", cpc::make_icosphere(1.0, 2), small, 0.4);
    }
}

TEST_CASE("thousands of small charts pack: every chart placed, none overlapping, the same on any thread count", "[atlas]") {
    // 3,000 disjoint flat pieces, one chart each, of sizes 1 to 3 and two
    // shapes: a rectangle and a triangle.  Past the first charts the packing
    // takes another path (the skyline); before it, one such search grew with
    // every chart placed.
    constexpr uint32_t kPieces = 3000;
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
    for (uint32_t i = 0; i < kPieces; ++i) {
        const double x = 4.0 * (i % 60), y = 4.0 * (i / 60);
        const double w = 1.0 + (i * 37 % 101) / 50.0, h = 1.0 + (i * 53 % 97) / 48.5;
        const uint32_t v = uint32_t(positions.size() / 3);
        positions.insert(positions.end(), {x, y, 0, x + w, y, 0, x + w, y + h, 0, x, y + h, 0});
        triangles.insert(triangles.end(), {v, v + 1, v + 2});
        if (i % 2 == 0) triangles.insert(triangles.end(), {v, v + 2, v + 3});
    }
    const MeshData m = cpc::build_mesh_data(positions, triangles, {});
    AtlasOptions o;
    o.resolution = 1024;
    o.padding = 2;
    const AtlasQuality q = check_atlas("3,000 pieces", m, o, 0.45);
    CHECK(q.charts == kPieces);
    o.threads = 1;
    const Atlas a = cpc::bake::generate_atlas(m, o);
    for (int threads : {2, 3}) {
        o.threads = threads;
        const Atlas b = cpc::bake::generate_atlas(m, o);
        INFO(threads << " threads");
        CHECK(a.corner_uvs == b.corner_uvs);
        CHECK(a.triangle_chart == b.triangle_chart);
    }
}

TEST_CASE("charts of more than 32,768 faces are split before flattening", "[atlas]") {
    // A flat 2:1 grid of 40,000 faces: one chart without stretch, were it not for its size.
    const MeshData m = cpc::make_grid(2.0, 1.0, 200, 100, 0.0, false, 1);
    REQUIRE(m.triangles.size() / 3 == 40000);
    AtlasOptions o;
    o.resolution = 1024;
    o.padding = 2;
    const AtlasQuality q = check_atlas("grid of 40,000 faces", m, o, 0.3);
    const Atlas atlas = cpc::bake::generate_atlas(m, o);
    std::vector<std::size_t> faces(q.charts, 0);
    for (uint32_t c : atlas.triangle_chart) ++faces[c];
    CHECK(q.charts >= 2);
    for (std::size_t n : faces) CHECK(n <= 32768);
    CHECK(q.area_stretch_max == Approx(1.0).epsilon(1e-6));  // pieces of a plane flatten exactly
}

TEST_CASE("a chart's total curvature is its interior vertices' angle defects: 4 pi on a closed sphere, 0 on a plane", "[atlas]") {
    const auto all_faces = [](const MeshData& m) {
        std::vector<uint32_t> faces(m.triangles.size() / 3);
        for (uint32_t f = 0; f < faces.size(); ++f) faces[f] = f;
        return faces;
    };
    const MeshData sphere = cpc::make_icosphere(1.0, 3);
    CHECK(cpc::bake::total_curvature(cpc::bake::make_surface(sphere), all_faces(sphere)) ==
          Approx(4 * M_PI).epsilon(1e-9));  // Gauss-Bonnet: every vertex interior, all defects positive
    const MeshData plane = cpc::make_grid(2.0, 1.0, 40, 20, 0.0, false, 1);
    CHECK(cpc::bake::total_curvature(cpc::bake::make_surface(plane), all_faces(plane)) == Approx(0.0).margin(1e-9));
    // Half the sphere's faces: the rim's vertices are boundary and do not count.
    std::vector<uint32_t> upper;
    for (uint32_t f = 0; f < sphere.triangles.size() / 3; ++f)
        if (sphere.positions[3 * sphere.triangles[3 * f] + 2] > 1e-9 && sphere.positions[3 * sphere.triangles[3 * f + 1] + 2] > 1e-9 &&
            sphere.positions[3 * sphere.triangles[3 * f + 2] + 2] > 1e-9)
            upper.push_back(f);
    const double cap = cpc::bake::total_curvature(cpc::bake::make_surface(sphere), upper);
    CHECK(cap > 0);
    CHECK(cap < 2 * M_PI);
}

TEST_CASE("large smooth charts are flattened whole: an icosphere(6)'s six charts of up to 20,000 faces", "[atlas]") {
    AtlasOptions o;
    o.resolution = 1024;
    const AtlasQuality q = check_atlas("icosphere(6)", cpc::make_icosphere(1.0, 6), o, 0.45);
    CHECK(q.charts == 6);  // none split for its size: their total curvature is about 3, below 4 pi
}

TEST_CASE("atlases survive degenerate and disconnected input", "[atlas]") {
    // Two separate triangles, one with a repeated vertex, one zero-area sliver
    // sharing vertices with the first, and an unreferenced vertex.
    const MeshData m = cpc::build_mesh_data(
        {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 0, 0, 5, 5, 5, 6, 5, 5, 5, 6, 5, 9, 9, 9},
        {0, 1, 2, 0, 3, 1, 4, 5, 6, 4, 4, 5}, {});
    AtlasOptions o;
    o.resolution = 128;
    o.padding = 2;
    const Atlas atlas = cpc::bake::generate_atlas(m, o);
    REQUIRE(atlas.corner_uvs.size() == 6 * 4);
    for (double x : atlas.corner_uvs) {
        CHECK(x >= 0.0);
        CHECK(x <= 1.0);
    }
    CHECK(atlas.quality.flipped_triangles == 0);
    CHECK(atlas.quality.area_stretch_max == Approx(1.0));
    CHECK(atlas.triangle_chart[0] != atlas.triangle_chart[2]);  // separate components, separate charts
    const Overlaps overlaps = find_overlaps(m, atlas, o.resolution);
    CHECK(overlaps.between_charts == 0);
    CHECK(overlaps.folds == 0);
}

TEST_CASE("atlases are deterministic, on any thread count", "[atlas]") {
    const MeshData m = cpc::make_torus(1.0, 0.4, 64, 32);
    AtlasOptions o;
    o.threads = 1;
    const Atlas a = cpc::bake::generate_atlas(m, o);
    for (int threads : {1, 2, 5}) {
        o.threads = threads;
        const Atlas b = cpc::bake::generate_atlas(m, o);
        INFO(threads << " threads");
        CHECK(a.corner_uvs == b.corner_uvs);
        CHECK(a.triangle_chart == b.triangle_chart);
    }
}

TEST_CASE("atlases of the real scans cover at least 70% of the square's texels, area stretch at most 2", "[atlas][shared]") {
    const AtlasOptions o;  // 2048 texels, padding 4, area stretch at most 2
    REQUIRE(o.resolution == 2048);
    REQUIRE(o.padding == 4);
    REQUIRE(o.max_area_stretch == 2.0);  // check_atlas holds the stretch to it
    for (const char* name : {"bunny.obj", "camelhead.obj"}) {
        const MeshData m = shared_or_empty(name);
        if (m.triangles.empty()) {
            cpc_test::cannot_run(std::string("shared mesh ") + name + " not found");
            continue;
        }
        check_atlas(name, m, o, 0.70);
    }
}

TEST_CASE("the bunny's atlas is the same on any thread count", "[atlas][shared]") {
    const MeshData m = shared_or_empty("bunny.obj");
    if (m.triangles.empty()) {
        cpc_test::cannot_run("shared mesh bunny.obj not found");
        return;
    }
    AtlasOptions o;
    o.threads = 1;
    const Atlas a = cpc::bake::generate_atlas(m, o);
    for (int threads : {1, 2, 3, 8}) {
        o.threads = threads;
        const Atlas b = cpc::bake::generate_atlas(m, o);
        INFO(threads << " threads");
        CHECK(a.corner_uvs == b.corner_uvs);  // bit for bit
        CHECK(a.triangle_chart == b.triangle_chart);
    }
}

TEST_CASE("measure_atlas on spot's own uvs", "[atlas][shared]") {
    const MeshData m = shared_or_empty("spot.obj");
    if (m.triangles.empty()) {
        cpc_test::cannot_run("shared mesh spot.obj not found");
        return;
    }
    REQUIRE(m.corner_uvs.size() == 6 * (m.triangles.size() / 3));
    const AtlasQuality q = cpc::bake::measure_atlas(m, m.corner_uvs, cpc::bake::uv_islands(m, m.corner_uvs), 1024);
    WARN(describe("spot (own uvs)", q, 0) + ", " + std::to_string(q.mirrored_charts) + " mirrored, " +
         std::to_string(q.overlapping_texels) + " overlapping texels");
    // An artist's map: a few islands, uneven texel density, no overlaps.
    CHECK(q.charts > 1);
    CHECK(q.charts < m.triangles.size() / 3 / 100);
    CHECK(q.overlapping_texels == 0);
    // Measured per island, a mirrored island is no longer a heap of flipped triangles.
    const AtlasQuality whole = cpc::bake::measure_atlas(m, m.corner_uvs, {}, 1024);
    CHECK(q.flipped_triangles < whole.flipped_triangles);
    CHECK(q.flipped_triangles < m.triangles.size() / 3 / 100);
    CHECK(std::isfinite(q.area_stretch_mean));
    CHECK(std::isfinite(q.angle_stretch_mean));
    CHECK(q.area_stretch_mean >= 1.0);
    CHECK(q.area_stretch_mean < 10.0);
    CHECK(q.angle_stretch_mean >= 1.0);
    CHECK(q.angle_stretch_mean < 5.0);
    CHECK(q.efficiency > 0.2);
    CHECK(q.efficiency < 1.0);
}

TEST_CASE("atlas building reports progress from inside its loops and stops there when cancelled", "[atlas][cancel]") {
    const MeshData m = cpc::make_torus(1.0, 0.3, 96, 48);  // 9,216 faces
    AtlasOptions o;
    o.resolution = 512;
    o.padding = 2;
    std::vector<double> seen;
    o.progress = [&](double f) {
        seen.push_back(f);
        return false;
    };
    const Atlas full = cpc::bake::generate_atlas(m, o);
    REQUIRE(!seen.empty());
    CHECK(seen.back() == 1.0);
    for (std::size_t i = 1; i < seen.size(); ++i) REQUIRE(seen[i] >= seen[i - 1]);
    // The phases' shares: growing [0, 0.05), flattening [0.05, 0.3),
    // packing [0.3, 0.9), measuring [0.9, 1).  Each reports from inside its loop.
    const auto reports_in = [&](double from, double to) {
        return std::count_if(seen.begin(), seen.end(), [&](double f) { return f >= from && f < to; });
    };
    CHECK(reports_in(0.0, 0.05) >= 3);   // every 4,096 seeds
    CHECK(reports_in(0.05, 0.3) == 15);  // as grown charts are flattened: sixteenths, the last at 0.3
    // Every chart placed in the three trials whose height counts; the later
    // ones stop once a chart passes the square's top.
    CHECK(reports_in(0.3, 0.9) >= 3 * full.quality.charts);
    CHECK(reports_in(0.9, 1.0) >= 4);    // every 4,096 triangles for stretch, sixteenths of the rows for texels

    for (const double threshold : {0.01, 0.1, 0.5, 0.95}) {
        INFO("cancelled at " << threshold);
        std::size_t calls_after = 0;
        double stopped_at = -1;
        o.progress = [&](double f) {
            if (stopped_at >= 0) ++calls_after;
            if (stopped_at < 0 && f >= threshold) stopped_at = f;
            return stopped_at >= 0;
        };
        CHECK(code_of([&] { cpc::bake::generate_atlas(m, o); }) == CPC_ERROR_CANCELLED);
        CHECK(calls_after == 0);  // the first answer stops it
        // It stopped inside the phase that holds the threshold, not at its end.
        const double phase_end = threshold < 0.05 ? 0.05 : threshold < 0.3 ? 0.3 : threshold < 0.9 ? 0.9 : 1.0;
        CHECK(stopped_at >= threshold);
        CHECK(stopped_at < phase_end);
    }
}

TEST_CASE("key ids are dense, in the order keys are first met, past the expected count", "[atlas]") {
    cpc::bake::KeyIds ids(2);  // far fewer than inserted: the table grows
    std::vector<uint64_t> keys;
    for (uint64_t k = 0; k < 1000; ++k) keys.push_back(k * 0x100000001ull);
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const auto [id, fresh] = ids.insert(keys[i]);
        CHECK(fresh);
        CHECK(id == i);
    }
    for (std::size_t i = 0; i < keys.size(); i += 7) {
        const auto [id, fresh] = ids.insert(keys[i]);
        CHECK_FALSE(fresh);
        CHECK(id == i);
    }
    CHECK(ids.size() == keys.size());
}

TEST_CASE("a chart's outline: its edges but those met in both directions, whatever the sign of a zero", "[atlas]") {
    using cpc::bake::Vec2;
    cpc::bake::Chart c;
    // A unit square of two counter-clockwise triangles, the second's (0, 0) written as (-0, 0),
    // and a triangle without area beside it, which covers neither side of its edges.
    c.faces = {0, 1, 2};
    c.uv = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(-0.0, 0), Vec2(1, 1), Vec2(0, 1),
            Vec2(2, 0), Vec2(3, 0), Vec2(3, 0)};
    const std::vector<uint32_t> segments = cpc::bake::outline(c);
    REQUIRE(segments.size() % 2 == 0);
    std::vector<std::pair<std::pair<double, double>, std::pair<double, double>>> found;
    for (std::size_t i = 0; i < segments.size(); i += 2) {
        auto a = std::make_pair(c.uv[segments[i]].x() + 0.0, c.uv[segments[i]].y());
        auto b = std::make_pair(c.uv[segments[i + 1]].x() + 0.0, c.uv[segments[i + 1]].y());
        found.push_back(std::min(a, b) == a ? std::make_pair(a, b) : std::make_pair(b, a));
    }
    std::sort(found.begin(), found.end());
    const std::vector<std::pair<std::pair<double, double>, std::pair<double, double>>> expected = {
        {{0, 0}, {0, 1}}, {{0, 0}, {1, 0}}, {{0, 1}, {1, 1}}, {{1, 0}, {1, 1}},  // the square's sides, not its diagonal
        {{2, 0}, {3, 0}}, {{2, 0}, {3, 0}}, {{3, 0}, {3, 0}}};                  // the flat triangle's three edges
    CHECK(found == expected);
}
