// SPDX-License-Identifier: Apache-2.0
// The atlas pipeline: charts grown (bake/charts), flattened and split
// (bake/flattening), packed (bake/packing), then measured (bake/measure).
#include "bake/atlas.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "bake/charts.hpp"
#include "bake/flattening.hpp"
#include "bake/packing.hpp"
#include "bake/phase.hpp"
#include "util/error.hpp"

namespace cpc::bake {
namespace {

void check_options(const AtlasOptions& o) {
    if (o.resolution < 8 || o.resolution > 65536)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas resolution must be within [8, 65536], got " +
                                              std::to_string(o.resolution));
    if (o.padding < 0 || o.padding > o.resolution / 8)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas padding must be within [0, resolution / 8], got " +
                                              std::to_string(o.padding));
    if (!(o.max_area_stretch >= 1.05) || !std::isfinite(o.max_area_stretch))
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas max_area_stretch must be finite and at least 1.05");
}

}  // namespace

Atlas generate_atlas(const MeshData& mesh, const AtlasOptions& options) {
    check_options(options);
    const std::size_t faces = mesh.triangles.size() / 3;
    if (faces == 0) fail(CPC_ERROR_EMPTY_MESH, "atlas: the mesh has no triangles");
    // The shares follow where the time goes (packing most, then flattening).
    const Phase whole(options.progress, 0.0, 1.0);
    const Surface surface = make_surface(mesh);
    std::vector<Chart> charts = flatten_all(surface, grow_charts(surface, whole.part(0.0, 0.05)), options,
                                            whole.part(0.05, 0.3));
    attach_degenerate(surface, charts);

    Atlas atlas;
    atlas.corner_uvs.assign(6 * faces, 0.0);
    atlas.triangle_chart.assign(faces, 0);
    pack_charts(charts, options, atlas.corner_uvs, atlas.triangle_chart, whole.part(0.3, 0.9));
    atlas.quality =
        measure_atlas(mesh, atlas.corner_uvs, atlas.triangle_chart, options.resolution, whole.part(0.9, 1.0), options.threads,
                      options.count_texels);
    whole.report(1.0);
    return atlas;
}

}  // namespace cpc::bake
