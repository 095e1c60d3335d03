// SPDX-License-Identifier: Apache-2.0
// Rasterising triangles into atlas texels, baking fields and single
// multipliers into them, and the gutters.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include "bake/bake.hpp"
#include "bake/measure.hpp"
#include "bake/raster.hpp"
#include "bake/texel_map.hpp"
#include "engine/engine.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/generators.hpp"
#include "process/cascade.hpp"

using namespace cpc;
using namespace cpc::bake;

namespace {

// A flat n x n grid of the unit square, uv = xy, triangles split along one diagonal.
MeshData unit_grid(uint32_t n, double offset = 0.0, double step = 0.0) {
    if (step == 0) step = 1.0 / n;
    std::vector<double> p, uv;
    std::vector<uint32_t> t;
    for (uint32_t j = 0; j <= n; ++j)
        for (uint32_t i = 0; i <= n; ++i) {
            const double x = offset + i * step, y = offset + j * step;
            p.insert(p.end(), {x, y, 0.0});
            uv.insert(uv.end(), {x, y});
        }
    for (uint32_t j = 0; j < n; ++j)
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
            t.insert(t.end(), {a, b, d, a, d, c});
        }
    return build_mesh_data(std::move(p), std::move(t), std::move(uv));
}

// Texel centre of index i in uv (the inverse of bake/raster.hpp's convention).
void texel_uv(std::size_t i, int w, int h, double& u, double& v) {
    u = (double(i % std::size_t(w)) + 0.5) / w;
    v = 1.0 - (double(i / std::size_t(w)) + 0.5) / h;
}

Multiplier make_multiplier(float radius, float log_w) { return {radius, 1.0f / radius, log_w}; }

kc::cpc_seeds seeds_at_point(const MeshData& m, uint32_t triangle, double x, double y) {
    // Barycentrics of (x, y) in the flat triangle.
    const uint32_t* c = &m.triangles[3 * triangle];
    const double ax = m.positions[3 * c[0]], ay = m.positions[3 * c[0] + 1];
    const double bx = m.positions[3 * c[1]] - ax, by = m.positions[3 * c[1] + 1] - ay;
    const double cx = m.positions[3 * c[2]] - ax, cy = m.positions[3 * c[2] + 1] - ay;
    const double det = bx * cy - by * cx;
    const double b1 = ((x - ax) * cy - (y - ay) * cx) / det, b2 = (bx * (y - ay) - by * (x - ax)) / det;
    kc::cpc_seeds s;
    kc::cpc_seeds_in_triangle(m.positions.data(), c[0], c[1], c[2], b1, b2, &s);
    return s;
}

uint32_t triangle_containing(const MeshData& m, double x, double y) {
    for (uint32_t t = 0; t < m.triangles.size() / 3; ++t) {
        Pixel c[3];
        for (int k = 0; k < 3; ++k) c[k] = {m.positions[3 * m.triangles[3 * t + k]], m.positions[3 * m.triangles[3 * t + k] + 1]};
        if (locate(c, Pixel{x, y}).inside) return t;
    }
    FAIL("no triangle contains the point");
    return 0;
}

}  // namespace

TEST_CASE("conservative rasterisation visits every texel a triangle touches", "[bake][raster]") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> coord(-3.0, 40.0);
    const int w = 37, h = 29;
    for (int trial = 0; trial < 200; ++trial) {
        Pixel t[3];
        for (auto& p : t) p = {coord(rng), coord(rng)};
        if (trial % 10 == 0) t[2] = {0.5 * (t[0].x + t[1].x), 0.5 * (t[0].y + t[1].y)};  // degenerate: a segment
        std::vector<int> visited(std::size_t(w) * h, 0), hit_inside(std::size_t(w) * h, 0);
        rasterize_conservative(t, w, h, [&](int x, int y, const TexelHit& hit) {
            REQUIRE(x >= 0);
            REQUIRE(x < w);
            REQUIRE(y >= 0);
            REQUIRE(y < h);
            ++visited[std::size_t(y) * w + x];
            hit_inside[std::size_t(y) * w + x] = hit.inside;
            // A touched texel's centre is within half a diagonal of the triangle.
            REQUIRE(hit.distance <= std::sqrt(0.5) + 1e-9);
            REQUIRE(hit.bary[0] + hit.bary[1] + hit.bary[2] == Approx(1.0));
        });
        // Points sampled densely on the triangle land only in visited texels.
        for (int s = 0; s < 2000; ++s) {
            double a = std::uniform_real_distribution<double>(0, 1)(rng), b = std::uniform_real_distribution<double>(0, 1)(rng);
            if (a + b > 1) { a = 1 - a; b = 1 - b; }
            const double x = t[0].x + a * (t[1].x - t[0].x) + b * (t[2].x - t[0].x);
            const double y = t[0].y + a * (t[1].y - t[0].y) + b * (t[2].y - t[0].y);
            if (x < 0 || y < 0 || x >= w || y >= h) continue;
            REQUIRE(visited[std::size_t(y) * w + std::size_t(x)] == 1);
        }
        // A texel whose centre is inside is reported inside.
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (!visited[std::size_t(y) * w + x]) continue;
                const TexelHit c = locate(t, Pixel{x + 0.5, y + 0.5});
                CHECK(bool(hit_inside[std::size_t(y) * w + x]) == c.inside);
            }
    }
}

TEST_CASE("a uv grid over the whole square covers every texel once", "[bake][raster]") {
    const MeshData m = unit_grid(5);
    const TexelMap map = build_texel_map(m, m.corner_uvs, 64, 48);
    CHECK(map.covered == 64u * 48u);
    CHECK(map.centres_inside == 64u * 48u);
    const TexelLists lists = list_texels(map, m.triangles.size() / 3);
    CHECK(lists.offsets.back() == map.covered);
    for (std::size_t i = 0; i < map.owner.size(); ++i) {
        REQUIRE(map.owner[i] >= 0);
        double u, v;
        texel_uv(i, 64, 48, u, v);
        // The surface point shown is the texel centre itself (uv = xy).
        const uint32_t* t = &m.triangles[3 * std::size_t(map.owner[i])];
        const double b1 = map.bary[2 * i], b2 = map.bary[2 * i + 1], b0 = 1 - b1 - b2;
        const double x = b0 * m.positions[3 * t[0]] + b1 * m.positions[3 * t[1]] + b2 * m.positions[3 * t[2]];
        const double y = b0 * m.positions[3 * t[0] + 1] + b1 * m.positions[3 * t[1] + 1] + b2 * m.positions[3 * t[2] + 1];
        REQUIRE(x == Approx(u).margin(1e-6));
        REQUIRE(y == Approx(v).margin(1e-6));
    }
}

TEST_CASE("the texel map counts overlapping texels as measuring does, in its own pass, on any thread count",
          "[bake][raster]") {
    // Every second column of cells moved by a third of a cell: its triangles overlap their neighbours'.
    const uint32_t n = 6;
    MeshData m = unit_grid(n);
    std::vector<double> uvs = m.corner_uvs;
    std::vector<uint32_t> charts(m.triangles.size() / 3);
    for (std::size_t t = 0; t < charts.size(); ++t) {
        charts[t] = uint32_t((t / 2) % n);  // one chart per column of cells
        if (charts[t] % 2)
            for (int k = 0; k < 3; ++k) uvs[6 * t + 2 * k] += 1.0 / (3.0 * n) * (uvs[6 * t + 2 * k] < 0.9 ? 1 : -1);
    }
    const int res = 96;
    const std::size_t expected = measure_atlas(m, uvs, charts, res).overlapping_texels;
    CHECK(expected > std::size_t(res) * 8);
    for (int threads : {1, 3}) {
        INFO(threads << " threads");
        CHECK(build_texel_map(m, uvs, res, res, Phase(), threads, &charts).overlapping_texels == expected);
    }
    CHECK(build_texel_map(m, uvs, res, res).overlapping_texels == 0);  // not told the charts: not counted
    const std::vector<uint32_t> one;                                   // one chart: nothing overlaps another
    CHECK(build_texel_map(m, uvs, res, res, Phase(), 1, &one).overlapping_texels == 0);
    CHECK(measure_atlas(m, uvs, charts, res, Phase(), 1, false).overlapping_texels == 0);
}

TEST_CASE("the texel map lists each triangle's texels in texel order, the same on any thread count", "[bake][raster]") {
    // Cells spanning many bands of rows, overlapping ones (two charts) included.
    MeshData m = unit_grid(7);
    std::vector<double> uvs = m.corner_uvs;
    for (std::size_t t = 0; t < uvs.size() / 6; t += 3)
        for (int k = 0; k < 3; ++k) uvs[6 * t + 2 * k + 1] = std::min(1.0, uvs[6 * t + 2 * k + 1] * 1.1);
    const std::vector<uint32_t> charts(m.triangles.size() / 3, 0);
    const std::size_t triangles = m.triangles.size() / 3;
    const TexelMap one = build_texel_map(m, uvs, 200, 136, Phase(), 1, &charts);
    const TexelLists lists = list_texels(one, triangles);
    REQUIRE(lists.offsets.size() == triangles + 1);
    REQUIRE(lists.offsets.back() == one.covered);
    std::vector<uint32_t> expected;
    for (std::size_t t = 0; t < triangles; ++t) {
        CHECK(lists.offsets[t] == expected.size());
        for (std::size_t i = 0; i < one.owner.size(); ++i)
            if (one.owner[i] == int32_t(t)) expected.push_back(uint32_t(i));
    }
    REQUIRE(expected.size() == one.covered);
    CHECK(std::equal(expected.begin(), expected.end(), lists.texels.begin(), lists.texels.end()));
    for (int threads : {2, 3, 8}) {
        INFO(threads << " threads");
        const TexelMap other = build_texel_map(m, uvs, 200, 136, Phase(), threads, &charts);
        CHECK(std::equal(other.owner.begin(), other.owner.end(), one.owner.begin(), one.owner.end()));
        CHECK(std::equal(other.bary.begin(), other.bary.end(), one.bary.begin(), one.bary.end()));
        CHECK(std::equal(other.inside.begin(), other.inside.end(), one.inside.begin(), one.inside.end()));
        CHECK(other.covered == one.covered);
        CHECK(other.centres_inside == one.centres_inside);
    }
}

TEST_CASE("vertex baking interpolates the vertex values, and gutters fill around charts", "[bake]") {
    // A grid over the middle of the square only, so there is background around it.
    const MeshData m = unit_grid(4, 0.25, 0.125);
    std::vector<double> lnq(m.vertex_count());
    for (std::size_t v = 0; v < lnq.size(); ++v) lnq[v] = 3.0 * m.positions[3 * v] - 2.0 * m.positions[3 * v + 1];
    const int res = 128;
    const TexelMap map = build_texel_map(m, m.corner_uvs, res, res);
    BakedImage image = bake_vertex_values(m, map, lnq);
    REQUIRE(image.covered == map.covered);
    for (std::size_t i = 0; i < image.log_q.size(); ++i) {
        if (image.state[i] != kCovered) continue;
        const uint32_t* t = &m.triangles[3 * std::size_t(map.owner[i])];
        const double b1 = map.bary[2 * i], b2 = map.bary[2 * i + 1], b0 = 1 - b1 - b2;
        const double x = b0 * m.positions[3 * t[0]] + b1 * m.positions[3 * t[1]] + b2 * m.positions[3 * t[2]];
        const double y = b0 * m.positions[3 * t[0] + 1] + b1 * m.positions[3 * t[1] + 1] + b2 * m.positions[3 * t[2] + 1];
        REQUIRE(image.log_q[i] == Approx(3 * x - 2 * y).margin(1e-5));  // a linear field is reproduced exactly
    }
    const int gutter = 16;
    dilate(image, gutter);
    // Chart texels span [32, 96] in both axes: texels touching its border count, conservatively.
    for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x) {
            const std::size_t i = std::size_t(y) * res + x;
            REQUIRE(std::isfinite(image.log_q[i]));
            const int dx = std::max({0, 32 - x, x - 96}), dy = std::max({0, 32 - y, y - 96});
            const int ring = std::max(dx, dy);  // 8-neighbour distance to the chart
            if (ring == 0) CHECK(image.state[i] == kCovered);
            else if (ring <= gutter) CHECK(image.state[i] == kGutter);
            else if (ring > gutter + 1) CHECK(image.state[i] == kBackground);
        }
    // The gutter continues the chart's border values (no jump to the background).
    const std::size_t edge = std::size_t(64) * res + 32, outside = std::size_t(64) * res + 20;
    CHECK(image.log_q[outside] == Approx(image.log_q[edge]).margin(0.05));
}

TEST_CASE("gutters are the same, texel for texel, on any thread count", "[bake]") {
    // Rings longer than one chunk of the dilation's work (4096 texels), so that threads share them.
    const MeshData m = unit_grid(8, 0.25, 0.0625);
    std::vector<double> lnq(m.vertex_count());
    for (std::size_t v = 0; v < lnq.size(); ++v) lnq[v] = std::sin(7.0 * m.positions[3 * v]) * std::cos(5.0 * m.positions[3 * v + 1]);
    const int res = 2048;
    const TexelMap map = build_texel_map(m, m.corner_uvs, res, res);
    const BakedImage bare = bake_vertex_values(m, map, lnq);
    BakedImage one = bare;
    dilate(one, 16, 1);
    REQUIRE(one.gutter > 16u * 4u * 1024u);
    for (int threads : {2, 3, 8}) {
        INFO(threads << " threads");
        BakedImage many = bare;
        dilate(many, 16, threads);
        CHECK(many.gutter == one.gutter);
        CHECK(many.state == one.state);
        CHECK(std::memcmp(many.log_q.data(), one.log_q.data(), one.log_q.size() * sizeof(float)) == 0);
    }
}

TEST_CASE("texel mode: a single multiplier's footprint is a disk of its radius", "[bake][texel]") {
    // Coarse: triangles of 0.25, radii well below it.
    const MeshData m = unit_grid(4);
    const int res = 256;
    const TexelMap map = build_texel_map(m, m.corner_uvs, res, res);
    const TexelLists lists = list_texels(map, m.triangles.size() / 3);
    struct Case {
        double x, y;
        float r;
        int metric;
    };
    const Case cases[] = {
        {0.43, 0.57, 0.1f, int(MetricKind::Fmm)},   // inside one triangle
        {0.26, 0.49, 0.2f, int(MetricKind::Fmm)},   // across several triangles
        {0.5, 0.5, 0.15f, int(MetricKind::Fmm)},    // on a vertex
        {0.61, 0.33, 0.18f, int(MetricKind::Euclidean)},
    };
    for (const Case& c : cases) {
        INFO("centre " << c.x << ", " << c.y << ", r " << c.r);
        std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[lists.texels.size()]());
        TexelAccumulator acc(m, map, lists, c.metric, PatternKind::Disk);
        const kc::cpc_seeds seeds = seeds_at_point(m, triangle_containing(m, c.x, c.y), c.x, c.y);
        const std::size_t reached = acc.add(seeds, make_multiplier(c.r, 1.0f), sums.get());
        std::size_t inside = 0;
        const double texel = 1.0 / res;
        for (std::size_t j = 0; j < lists.texels.size(); ++j) {
            double u, v;
            texel_uv(lists.texels[j], res, res, u, v);
            const double rho = std::hypot(u - c.x, v - c.y);
            const bool in = sums[j].load() != 0;
            if (rho < c.r - texel) REQUIRE(in);
            if (rho > c.r + texel) REQUIRE(!in);
            if (in) REQUIRE(double(sums[j].load()) / kFixedPointScale == Approx(1.0));
            inside += in;
        }
        CHECK(inside == reached);
        // The disk's area in texels, within its one-texel rim.
        const double area = M_PI * (c.r * res) * (c.r * res), rim = 2 * M_PI * c.r * res;
        CHECK(std::abs(double(inside) - area) < rim);
    }
}

TEST_CASE("texel mode: graph distances extend through the nearest corner", "[bake][texel]") {
    const MeshData m = unit_grid(4);
    const TexelMap map = build_texel_map(m, m.corner_uvs, 64, 64);
    const TexelLists lists = list_texels(map, m.triangles.size() / 3);
    std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[lists.texels.size()]());
    TexelAccumulator acc(m, map, lists, int(MetricKind::Graph), PatternKind::Cone);
    const kc::cpc_seeds seeds = seeds_at_point(m, triangle_containing(m, 0.3, 0.3), 0.3, 0.3);
    REQUIRE(acc.add(seeds, make_multiplier(0.3f, 1.0f), sums.get()) > 0);
    // Graph paths are never shorter than straight lines: the cone is never above 1 - rho.
    for (std::size_t j = 0; j < lists.texels.size(); ++j) {
        double u, v;
        texel_uv(lists.texels[j], 64, 64, u, v);
        const double rho = std::hypot(u - 0.3, v - 0.3) / 0.3;
        REQUIRE(double(sums[j].load()) / kFixedPointScale <= std::max(0.0, 1.0 - rho) + 1e-5);
    }
}

TEST_CASE("texel mode bakes the field's multipliers, the same on any thread count", "[bake][texel]") {
    // Vertices at texel centres: those texels must show the vertex field's value.
    const int res = 64;
    const MeshData m = unit_grid(7, 0.5 / res, 8.0 / res);
    const TexelMap map = build_texel_map(m, m.corner_uvs, res, res);
    Cascade cascade;
    cascade.l = 0.02;
    cascade.L = 0.5;
    cascade.c = 2.0;
    cascade.metric = int(MetricKind::Fmm);
    cascade.surface_centres = true;
    cascade.pattern = PatternKind::Smooth;
    cascade.seed = 11;
    cascade.validate();
    const BakedImage one = bake_texels(m, map, cascade, 1, nullptr);
    const BakedImage two = bake_texels(m, map, cascade, 2, nullptr);
    REQUIRE(one.log_q == two.log_q);
    const FieldData field = make_reference_engine(2)->synthesise(m, cascade, nullptr);
    std::size_t matching = 0, total = 0;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        const int x = int(std::lround(m.positions[3 * v] * res - 0.5));
        const int y = int(std::lround((1.0 - m.positions[3 * v + 1]) * res - 0.5));
        const std::size_t i = std::size_t(y) * res + x;
        REQUIRE(one.state[i] == kCovered);
        ++total;
        matching += std::abs(one.log_q[i] - field.log_q[v]) < 1e-4;
    }
    // Only a texel whose distance rounds differently at some disk's rim may differ.
    CHECK(double(matching) >= 0.95 * double(total));
}
