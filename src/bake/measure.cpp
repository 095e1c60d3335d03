// SPDX-License-Identifier: Apache-2.0
#include "bake/measure.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <Eigen/LU>

#include "bake/chart_geometry.hpp"
#include "bake/raster.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {
namespace {

// Singular values of a 2x2 matrix [[a, b], [c, d]], larger first.
std::pair<double, double> singular_values(double a, double b, double c, double d) {
    const double e = (a + d) / 2, f = (a - d) / 2, g = (c + b) / 2, h = (c - b) / 2;
    const double q = std::hypot(e, h), r = std::hypot(f, g);
    return {q + r, std::abs(q - r)};
}

}  // namespace

namespace {

constexpr int kBandRows = 16;  // rows rasterised as one task
constexpr int kReports = 16;   // progress reports over the bands

}  // namespace

AtlasQuality measure_atlas(const MeshData& mesh, const std::vector<double>& corner_uvs,
                           const std::vector<uint32_t>& triangle_chart, int resolution, const Phase& phase,
                           int threads, bool count_texels) {
    const std::size_t faces = mesh.triangles.size() / 3;
    if (corner_uvs.size() != 6 * faces)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: expected " + std::to_string(6 * faces) +
                                              " corner uv values, got " + std::to_string(corner_uvs.size()));
    if (!triangle_chart.empty() && triangle_chart.size() != faces)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: triangle_chart must be empty or hold one chart per triangle");
    if (resolution < 1 || resolution > 65536)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: resolution must be within [1, 65536]");
    for (double x : corner_uvs)
        if (!std::isfinite(x)) fail(CPC_ERROR_NONFINITE_VALUE, "measure_atlas: non-finite uv");

    // Stretch and the texel grid take about equal time.
    const Phase stretch = phase.part(0.0, 0.5), raster = phase.part(0.5, 1.0);
    const auto chart_of = [&](std::size_t t) { return triangle_chart.empty() ? 0u : triangle_chart[t]; };
    const auto uv = [&](std::size_t t, int k) { return Vec2(corner_uvs[6 * t + 2 * k], corner_uvs[6 * t + 2 * k + 1]); };
    AtlasQuality q;
    uint32_t chart_count = 0;
    for (std::size_t t = 0; t < faces; ++t) chart_count = std::max(chart_count, chart_of(t) + 1);
    if (!triangle_chart.empty()) {
        std::vector<uint8_t> seen(chart_count, 0);
        for (uint32_t c : triangle_chart) q.charts += !seen[c], seen[c] = 1;
    }

    // Orientation of each chart: the side holding most of its surface area.
    std::vector<double> orientation(chart_count, 0.0);
    std::vector<double> uv_area(faces, 0.0);
    std::vector<uint8_t> measured(faces, 0);
    double total_3d = 0, total_uv = 0;
    for (std::size_t t = 0; t < faces; ++t) {
        measured[t] = has_area(mesh, uint32_t(t));
        if (!measured[t]) continue;
        uv_area[t] = signed_area(uv(t, 0), uv(t, 1), uv(t, 2));
        orientation[chart_of(t)] += uv_area[t] > 0 ? mesh.triangle_areas[t] : uv_area[t] < 0 ? -mesh.triangle_areas[t] : 0;
        total_3d += mesh.triangle_areas[t];
        total_uv += std::abs(uv_area[t]);
    }
    const double normalise = total_uv > 0 ? total_3d / total_uv : 1.0;
    double area_sum = 0, angle_sum = 0;
    q.area_stretch_max = q.angle_stretch_max = 1;
    for (double o : orientation) q.mirrored_charts += o < 0;
    for (std::size_t t = 0; t < faces; ++t) {
        stretch.every(t, faces, 4096);
        if (!measured[t]) continue;
        const double side = orientation[chart_of(t)] >= 0 ? 1.0 : -1.0;
        if (!(uv_area[t] * side > 0)) ++q.flipped_triangles;
        const double a3 = mesh.triangle_areas[t];
        const double ratio = std::abs(uv_area[t]) * normalise / a3;
        const double area_stretch = ratio > 0 ? std::max(ratio, 1.0 / ratio) : INFINITY;
        // Jacobian of the map from the triangle's plane to uv.
        const auto p = planar_corners(mesh, uint32_t(t));
        const Vec2 du1 = uv(t, 1) - uv(t, 0), du2 = uv(t, 2) - uv(t, 0);
        Eigen::Matrix2d from, to;
        from << p[1].x(), p[2].x(), p[1].y(), p[2].y();
        to << du1.x(), du2.x(), du1.y(), du2.y();
        const Eigen::Matrix2d j = to * from.inverse();
        const auto [big, small] = singular_values(j(0, 0), j(0, 1), j(1, 0), j(1, 1));
        const double angle_stretch = small > 0 ? big / small : INFINITY;
        area_sum += a3 * area_stretch;
        angle_sum += a3 * angle_stretch;
        q.area_stretch_max = std::max(q.area_stretch_max, area_stretch);
        q.angle_stretch_max = std::max(q.angle_stretch_max, angle_stretch);
    }
    if (total_3d > 0) {
        q.area_stretch_mean = area_sum / total_3d;
        q.angle_stretch_mean = angle_sum / total_3d;
    }

    if (!count_texels) return q;

    // Bands of rows on all threads, each counting its own texels.
    CentreCharts holders(std::size_t(resolution) * resolution);
    const Bands bands = band_triangles(corner_uvs, resolution, resolution, kBandRows);
    std::vector<std::size_t> inside_of(bands.offsets.size() - 1, 0), shared_of(inside_of.size(), 0);
    run_chunks(inside_of.size(), resolve_threads(threads), raster.relay(kReports), [&]() {
        return [&](std::size_t band) {
            const int row_begin = int(band) * kBandRows, row_end = std::min(resolution, row_begin + kBandRows);
            for (uint32_t i = bands.offsets[band]; i < bands.offsets[band + 1]; ++i) {
                const uint32_t t = bands.triangles[i];
                Pixel tri[3];
                for (int k = 0; k < 3; ++k) tri[k] = uv_to_pixel(uv(t, k).x(), uv(t, k).y(), resolution, resolution);
                touched_rows(tri, resolution, row_begin, row_end, [&](int x, int y) {
                    if (!centre_inside(tri, Pixel{x + 0.5, y + 0.5})) return;
                    const CentreCharts::Change c = holders.add(std::size_t(y) * resolution + x, chart_of(t));
                    inside_of[band] += c == CentreCharts::kFirst;
                    shared_of[band] += c == CentreCharts::kShared;
                });
            }
        };
    });
    std::size_t inside = 0;
    for (std::size_t band = 0; band < inside_of.size(); ++band) inside += inside_of[band], q.overlapping_texels += shared_of[band];
    q.efficiency = double(inside) / (double(resolution) * resolution);
    return q;
}

}  // namespace cpc::bake
