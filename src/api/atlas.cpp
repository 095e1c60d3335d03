// SPDX-License-Identifier: Apache-2.0
// cpc_atlas_*, cpc_image_bake and cpc_image_*: from a field to texture images.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <mutex>
#include <tuple>

#include "api/boundary.hpp"
#include "api/limits.hpp"
#include "bake/atlas.hpp"
#include "io/exr_writer.hpp"
#include "io/preview.hpp"
#include "io/atomic_file.hpp"
#include "bake/uv_islands.hpp"
#include "io/colormap.hpp"
#include "io/obj_writer.hpp"
#include "io/png_writer.hpp"
#include "mesh/curve.hpp"
#include "util/default_init.hpp"
#include "util/huge_pages.hpp"
#include "util/parallel.hpp"
#include "util/percentile.hpp"
#include "util/timing.hpp"

namespace {

using cpc::Clock;
using cpc::seconds_since;

cpc_atlas_options default_atlas_options() {
    cpc_atlas_options o = cpc::api::sized<cpc_atlas_options>();
    o.uv_source = CPC_UV_AUTO;
    o.resolution = 2048;
    o.padding = 4;
    o.gutter = 16;
    o.max_memory = cpc::api::kDefaultMaxMemory;
    return o;
}

cpc_bake_options default_bake_options() {
    cpc_bake_options o = cpc::api::sized<cpc_bake_options>();
    o.mode = CPC_BAKE_VERTEX;
    return o;
}

cpc_exr_options default_exr_options() {
    cpc_exr_options o = cpc::api::sized<cpc_exr_options>();
    o.channels = CPC_EXR_Q;
    o.half = 0;
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    o.compression = CPC_EXR_COMPRESSION_AUTO;
    return o;
}

// AUTO: ZIP where it pays (half floats, the colour map's quantised RGB), else the scanlines as they are.
cpc::ExrCompression exr_compression(const cpc_exr_options& o, bool rgb) {
    switch (o.compression) {
        case CPC_EXR_COMPRESSION_AUTO: return o.half || rgb ? cpc::ExrCompression::kZip : cpc::ExrCompression::kNone;
        case CPC_EXR_COMPRESSION_NONE: return cpc::ExrCompression::kNone;
        case CPC_EXR_COMPRESSION_ZIP: return cpc::ExrCompression::kZip;
        default:
            cpc::fail(CPC_ERROR_INVALID_PARAMETER,
                      "options.compression must be CPC_EXR_COMPRESSION_AUTO, _NONE or _ZIP, not " +
                          std::to_string(o.compression));
    }
}

cpc_png_options default_png_options() {
    cpc_png_options o = cpc::api::sized<cpc_png_options>();
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    return o;
}

cpc_preview_options default_preview_options() {
    cpc_preview_options o = cpc::api::sized<cpc_preview_options>();
    o.view_size = 512;
    o.views = 3;
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    o.up = CPC_UP_Y;
    o.max_memory = cpc::api::kDefaultMaxMemory;
    return o;
}

void require_range(int32_t value, int32_t lo, int32_t hi, const char* what) {
    if (value < lo || value > hi)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " is " + std::to_string(value) + "; it must be in [" +
                                                   std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

void require_percentiles(double lo, double hi) {
    if (!(lo >= 0 && lo < hi && hi <= 100))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "colour percentiles must satisfy 0 <= low < high <= 100");
}

// The colour map's range over the covered texels.
std::pair<double, double> colour_range(const cpc_image_s& image, double lo_pct, double hi_pct) {
    const double lo = image.percentiles(lo_pct);
    const double hi = image.percentiles(hi_pct);
    return {lo, hi > lo ? hi : lo + 1.0};
}

double linear_from_srgb8(uint8_t c) {
    const double x = c / 255.0;
    return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
}

// Each texel's ln Q through the colour map over the image's percentile range,
// 8-bit sRGB: the colours of the EXR's RGB, the colour texture and the preview.
std::vector<std::array<uint8_t, 3>> colour_texels(const cpc_image_s& image, double lo_pct, double hi_pct,
                                                  const char* colormap) {
    const auto range = colour_range(image, lo_pct, hi_pct);
    const double lo = range.first, hi = range.second;  // plain names: lambdas capture them (C++17)
    const cpc::ColourLut map(colormap ? cpc::ColourMap::parse(colormap) : cpc::ColourMap::standard());
    const auto& v = image.image.log_q;
    std::vector<std::array<uint8_t, 3>> out(v.size());
    constexpr size_t kChunk = 1 << 16;  // texels per task: each writes its own
    cpc::run_chunks((v.size() + kChunk - 1) / kChunk, cpc::resolve_threads(0), cpc::ProgressFn(), [&]() {
        return [&](size_t c) {
            for (size_t i = c * kChunk; i < std::min(v.size(), (c + 1) * kChunk); ++i) out[i] = map((v[i] - lo) / (hi - lo));
        };
    });
    return out;
}

void write_colour_png(const cpc_image images[3], const char* path, const cpc_png_options* options) {
    for (int k = 0; k < 3; ++k)
        if (k == 0 || images[k]) cpc::api::require_handle(images[k], "image");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, images[0]->mesh->input_files);
    const cpc_png_options o =
        options ? cpc::api::read_struct(options, default_png_options(), "options") : default_png_options();
    require_percentiles(o.low_percentile, o.high_percentile);
    const cpc_image_s& first = *images[0];
    const size_t n = first.image.log_q.size();
    if (images[1]) {
        cpc::UninitVector<uint8_t> rgb;  // every byte written below
        cpc::reserve_huge(rgb, 3 * n);
        rgb.resize(3 * n);
        for (int k = 0; k < 3; ++k) {
            if (images[k]->image.width != first.image.width || images[k]->image.height != first.image.height ||
                images[k]->mesh != first.mesh)
                cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the three images must be baked on one atlas");
            const auto [lo, hi] = colour_range(*images[k], o.low_percentile, o.high_percentile);
            const auto& v = images[k]->image.log_q;
            for (size_t i = 0; i < n; ++i)
                rgb[3 * i + k] = uint8_t(std::lround(255.0 * std::clamp((v[i] - lo) / (hi - lo), 0.0, 1.0)));
        }
        cpc::write_png(path, rgb.data(), first.image.width, first.image.height);
        return;
    }
    // One image: its colours made row by row as the PNG's bands are compressed, on all threads
    // (the map is costly; no image of the colours is held).
    const auto range = colour_range(first, o.low_percentile, o.high_percentile);
    const double lo = range.first, hi = range.second;  // plain names: lambdas capture them (C++17)
    const cpc::ColourLut map(o.colormap ? cpc::ColourMap::parse(o.colormap) : cpc::ColourMap::standard());
    const auto& v = first.image.log_q;
    const size_t width = size_t(first.image.width);
    cpc::write_png_rows(
        path,
        [&](int y, uint8_t* row) {
            const float* values = v.data() + size_t(y) * width;
            std::array<uint8_t, 3> c{};
            for (size_t x = 0; x < width; ++x) {
                // Runs of one value (the background, gutters) keep their colour.
                if (x == 0 || !(values[x] == values[x - 1])) c = map((values[x] - lo) / (hi - lo));
                std::copy(c.begin(), c.end(), row + 3 * x);
            }
        },
        first.image.width, first.image.height);
}

// The channels of a colour output: three images, each one named when missing.
std::array<cpc_image, 3> rgb_channels(cpc_image red, cpc_image green, cpc_image blue) {
    cpc::api::require_handle(red, "red");
    cpc::api::require_handle(green, "green");
    cpc::api::require_handle(blue, "blue");
    return {red, green, blue};
}

// A preview of one image through the colour map, or of three as red, green and blue.
void write_preview(const cpc_image images[3], cpc_atlas atlas, const char* path, const cpc_preview_options* options) {
    cpc::api::require_handle(images[0], "image");
    cpc::api::require_handle(atlas, "atlas");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, atlas->mesh->input_files);
    const cpc_preview_options o =
        options ? cpc::api::read_struct(options, default_preview_options(), "options") : default_preview_options();
    require_range(o.view_size, 16, 8192, "options.view_size");
    require_range(o.views, 1, 8, "options.views");
    require_range(o.up, CPC_UP_Y, CPC_UP_AUTO, "options.up");
    require_percentiles(o.low_percentile, o.high_percentile);
    cpc::api::require_memory(double(o.view_size) * o.view_size * o.views * cpc::api::kPreviewBytesPerPixel +
                                 cpc::api::kPreviewFixedBytes,
                             o.max_memory,
                             "a preview of " + std::to_string(o.views) + " views of " + std::to_string(o.view_size) +
                                 " x " + std::to_string(o.view_size) + " pixels",
                             "options.max_memory");
    for (int k = 0; k < 3; ++k)
        if (images[k] && (images[k]->mesh != atlas->mesh || images[k]->image.width != atlas->map.width))
            cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the image was baked with another atlas");
    const cpc_image_s& image = *images[0];
    const auto [lo, hi] = colour_range(image, o.low_percentile, o.high_percentile);
    const cpc::ColourMap map = o.colormap ? cpc::ColourMap::parse(o.colormap) : cpc::ColourMap::standard();
    cpc::TextureView texture;
    texture.colours = &map;
    texture.values = image.image.log_q.data();
    texture.width = image.image.width;
    texture.height = image.image.height;
    texture.low = lo;
    texture.high = hi;
    if (images[1] && images[2]) {
        texture.green = images[1]->image.log_q.data();
        texture.blue = images[2]->image.log_q.data();
        std::tie(texture.green_low, texture.green_high) = colour_range(*images[1], o.low_percentile, o.high_percentile);
        std::tie(texture.blue_low, texture.blue_high) = colour_range(*images[2], o.low_percentile, o.high_percentile);
    }
    cpc::PreviewOptions po;
    po.view_size = o.view_size;
    po.views = o.views;
    po.up = o.up == CPC_UP_AUTO ? cpc::detect_up_axis(*atlas->mesh) : o.up == CPC_UP_X ? 0 : o.up == CPC_UP_Z ? 2 : 1;
    if (o.progress)
        po.progress = [&o](double fraction) { return o.progress(o.progress_user, fraction) != 0; };
    const cpc::RgbImage rendered = cpc::render_preview(*atlas->mesh, atlas->corner_uvs, texture, po);
    cpc::write_png(path, rendered.rgb.data(), rendered.width, rendered.height);
}

}  // namespace

extern "C" {

cpc_result cpc_atlas_options_init(cpc_atlas_options* options) {
    return cpc::api::init_struct(options, default_atlas_options(), "options");
}

cpc_result cpc_atlas_create(cpc_context context, cpc_mesh mesh, const cpc_atlas_options* options, cpc_atlas* atlas) {
    CPC_BEGIN
    const auto t0 = Clock::now();
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(atlas, "atlas");
    const cpc_atlas_options o =
        options ? cpc::api::read_struct(options, default_atlas_options(), "options") : default_atlas_options();
    require_range(o.uv_source, CPC_UV_AUTO, CPC_UV_GENERATE, "options.uv_source");
    require_range(o.resolution, 16, 16384, "options.resolution");
    require_range(o.padding, 0, 64, "options.padding");
    require_range(o.gutter, 0, 256, "options.gutter");
    cpc::api::require_memory(double(o.resolution) * o.resolution * cpc::api::kAtlasBytesPerTexel, o.max_memory,
                             "an atlas of " + std::to_string(o.resolution) + " x " + std::to_string(o.resolution) +
                                 " texels",
                             "options.max_memory");
    const cpc::MeshData& data = *mesh->data;
    cpc::release_build_pages(data);  // kept for a first synthesis; an atlas made first would hold them on
    const bool own = !data.corner_uvs.empty();
    if (o.uv_source == CPC_UV_MESH && !own)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the mesh has no uvs (use CPC_UV_AUTO or CPC_UV_GENERATE)");
    auto a = std::make_unique<cpc_atlas_s>();
    a->mesh = mesh->data;
    a->options = o;
    cpc::bake::AtlasQuality quality;
    std::vector<uint32_t> charts;  // each triangle's
    const bool generate = o.uv_source == CPC_UV_GENERATE || !own;
    // Charts take 80% of the work, the texel map the rest.
    const cpc::ProgressFn progress =
        o.progress ? cpc::ProgressFn([&o](double f) { return o.progress(o.progress_user, f) != 0; }) : nullptr;
    const cpc::bake::Phase whole(progress, 0.0, 1.0);
    whole.report(0.0);
    if (generate) {
        cpc::bake::AtlasOptions ao;
        ao.resolution = o.resolution;
        ao.padding = o.padding;
        if (progress) ao.progress = [&progress](double f) { return progress(0.8 * f); };
        ao.threads = context->options.threads;
        ao.count_texels = false;  // the texel map counts them: one pass over the texels
        cpc::bake::Atlas generated = cpc::bake::generate_atlas(data, ao);
        a->corner_uvs = std::move(generated.corner_uvs);
        charts = std::move(generated.triangle_chart);
        quality = generated.quality;
    } else {
        a->corner_uvs = data.corner_uvs;
        charts = cpc::bake::uv_islands(data, a->corner_uvs);
        quality = cpc::bake::measure_atlas(data, a->corner_uvs, charts, o.resolution, whole.part(0.0, 0.8),
                                           context->options.threads, false);
    }
    a->map = cpc::bake::build_texel_map(data, a->corner_uvs, o.resolution, o.resolution, whole.part(0.8, 1.0),
                                        context->options.threads, &charts);
    quality.overlapping_texels = a->map.overlapping_texels;
    whole.report(1.0);
    cpc_atlas_info& info = a->info = cpc::api::sized<cpc_atlas_info>();
    info.resolution = o.resolution;
    info.generated = generate ? 1 : 0;
    info.triangle_count = data.triangles.size() / 3;
    info.chart_count = quality.charts;
    info.mirrored_charts = quality.mirrored_charts;
    info.overlapping_texels = quality.overlapping_texels;
    info.efficiency = double(a->map.centres_inside) / (double(o.resolution) * double(o.resolution));
    info.covered_texels = a->map.covered;
    info.flipped_triangles = quality.flipped_triangles;
    info.area_stretch_mean = quality.area_stretch_mean;
    info.area_stretch_max = quality.area_stretch_max;
    info.angle_stretch_mean = quality.angle_stretch_mean;
    info.angle_stretch_max = quality.angle_stretch_max;
    info.seconds = seconds_since(t0);
    *atlas = a.release();
    CPC_END(context)
}

cpc_result cpc_atlas_destroy(cpc_atlas* atlas) {
    CPC_BEGIN cpc::api::destroy_handle(atlas, "atlas");
    CPC_END(nullptr)
}

cpc_result cpc_atlas_info_init(cpc_atlas_info* info) {
    return cpc::api::init_struct(info, cpc::api::sized<cpc_atlas_info>(), "info");
}

cpc_result cpc_atlas_get_info(cpc_atlas atlas, cpc_atlas_info* info) {
    return cpc::api::get_struct(atlas, "atlas", info, "info", [&] { return atlas->info; });
}

cpc_result cpc_atlas_get_uvs(cpc_atlas atlas, int32_t type, void* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(atlas, "atlas");
    cpc::api::require_handle(dst, "dst");
    const std::vector<double>& uvs = atlas->corner_uvs;
    cpc::api::write_scalars(type, dst, capacity, uvs.size(), "scalars", "the atlas", [&](size_t i) { return uvs[i]; });
    CPC_END(nullptr)
}

cpc_result cpc_atlas_write_obj(cpc_atlas atlas, const char* path, const char* texture_name) {
    CPC_BEGIN
    cpc::api::require_handle(atlas, "atlas");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, atlas->mesh->input_files);
    if (texture_name)
        cpc::refuse_overwriting_source(std::filesystem::path(path).replace_extension(".mtl").string(),
                                       atlas->mesh->input_files);
    cpc::write_obj(path, *atlas->mesh, atlas->corner_uvs, texture_name ? texture_name : "");
    CPC_END(nullptr)
}

cpc_result cpc_bake_options_init(cpc_bake_options* options) {
    return cpc::api::init_struct(options, default_bake_options(), "options");
}

cpc_result cpc_image_bake(cpc_context context, cpc_field field, cpc_atlas atlas, const cpc_bake_options* options,
                    cpc_image* image) {
    CPC_BEGIN
    const auto t0 = Clock::now();
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(atlas, "atlas");
    cpc::api::require_handle(image, "image");
    const cpc_bake_options o =
        options ? cpc::api::read_struct(options, default_bake_options(), "options") : default_bake_options();
    require_range(o.mode, CPC_BAKE_VERTEX, CPC_BAKE_TEXEL, "options.mode");
    if (field->mesh != atlas->mesh)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the field was made on another mesh than the atlas");
    auto img = std::make_unique<cpc_image_s>();
    img->mesh = atlas->mesh;
    if (o.mode == CPC_BAKE_TEXEL && field->oriented)
        cpc::fail(CPC_ERROR_UNSUPPORTED, "texel bakes of oriented patterns are not supported; use CPC_BAKE_VERTEX");
    if (o.mode == CPC_BAKE_TEXEL && field->displaced)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER,
                  "texel bakes of a displaced field are refused (its multipliers lie on the undisplaced surface); "
                  "use CPC_BAKE_VERTEX");
    if (o.mode == CPC_BAKE_TEXEL) {
        const cpc::ProgressFn progress =
            o.progress ? cpc::ProgressFn([&](double f) { return o.progress(o.progress_user, f) != 0; }) : nullptr;
        std::lock_guard<std::mutex> lock(context->synthesis_mutex);
        for (size_t k = 0; k < field->parts.size(); ++k) {  // correlated channels are sums of cascades
            const size_t runs = field->parts.size();
            const cpc::ProgressFn part_progress =
                progress ? cpc::ProgressFn([&, k, runs](double f) { return progress((double(k) + f) / double(runs)); })
                         : nullptr;
            cpc::bake::BakedImage part =
                cpc::bake::bake_texels(*atlas->mesh, atlas->map, field->parts[k], context->options.threads, part_progress);
            if (k == 0)
                img->image = std::move(part);
            else
                for (size_t i = 0; i < part.log_q.size(); ++i) img->image.log_q[i] += part.log_q[i];
        }
    } else {
        img->image = cpc::bake::bake_vertex_values(*atlas->mesh, atlas->map, field->log_q, context->options.threads);
    }
    cpc::bake::dilate(img->image, atlas->options.gutter, context->options.threads);
    const cpc::bake::BakedImage& b = img->image;
    std::vector<float> covered;
    covered.reserve(b.covered);
    for (size_t i = 0; i < b.state.size(); ++i)
        if (b.state[i] == cpc::bake::kCovered) covered.push_back(b.log_q[i]);
    cpc_image_info& info = img->info = cpc::api::sized<cpc_image_info>();
    info.width = b.width;
    info.height = b.height;
    info.covered_texels = b.covered;
    info.gutter_texels = b.gutter;
    if (!covered.empty()) {
        const auto [lo, hi] = std::minmax_element(covered.begin(), covered.end());
        info.log_q_min = *lo;
        info.log_q_max = *hi;
    }
    img->percentiles = cpc::Percentiles<float>(std::move(covered));
    info.log_q_mean = b.background_log_q;
    info.seconds = seconds_since(t0);
    *image = img.release();
    CPC_END(context)
}

cpc_result cpc_image_destroy(cpc_image* image) {
    CPC_BEGIN cpc::api::destroy_handle(image, "image");
    CPC_END(nullptr)
}

cpc_result cpc_image_info_init(cpc_image_info* info) {
    return cpc::api::init_struct(info, cpc::api::sized<cpc_image_info>(), "info");
}

cpc_result cpc_image_get_info(cpc_image image, cpc_image_info* info) {
    return cpc::api::get_struct(image, "image", info, "info", [&] { return image->info; });
}

cpc_result cpc_image_get(cpc_image image, int32_t quantity, int32_t type, void* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(image, "image");
    cpc::api::require_handle(dst, "dst");
    if (quantity != CPC_QUANTITY_LNQ && quantity != CPC_QUANTITY_Q)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "quantity must be CPC_QUANTITY_LNQ or CPC_QUANTITY_Q");
    const auto& v = image->image.log_q;
    cpc::api::write_scalars(type, dst, capacity, v.size(), "values", "the image", [&](size_t i) {
        return quantity == CPC_QUANTITY_Q ? std::exp(double(v[i])) : double(v[i]);
    });
    CPC_END(nullptr)
}

cpc_result cpc_image_get_coverage(cpc_image image, uint8_t* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(image, "image");
    cpc::api::require_handle(dst, "dst");
    const auto& s = image->image.state;
    if (capacity < s.size())
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " values, the image has " +
                                                  std::to_string(s.size()));
    std::copy(s.begin(), s.end(), dst);
    CPC_END(nullptr)
}

cpc_result cpc_exr_options_init(cpc_exr_options* options) {
    return cpc::api::init_struct(options, default_exr_options(), "options");
}

cpc_result cpc_image_write_exr(cpc_image image, const char* path, const cpc_exr_options* options) {
    CPC_BEGIN
    cpc::api::require_handle(image, "image");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, image->mesh->input_files);
    const cpc_exr_options o =
        options ? cpc::api::read_struct(options, default_exr_options(), "options") : default_exr_options();
    cpc::api::require_flag(o.half, "options.half");
    const int32_t all = CPC_EXR_Q | CPC_EXR_LNQ | CPC_EXR_RGB;
    if (o.channels == 0 || (o.channels & ~all) != 0)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options.channels must be a non-empty set of CPC_EXR_Q, _LNQ, _RGB");
    require_percentiles(o.low_percentile, o.high_percentile);
    const cpc::ExrCompression compression = exr_compression(o, (o.channels & CPC_EXR_RGB) != 0);
    const cpc::bake::BakedImage& b = image->image;
    const size_t n = b.log_q.size();
    std::vector<float> r, g, bl;
    std::vector<cpc::ExrChannel> channels;
    if (o.channels & CPC_EXR_Q) channels.push_back({"Y", b.log_q.data(), true});
    if (o.channels & CPC_EXR_LNQ) channels.push_back({"lnq", b.log_q.data()});
    if (o.channels & CPC_EXR_RGB) {
        const auto colours = colour_texels(*image, o.low_percentile, o.high_percentile, o.colormap);
        r.resize(n);
        g.resize(n);
        bl.resize(n);
        for (size_t i = 0; i < n; ++i) {
            const auto& c = colours[i];
            r[i] = float(linear_from_srgb8(c[0]));
            g[i] = float(linear_from_srgb8(c[1]));
            bl[i] = float(linear_from_srgb8(c[2]));
        }
        channels.push_back({"R", r.data()});
        channels.push_back({"G", g.data()});
        channels.push_back({"B", bl.data()});
    }
    cpc::write_exr(path, b.width, b.height, channels, o.half != 0, 0, compression);
    CPC_END(nullptr)
}

cpc_result cpc_preview_options_init(cpc_preview_options* options) {
    return cpc::api::init_struct(options, default_preview_options(), "options");
}

cpc_result cpc_image_write_preview(cpc_image image, cpc_atlas atlas, const char* path,
                                   const cpc_preview_options* options) {
    CPC_BEGIN
    const cpc_image rgb[3] = {image, nullptr, nullptr};
    write_preview(rgb, atlas, path, options);
    CPC_END(nullptr)
}

cpc_result cpc_image_write_preview_rgb(cpc_image red, cpc_image green, cpc_image blue, cpc_atlas atlas, const char* path,
                                       const cpc_preview_options* options) {
    CPC_BEGIN
    write_preview(rgb_channels(red, green, blue).data(), atlas, path, options);
    CPC_END(nullptr)
}

cpc_result cpc_png_options_init(cpc_png_options* options) {
    return cpc::api::init_struct(options, default_png_options(), "options");
}

cpc_result cpc_image_write_png(cpc_image image, const char* path, const cpc_png_options* options) {
    CPC_BEGIN
    const cpc_image one[3] = {image, nullptr, nullptr};
    write_colour_png(one, path, options);
    CPC_END(nullptr)
}

cpc_result cpc_image_write_png_rgb(cpc_image red, cpc_image green, cpc_image blue, const char* path,
                                   const cpc_png_options* options) {
    CPC_BEGIN
    write_colour_png(rgb_channels(red, green, blue).data(), path, options);
    CPC_END(nullptr)
}

cpc_result cpc_image_write_exr_rgb(cpc_image red, cpc_image green, cpc_image blue, const char* path,
                                   const cpc_exr_options* options) {
    CPC_BEGIN
    const std::array<cpc_image, 3> images = rgb_channels(red, green, blue);
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, red->mesh->input_files);
    const cpc_exr_options o =
        options ? cpc::api::read_struct(options, default_exr_options(), "options") : default_exr_options();
    cpc::api::require_flag(o.half, "options.half");
    const cpc::ExrCompression compression = exr_compression(o, false);
    for (cpc_image im : images)
        if (im->image.width != red->image.width || im->image.height != red->image.height || im->mesh != red->mesh)
            cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the three images must be baked on one atlas");
    cpc::write_exr(path, red->image.width, red->image.height,
                   {{"R", images[0]->image.log_q.data(), true},
                    {"G", images[1]->image.log_q.data(), true},
                    {"B", images[2]->image.log_q.data(), true}},
                   o.half != 0, 0, compression);
    CPC_END(nullptr)
}

}  // extern "C"
