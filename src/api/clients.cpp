// SPDX-License-Identifier: Apache-2.0
// What clients other than the C tools ask for: a mesh's arrays (numpy, 3D applications),
// colours per vertex or texel, and binary glTF (cpc_mesh_get_positions, cpc_*_get_colors,
// cpc_field_write_gltf).
#include <algorithm>
#include <cmath>

#include "api/boundary.hpp"
#include "io/atomic_file.hpp"
#include "io/colormap.hpp"
#include "io/gltf_writer.hpp"
#include "io/ply_writer.hpp"
#include "io/png_writer.hpp"
#include "mesh/differential.hpp"

namespace {

cpc_color_options default_color_options() {
    cpc_color_options o = cpc::api::sized<cpc_color_options>();
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    return o;
}

cpc_gltf_options default_gltf_options() {
    cpc_gltf_options o = cpc::api::sized<cpc_gltf_options>();
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    return o;
}

// Colours of ln Q values through a map over the [low, high] percentiles of `percentiles`
// (a span of 1 when they coincide, as the PLY and preview writers do).
template <class Values, class Percentiles>
void colour(const Values& values, const Percentiles& percentiles, const cpc_color_options& o, uint8_t* dst) {
    if (!(o.low_percentile >= 0 && o.low_percentile < o.high_percentile && o.high_percentile <= 100))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "colour percentiles must satisfy 0 <= low < high <= 100");
    const double lo = percentiles(o.low_percentile);
    const double hi = percentiles(o.high_percentile);
    const double span = hi > lo ? hi - lo : 1.0;
    const cpc::ColourMap map = o.colormap ? cpc::ColourMap::parse(o.colormap) : cpc::ColourMap::standard();
    for (std::size_t i = 0; i < values.size(); ++i) {
        const auto rgb = map((values[i] - lo) / span);
        std::copy(rgb.begin(), rgb.end(), dst + 3 * i);
    }
}

void require_capacity(size_t capacity, size_t needed, const char* unit, const char* owner) {
    if (capacity < needed)
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " " + unit + ", " + owner +
                                                  " needs " + std::to_string(needed));
}

template <class Values, class Percentiles>
void get_colors(const Values& values, const Percentiles& percentiles, const cpc_color_options* options, uint8_t* dst,
                size_t capacity, const char* owner) {
    cpc::api::require_handle(dst, "dst");
    const cpc_color_options o =
        options ? cpc::api::read_struct(options, default_color_options(), "options") : default_color_options();
    require_capacity(capacity, 3 * values.size(), "bytes", owner);
    colour(values, percentiles, o, dst);
}

// ln Q of the image, 0 at its covered minimum and 65535 at its maximum, 16-bit grey PNG.
std::vector<uint8_t> q_png(const cpc_image_s& image) {
    const double lo = image.info.log_q_min, hi = image.info.log_q_max;
    const double span = hi > lo ? hi - lo : 1.0;
    std::vector<uint16_t> grey(image.image.log_q.size());
    for (std::size_t i = 0; i < grey.size(); ++i) {
        const double t = std::clamp((image.image.log_q[i] - lo) / span, 0.0, 1.0);
        grey[i] = uint16_t(std::lround(65535.0 * t));
    }
    return cpc::encode_png(reinterpret_cast<const uint8_t*>(grey.data()), image.image.width, image.image.height, 1,
                           16, "the Q texture");
}

cpc::GltfMesh gltf_mesh(cpc_field field, cpc_atlas atlas, cpc_image image, const cpc_gltf_options& o) {
    const cpc::MeshData& mesh = *field->mesh;
    const std::vector<double> normals = cpc::vertex_normals(mesh);
    cpc_color_options co = default_color_options();
    co.low_percentile = o.low_percentile;
    co.high_percentile = o.high_percentile;
    co.colormap = o.colormap;
    cpc::GltfMesh g;
    std::vector<uint32_t> origin;  // the mesh vertex of each glTF vertex
    if (atlas) {
        cpc::SplitVertices split = cpc::split_at_seams(mesh, atlas->corner_uvs);
        origin = std::move(split.origin);
        g.indices = std::move(split.triangles);
        g.uvs.resize(split.st.size());
        for (std::size_t i = 0; i < split.st.size(); i += 2) {
            g.uvs[i] = split.st[i];
            g.uvs[i + 1] = 1.0f - split.st[i + 1];  // glTF's v runs down the image
        }
        std::vector<uint8_t> rgb(3 * image->image.log_q.size());
        colour(image->image.log_q, image->percentiles, co, rgb.data());
        g.base_color_png = cpc::encode_png(rgb.data(), image->image.width, image->image.height, 3, 8, "the colour texture");
        g.q_png = q_png(*image);
        g.lnq_min = image->info.log_q_min;
        g.lnq_max = image->info.log_q_max;
    } else {
        origin.resize(mesh.vertex_count());
        for (std::size_t v = 0; v < origin.size(); ++v) origin[v] = uint32_t(v);
        g.indices = mesh.triangles;
        g.colors.resize(3 * origin.size());
        colour(field->log_q, field->percentiles, co, g.colors.data());
    }
    g.positions.resize(3 * origin.size());
    g.normals.resize(3 * origin.size());
    for (std::size_t i = 0; i < origin.size(); ++i) {
        const double* n = &normals[3 * std::size_t(origin[i])];
        // glTF wants unit normals: a vertex in no triangle (zero normal) gets +z.
        const bool none = n[0] == 0 && n[1] == 0 && n[2] == 0;
        for (int k = 0; k < 3; ++k) {
            g.positions[3 * i + k] = float(mesh.positions[3 * std::size_t(origin[i]) + k]);
            g.normals[3 * i + k] = none ? float(k == 2) : float(n[k]);
        }
    }
    return g;
}

}  // namespace

extern "C" {

cpc_result cpc_mesh_get_positions(cpc_mesh mesh, int32_t type, void* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(dst, "dst");
    const std::vector<double>& p = mesh->data->positions;
    cpc::api::write_scalars(type, dst, capacity, p.size(), "values", "the mesh's positions",
                            [&](size_t i) { return p[i]; });
    CPC_END(nullptr)
}

cpc_result cpc_mesh_get_triangles(cpc_mesh mesh, uint32_t* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(dst, "dst");
    const std::vector<uint32_t>& t = mesh->data->triangles;
    require_capacity(capacity, t.size(), "indices", "the mesh's triangles");
    std::copy(t.begin(), t.end(), dst);
    CPC_END(nullptr)
}

cpc_result cpc_color_options_init(cpc_color_options* options) {
    return cpc::api::init_struct(options, default_color_options(), "options");
}

cpc_result cpc_field_get_colors(cpc_field field, const cpc_color_options* options, uint8_t* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    get_colors(field->log_q, field->percentiles, options, dst, capacity, "the field's colours");
    CPC_END(nullptr)
}

cpc_result cpc_image_get_colors(cpc_image image, const cpc_color_options* options, uint8_t* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(image, "image");
    get_colors(image->image.log_q, image->percentiles, options, dst, capacity, "the image's colours");
    CPC_END(nullptr)
}

cpc_result cpc_gltf_options_init(cpc_gltf_options* options) {
    return cpc::api::init_struct(options, default_gltf_options(), "options");
}

cpc_result cpc_field_write_gltf(cpc_field field, cpc_atlas atlas, cpc_image image, const char* path,
                                const cpc_gltf_options* options) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, field->mesh->input_files);
    if (!atlas != !image) cpc::fail(CPC_ERROR_NULL_ARGUMENT, atlas ? "an atlas without its image" : "an image without its atlas");
    if (atlas && (atlas->mesh != field->mesh || image->mesh != field->mesh))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the atlas or the image was made on another mesh than the field");
    if (atlas && image->image.width != atlas->map.width)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the image was baked with another atlas");
    const cpc_gltf_options o =
        options ? cpc::api::read_struct(options, default_gltf_options(), "options") : default_gltf_options();
    cpc::write_gltf(path, gltf_mesh(field, atlas, image, o));
    CPC_END(nullptr)
}

}  // extern "C"
