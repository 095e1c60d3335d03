// SPDX-License-Identifier: Apache-2.0
#include "bake/texel_map.hpp"

#include <algorithm>
#include <limits>

#include "bake/chart_geometry.hpp"
#include "bake/measure.hpp"
#include "bake/raster.hpp"
#include "util/error.hpp"
#include "util/huge_pages.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {

namespace {

// Rows rasterised as one task: eight rows of cells (below) stay in a core's
// L2 cache while the band's triangles, in index order, visit them.
constexpr int kBandRows = 8;
constexpr int kReports = 16;  // progress reports over the bands

// A texel's state while its band is rasterised, kept together so that a
// visit reads one cache line rather than one in each of five texel-sized arrays.
struct Cell {
    float distance;  // to the nearest triangle so far: 0 where one holds the centre
    int32_t owner;
    float bary[2];
    uint32_t holder;  // the charts holding the centre (CentreCharts::add_to)
    uint8_t inside;
};

}  // namespace

TexelMap build_texel_map(const MeshData& mesh, const std::vector<double>& corner_uvs, int width, int height,
                         const Phase& phase, int threads, const std::vector<uint32_t>* triangle_chart) {
    const std::size_t triangles = mesh.triangles.size() / 3;
    if (corner_uvs.size() != 6 * triangles)
        fail(CPC_ERROR_INVALID_PARAMETER, "the atlas has " + std::to_string(corner_uvs.size() / 6) +
                                              " triangles of uvs but the mesh has " + std::to_string(triangles));
    if (width <= 0 || height <= 0) fail(CPC_ERROR_INVALID_PARAMETER, "the atlas size must be positive");
    if (triangle_chart && !triangle_chart->empty() && triangle_chart->size() != triangles)
        fail(CPC_ERROR_INVALID_PARAMETER, "the texel map needs one chart per triangle");
    TexelMap map;
    map.width = width;
    map.height = height;
    const std::size_t texels = std::size_t(width) * std::size_t(height);
    // Every band writes all its texels: no fill needed beyond the vectors' own.
    reserve_huge(map.owner, texels);
    reserve_huge(map.bary, 2 * texels);
    reserve_huge(map.inside, texels);
    map.owner.resize(texels);
    map.bary.resize(2 * texels);
    map.inside.resize(texels);
    // Bands of rows on all threads: each texel is one band's, and a band
    // takes its triangles in index order, so ties go as on one thread.
    const Bands bands = band_triangles(corner_uvs, width, height, kBandRows);
    const std::size_t count = bands.offsets.size() - 1;
    // Overlaps: texel centres in triangles of two charts (a centre inside is where locate says so).
    std::vector<std::size_t> shared_of(count, 0), covered_of(count, 0), inside_of(count, 0);
    const auto chart_of = [&](uint32_t t) { return triangle_chart->empty() ? 0u : (*triangle_chart)[t]; };
    run_chunks(count, resolve_threads(threads), phase.relay(kReports), [&]() {
        std::vector<Cell> cells(std::size_t(kBandRows) * std::size_t(width));
        return [&, cells = std::move(cells)](std::size_t band) mutable {
            const int row_begin = int(band) * kBandRows, row_end = std::min(height, row_begin + kBandRows);
            const std::size_t first = std::size_t(row_begin) * std::size_t(width);
            const std::size_t size = std::size_t(row_end - row_begin) * std::size_t(width);
            std::fill(cells.begin(), cells.begin() + std::ptrdiff_t(size),
                      Cell{std::numeric_limits<float>::infinity(), -1, {0.0f, 0.0f}, 0, 0});
            // Counted here, stored once per band: an add to shared_of in the visit went through
            // memory at every texel (a tenth of the map's time).
            std::size_t shared = 0;
            for (uint32_t i = bands.offsets[band]; i < bands.offsets[band + 1]; ++i) {
                const uint32_t t = bands.triangles[i];
                const uint32_t chart = triangle_chart ? chart_of(t) : 0;
                const auto hold = [&](Cell& cell) {
                    shared += CentreCharts::add_to(cell.holder, chart) == CentreCharts::kShared;
                };
                Pixel corners[3];
                for (int k = 0; k < 3; ++k)
                    corners[k] = uv_to_pixel(corner_uvs[6 * t + 2 * k], corner_uvs[6 * t + 2 * k + 1], width, height);
                touched_rows(corners, width, row_begin, row_end, [&](int x, int y) {
                    Cell& cell = cells[std::size_t(y - row_begin) * std::size_t(width) + std::size_t(x)];
                    const Pixel centre{x + 0.5, y + 0.5};
                    if (cell.distance == 0.0f) {  // an earlier triangle holds the centre: it keeps the texel
                        if (triangle_chart && centre_inside(corners, centre)) hold(cell);
                        return;
                    }
                    const TexelHit hit = locate(corners, centre);
                    if (triangle_chart && hit.inside) hold(cell);
                    const float d = float(hit.distance);
                    if (!(d < cell.distance)) return;  // earlier triangles keep ties
                    cell = {d, int32_t(t), {float(hit.bary[1]), float(hit.bary[2])}, cell.holder,
                            uint8_t(hit.inside ? 1 : 0)};
                });
            }
            shared_of[band] = shared;
            for (std::size_t i = 0; i < size; ++i) {
                const Cell& cell = cells[i];
                map.owner[first + i] = cell.owner;
                map.bary[2 * (first + i)] = cell.bary[0];
                map.bary[2 * (first + i) + 1] = cell.bary[1];
                map.inside[first + i] = cell.inside;
                if (cell.owner < 0) continue;
                ++covered_of[band];
                inside_of[band] += cell.inside;
            }
        };
    });
    for (std::size_t b = 0; b < count; ++b) {
        map.overlapping_texels += shared_of[b];
        map.covered += covered_of[b];
        map.centres_inside += inside_of[b];
    }
    return map;
}

TexelLists list_texels(const TexelMap& map, std::size_t triangles) {
    TexelLists lists;
    lists.offsets.assign(triangles + 1, 0);
    for (const int32_t t : map.owner)
        if (t >= 0) ++lists.offsets[std::size_t(t) + 1];
    for (std::size_t t = 0; t < triangles; ++t) lists.offsets[t + 1] += lists.offsets[t];
    std::vector<uint32_t> fill(lists.offsets.begin(), lists.offsets.end() - 1);
    reserve_huge(lists.texels, lists.offsets.back());
    lists.texels.resize(lists.offsets.back());
    for (std::size_t i = 0; i < map.owner.size(); ++i)  // in texel order: each triangle's list sorted
        if (map.owner[i] >= 0) lists.texels[fill[std::size_t(map.owner[i])]++] = uint32_t(i);
    return lists;
}

}  // namespace cpc::bake
