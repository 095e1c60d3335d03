// SPDX-License-Identifier: Apache-2.0
// The software preview: an icosphere textured low on its left half and high
// on its right, rendered from the front and the back, and its PNG read back.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <png.h>

#include <cpc.h>

#include "io/preview.hpp"
#include "io/colormap.hpp"
#include "io/png_writer.hpp"
#include "mesh/generators.hpp"
#include "support.hpp"
#include "white_box.hpp"
#include "util/error.hpp"

namespace {

constexpr int kViewSize = 64;
constexpr int kTexture = 64;
constexpr double kRadiusPixels = 0.5 * kViewSize / 1.05;  // the renderer's fit, margin included

using cpc_test::code_of;

// Planar projection of the unit sphere along z: u follows x, v follows y.
std::vector<double> planar_uvs(const cpc::MeshData& m) {
    std::vector<double> uvs(2 * m.triangles.size());
    for (std::size_t c = 0; c < m.triangles.size(); ++c) {
        const uint32_t v = m.triangles[c];
        uvs[2 * c] = 0.5 * (m.positions[3 * v] + 1.0);
        uvs[2 * c + 1] = 0.5 * (m.positions[3 * v + 1] + 1.0);
    }
    return uvs;
}

// -1 (the range's low end) on the texture's left half, +1 on its right.
std::vector<float> half_and_half() {
    std::vector<float> texels(kTexture * kTexture);
    for (int y = 0; y < kTexture; ++y)
        for (int x = 0; x < kTexture; ++x) texels[std::size_t(y * kTexture + x)] = x < kTexture / 2 ? -1.0f : 1.0f;
    return texels;
}

struct Scene {
    cpc::MeshData mesh = cpc::make_icosphere(1.0, 3);
    std::vector<double> uvs = planar_uvs(mesh);
    std::vector<float> texels = half_and_half();
    cpc::TextureView texture{texels.data(), kTexture, kTexture, -1.0, 1.0};

    cpc::RgbImage render(int views) const {
        cpc::PreviewOptions options;
        options.view_size = kViewSize;
        options.views = views;
        return cpc::render_preview(mesh, uvs, texture, options);
    }
};

std::array<int, 3> pixel(const cpc::RgbImage& image, int x, int y) {
    const uint8_t* p = &image.rgb[3 * (std::size_t(y) * std::size_t(image.width) + std::size_t(x))];
    return {p[0], p[1], p[2]};
}

int brightness(const std::array<int, 3>& c) { return c[0] + c[1] + c[2]; }

// Whether c is colour map entry `reference` darkened by some shading factor
// between the ambient floor and full light (within rounding).
bool is_shaded(const std::array<int, 3>& c, const std::array<uint8_t, 3>& reference) {
    double cr = 0, rr = 0;
    for (int k = 0; k < 3; ++k) cr += double(c[k]) * reference[k], rr += double(reference[k]) * reference[k];
    const double s = cr / rr;
    if (s < 0.2 || s > 1.01) return false;
    for (int k = 0; k < 3; ++k)
        if (std::abs(c[k] - s * reference[k]) > 2.5) return false;
    return true;
}

}  // namespace

TEST_CASE("the preview shows the mesh on white, coloured by the map and shaded", "[preview]") {
    const Scene scene;
    const cpc::RgbImage image = scene.render(2);
    REQUIRE(image.width == 2 * kViewSize);
    REQUIRE(image.height == kViewSize);
    REQUIRE(image.rgb.size() == std::size_t(3 * image.width * image.height));

    // Outside the sphere's outline all is white; well inside nothing is.
    const double centre = 0.5 * kViewSize;
    for (int view = 0; view < 2; ++view) {
        for (int y = 0; y < kViewSize; ++y) {
            for (int x = 0; x < kViewSize; ++x) {
                const double r = std::hypot(x + 0.5 - centre, y + 0.5 - centre);
                const auto c = pixel(image, view * kViewSize + x, y);
                if (r > kRadiusPixels + 1.0) REQUIRE(c == std::array<int, 3>{255, 255, 255});
                if (r < kRadiusPixels - 2.0) REQUIRE(c != std::array<int, 3>{255, 255, 255});
            }
        }
    }

    // From the front, low (left) and high (right); from the back, mirrored.
    const auto low = cpc::colormap(0.0), high = cpc::colormap(1.0);
    const int mid = kViewSize / 2, off = kViewSize / 4;
    CHECK(is_shaded(pixel(image, mid - off, mid), low));
    CHECK(is_shaded(pixel(image, mid + off, mid), high));
    CHECK(is_shaded(pixel(image, kViewSize + mid - off, mid), high));
    CHECK(is_shaded(pixel(image, kViewSize + mid + off, mid), low));
    CHECK(is_shaded(pixel(image, mid + off, mid - off), high));
    CHECK(is_shaded(pixel(image, mid + off, mid + off), high));

    // Toward the silhouette the light grazes: darker and darker.
    int previous = brightness(pixel(image, mid + 3, mid));
    for (int x = mid + 4; x < mid + int(kRadiusPixels) - 1; ++x) {
        const int b = brightness(pixel(image, x, mid));
        CHECK(b <= previous);
        previous = b;
    }
    CHECK(brightness(pixel(image, mid + 3, mid)) > previous + 150);
}

TEST_CASE("the preview is deterministic and one view is the first of several", "[preview]") {
    const Scene scene;
    const auto a = scene.render(3), b = scene.render(3);
    CHECK(a.rgb == b.rgb);
    const auto one = scene.render(1);
    REQUIRE(one.width == kViewSize);
    for (int y = 0; y < kViewSize; ++y)
        for (int x = 0; x < kViewSize; ++x) REQUIRE(pixel(one, x, y) == pixel(a, x, y));
}

TEST_CASE("the preview's PNG reads back with its size and pixels", "[preview][png]") {
    const Scene scene;
    const auto image = scene.render(2);
    const std::string path = cpc_test::temp_dir("preview") + "/preview.png";
    cpc::write_png(path, image.rgb.data(), image.width, image.height);

    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, path.c_str()) != 0);
    CHECK(png.width == png_uint_32(image.width));
    CHECK(png.height == png_uint_32(image.height));
    png.format = PNG_FORMAT_RGB;
    std::vector<uint8_t> back(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, back.data(), 0, nullptr) != 0);
    REQUIRE(back.size() == image.rgb.size());
    const int mid = kViewSize / 2;
    for (const auto& [x, y] : {std::pair{0, 0}, {mid, mid}, {mid + 10, mid - 5}, {kViewSize + mid, mid},
                               {2 * kViewSize - 1, kViewSize - 1}}) {
        const std::size_t i = 3 * (std::size_t(y) * std::size_t(image.width) + std::size_t(x));
        for (int k = 0; k < 3; ++k) CHECK(back[i + k] == image.rgb[i + k]);
    }
    CHECK(back == image.rgb);
}

TEST_CASE("the preview refuses sizes out of range", "[preview]") {
    const Scene scene;
    auto render = [&](int view_size, int views, cpc::TextureView texture, std::vector<double> uvs) {
        return code_of([&] {
            cpc::render_preview(scene.mesh, uvs, texture, cpc::PreviewOptions{view_size, views});
        });
    };
    const auto& t = scene.texture;
    CHECK(render(16, 1, t, scene.uvs) == CPC_SUCCESS);
    CHECK(render(15, 1, t, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(8193, 1, t, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 0, t, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 9, t, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 1, {nullptr, kTexture, kTexture, -1, 1}, scene.uvs) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(render(64, 1, {t.values, 0, kTexture, -1, 1}, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 1, {t.values, kTexture, -3, -1, 1}, scene.uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 1, {t.values, kTexture, kTexture, -1, INFINITY}, scene.uvs) == CPC_ERROR_NONFINITE_VALUE);
    std::vector<double> short_uvs(scene.uvs.begin(), scene.uvs.end() - 6);
    CHECK(render(64, 1, t, short_uvs) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(render(64, 1, t, {}) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("sRGB bytes from the threshold table are the formula's on every value tried", "[colormap]") {
    // A fine grid, each threshold's neighbourhood down to single steps of the double, the ends.
    std::vector<double> values = {-1.0, -0.0, 0.0, 1.0, 2.0, 1e-300, std::nan(""), INFINITY};
    for (int i = 0; i <= 1000000; ++i) values.push_back(i / 1000000.0);
    for (int k = 1; k < 256; ++k) {  // where byte k starts: sRGB (k - 1/2) / 255 made linear
        const double s = (k - 0.5) / 255.0;
        double x = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
        for (int step = 0; step < 64; ++step) x = std::nextafter(x, 0.0);
        for (int step = 0; step < 128; ++step, x = std::nextafter(x, 2.0)) values.push_back(x);
    }
    for (int b = 0; b <= 4096; ++b)  // the table's buckets start at multiples of 1/4096
        for (double x : {b / 4096.0, std::nextafter(b / 4096.0, 0.0), std::nextafter(b / 4096.0, 2.0)})
            values.push_back(x);
    int wrong = 0;
    for (double v : values) wrong += cpc::srgb8(v) != cpc::srgb8_formula(v);
    CHECK(wrong == 0);
    CHECK(cpc::srgb8(1.0) == 255);
    CHECK(cpc::srgb8(0.0) == 0);
}

TEST_CASE("the tabulated colour map gives the map's bytes on every value tried", "[colormap]") {
    // Every bucket's ends and their neighbouring doubles, each byte's threshold crossing found by
    // bisection on the map, random values, the ends and what lies outside.
    // Long gradients (300 random anchors; more segments than steps) are tabulated little or not at
    // all: there only the knots keep the table right, so they are checked for exactness alone.
    std::string long_gradient;
    std::uint64_t anchors = 987654321;
    for (int i = 0; i < 300; ++i) {
        anchors = anchors * 6364136223846793005ULL + 1442695040888963407ULL;
        char hex[9];
        std::snprintf(hex, sizeof hex, "#%06x,", unsigned(anchors >> 40) & 0xffffffu);
        long_gradient += hex;
    }
    long_gradient.pop_back();
    const std::string gradients[] = {"#000000,#ff0000,#ffffff", "#ff0000,#00ffff",
                                     "#102030,#808080,#203010,#ffffff,#000000,#fe01fe,#01fe01", long_gradient};
    std::vector<std::string> specs = {"flame", "sea", "earth", "ice", "grey"};
    specs.insert(specs.end(), std::begin(gradients), std::end(gradients));
    for (const std::string& spec : specs) {
        INFO(spec.substr(0, 60));
        const cpc::ColourMap map = cpc::ColourMap::parse(spec);
        const cpc::ColourLut lut(map);
        if (spec != long_gradient) CHECK(lut.held_share() > 0.9);  // tabulated for the most part, or it gains nothing
        std::vector<double> values = {-1.0, -0.0, 0.0, 1.0, 2.0, 1e-300, std::nan(""), INFINITY, -INFINITY};
        for (int b = 0; b <= (1 << 16); ++b) {
            double x = std::nextafter(b / 65536.0, -1.0);
            for (int step = 0; step < 5; ++step, x = std::nextafter(x, 2.0)) values.push_back(x);
            values.push_back((b + 0.5) / 65536.0);
        }
        std::uint64_t state = 12345;
        for (int i = 0; i < 250000; ++i) {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            values.push_back(double(state >> 11) / 9007199254740992.0);
        }
        for (int i = 0; i < 4096; ++i) {  // one change of colour in each grid step whose ends differ
            double lo = i / 4096.0, hi = (i + 1) / 4096.0;
            if (map(lo) == map(hi)) continue;
            while (std::nextafter(lo, 2.0) < hi) {
                const double mid = lo + (hi - lo) / 2;
                if (mid <= lo || mid >= hi) break;
                (map(mid) == map(lo) ? lo : hi) = mid;
            }
            for (double x : {std::nextafter(lo, 0.0), lo, hi, std::nextafter(hi, 2.0)}) values.push_back(x);
        }
        int wrong = 0;
        for (double v : values) wrong += lut(v) != map(v);
        CHECK(wrong == 0);
    }
}

TEST_CASE("colour maps: named maps run dark to light, gradients hit their anchors, bad names are refused", "[colormap]") {
    auto luminance = [](const std::array<uint8_t, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
    for (const char* name : {"flame", "sea", "earth", "ice", "grey"}) {
        INFO(name);
        const cpc::ColourMap map = cpc::ColourMap::parse(name);
        double previous = -1;
        for (int i = 0; i <= 64; ++i) {
            const double y = luminance(map(i / 64.0));
            CHECK(y >= previous - 1.0);  // ordered: never visibly darker further up
            previous = y;
        }
        CHECK(luminance(map(1.0)) - luminance(map(0.0)) > 150);
    }
    CHECK(cpc::ColourMap::standard()(0.3) == cpc::colormap(0.3));
    const cpc::ColourMap g = cpc::ColourMap::parse("#000000,#ff0000,#ffffff");
    CHECK(g(0.0) == std::array<uint8_t, 3>{0, 0, 0});
    CHECK(g(0.5) == std::array<uint8_t, 3>{255, 0, 0});
    CHECK(g(1.0) == std::array<uint8_t, 3>{255, 255, 255});
    CHECK(g(std::nan("")) == g(0.0));
    for (const char* bad : {"rainbow", "#12345", "#000000", "#00000g,#ffffff", "", "#000000,,#ffffff"})
        CHECK(code_of([&] { cpc::ColourMap::parse(bad); }) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("the colour texture holds the colour map of each texel's ln Q over the preview's range", "[preview][png][atlas]") {
    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_atlas atlas = nullptr;
    cpc_image image = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 3, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.seed = 11;
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 128;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    REQUIRE(cpc_image_bake(ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);
    const std::string path = cpc_test::temp_dir("colour-texture") + "/colour.png";
    REQUIRE(cpc_image_write_png(image, path.c_str(), nullptr) == CPC_SUCCESS);

    const std::size_t n = 128 * 128;
    std::vector<float> lnq(n);
    std::vector<uint8_t> coverage(n);
    REQUIRE(cpc_image_get(image, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, lnq.data(), n) == CPC_SUCCESS);
    REQUIRE(cpc_image_get_coverage(image, coverage.data(), n) == CPC_SUCCESS);
    // The 1st and 99th percentiles of the covered texels, interpolated between order statistics.
    std::vector<float> covered;
    for (std::size_t i = 0; i < n; ++i)
        if (coverage[i] == 2) covered.push_back(lnq[i]);
    REQUIRE(covered.size() > n / 4);
    std::sort(covered.begin(), covered.end());
    auto percentile = [&](double pct) {
        const double pos = pct / 100.0 * double(covered.size() - 1);
        const std::size_t i = std::size_t(pos);
        return covered[i] + (pos - double(i)) * (double(covered[i + 1]) - covered[i]);
    };
    const double lo = percentile(1), hi = percentile(99);
    REQUIRE(hi > lo);

    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, path.c_str()) != 0);
    REQUIRE(png.width == 128u);
    REQUIRE(png.height == 128u);
    png.format = PNG_FORMAT_RGB;
    std::vector<uint8_t> rgb(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, rgb.data(), 0, nullptr) != 0);
    std::size_t off = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto want = cpc::colormap((lnq[i] - lo) / (hi - lo));
        for (int k = 0; k < 3; ++k) off += std::abs(int(rgb[3 * i + k]) - int(want[k])) > 1;
    }
    CHECK(off == 0);
    // Within the range the colours span the map: a texture, not a flat fill.
    std::vector<uint8_t> reds;
    for (std::size_t i = 0; i < n; ++i) reds.push_back(rgb[3 * i]);
    CHECK(*std::max_element(reds.begin(), reds.end()) - *std::min_element(reds.begin(), reds.end()) > 128);

    CHECK(cpc_image_write_png(nullptr, path.c_str(), nullptr) == CPC_ERROR_NULL_ARGUMENT);
    cpc_png_options po;
    cpc_png_options_init(&po);
    po.low_percentile = 50;
    po.high_percentile = 10;
    CHECK(cpc_image_write_png(image, path.c_str(), &po) == CPC_ERROR_INVALID_PARAMETER);
    cpc_image_destroy(&image);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

namespace {

// A square pyramid three times as tall as wide standing on its base along `axis`,
// with planar uvs from its base's two axes and its height.
struct Pyramid {
    cpc::MeshData mesh;
    std::vector<double> uvs;
};

Pyramid pyramid(int axis) {
    const double base[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 3}};
    std::vector<double> positions;
    for (const auto& p : base) {  // a cyclic permutation (a rotation) puts the height on `axis`
        double q[3];
        for (int k = 0; k < 3; ++k) q[(axis + 1 + k) % 3] = p[k];
        positions.insert(positions.end(), q, q + 3);
    }
    Pyramid out{cpc::build_mesh_data(positions, {0, 2, 1, 0, 3, 2, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4}, {}), {}};
    for (uint32_t v : out.mesh.triangles) out.uvs.insert(out.uvs.end(), {base[v][0], base[v][2] / 3});
    return out;
}

// The 12 triangles of a box whose 8 corners follow `first`, corner i at bits (x, y, z) of i, each
// face counter-clockwise seen from outside.
void box_faces(uint32_t first, std::vector<uint32_t>& triangles) {
    for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
            const int b = (a + 1) % 3, c = (a + 2) % 3, order[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            uint32_t quad[4];
            for (int i = 0; i < 4; ++i) {
                const int* o = order[side ? i : 3 - i];
                quad[i] = first + uint32_t(side << a | o[0] << b | o[1] << c);
            }
            triangles.insert(triangles.end(), {quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]});
        }
}

// An animal on four legs, standing along `axis`: a round body (an ellipsoid 1 x 2 x 0.6 wide, long
// and tall, 1 above the ground) on four thin legs, each a closed box of its own, within the body's
// outline.  The feet are under 1% of the surface, no flat base, but they span the body's centre.
cpc::MeshData quadruped(int axis) {
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
    auto put = [&](const double p[3]) {  // (width, length, height) to the axes, height along `axis`
        for (int k = 0; k < 3; ++k) positions.push_back(p[(k - axis + 5) % 3]);
    };
    const cpc::MeshData sphere = cpc::make_icosphere(1.0, 3);
    for (std::size_t v = 0; v < sphere.vertex_count(); ++v) {
        const double* s = &sphere.positions[3 * v];
        const double p[3] = {0.5 + 0.5 * s[0], 1 + s[1], 1.3 + 0.3 * s[2]};
        put(p);
    }
    triangles = sphere.triangles;
    for (double x : {0.2, 0.7})
        for (double y : {0.3, 1.6}) {
            const uint32_t first = uint32_t(positions.size() / 3);
            for (int corner = 0; corner < 8; ++corner) {
                const double p[3] = {x + 0.1 * (corner & 1), y + 0.1 * (corner >> 1 & 1), 1.05 * (corner >> 2 & 1)};
                put(p);
            }
            box_faces(first, triangles);
        }
    return cpc::build_mesh_data(positions, triangles, {});
}

// A closed box (width, length, height), the height along `axis`.
cpc::MeshData box(double width, double length, double height, int axis) {
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
    for (int corner = 0; corner < 8; ++corner) {
        const double p[3] = {width * (corner & 1), length * (corner >> 1 & 1), height * (corner >> 2 & 1)};
        for (int k = 0; k < 3; ++k) positions.push_back(p[(k - axis + 5) % 3]);
    }
    box_faces(0, triangles);
    return cpc::build_mesh_data(positions, triangles, {});
}

}  // namespace

TEST_CASE("the preview stands a mesh on the axis asked, and auto finds a base or a relief's thin axis", "[preview][up]") {
    // Feet span a support polygon under the body's centre: upright along any axis.
    for (int axis = 0; axis < 3; ++axis) CHECK(cpc::detect_up_axis(quadruped(axis)) == axis);
    for (int axis = 0; axis < 3; ++axis) CHECK(cpc::detect_up_axis(pyramid(axis).mesh) == axis);
    // A box rests on its largest face, a slab with sides on its base, whichever other sides are flat too.
    for (int axis = 0; axis < 3; ++axis) {
        INFO("axis " << axis);
        CHECK(cpc::detect_up_axis(box(4, 2, 1, axis)) == axis);
        CHECK(cpc::detect_up_axis(box(2, 4, 1, axis)) == axis);
        CHECK(cpc::detect_up_axis(box(10, 10, 0.5, axis)) == axis);
    }
    // A relief: a grid in the xy plane has a thin z.
    CHECK(cpc::detect_up_axis(cpc::make_grid(2, 2, 16, 16, 0.0, false, 1)) == 2);
    // A sphere suggests nothing: y, as before.
    CHECK(cpc::detect_up_axis(cpc::make_icosphere(1.0, 2)) == 1);

    // The y-up pyramid turned to stand on z (y to z, z to -y), shown with up z, is the y-up one shown with up y.
    const Pyramid upright_y = pyramid(1);
    cpc::MeshData turned = upright_y.mesh;
    for (std::size_t v = 0; v < turned.vertex_count(); ++v) {
        turned.positions[3 * v + 1] = -upright_y.mesh.positions[3 * v + 2];
        turned.positions[3 * v + 2] = upright_y.mesh.positions[3 * v + 1];
    }
    const std::vector<float> texels = half_and_half();
    const cpc::TextureView texture{texels.data(), kTexture, kTexture, -1.0, 1.0};
    cpc::PreviewOptions options;
    options.view_size = kViewSize;
    options.views = 2;
    const auto standing = cpc::render_preview(upright_y.mesh, upright_y.uvs, texture, options);
    options.up = 2;
    const auto z_up = cpc::render_preview(turned, upright_y.uvs, texture, options);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < standing.rgb.size(); ++i) differ += std::abs(int(standing.rgb[i]) - int(z_up.rgb[i])) > 1;
    CHECK(differ <= standing.rgb.size() / 1000);
    // Shown with y up, the turned pyramid lies on its side: another picture.
    options.up = 1;
    const auto lying = cpc::render_preview(turned, upright_y.uvs, texture, options);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < standing.rgb.size(); ++i) changed += std::abs(int(standing.rgb[i]) - int(lying.rgb[i])) > 1;
    CHECK(changed > standing.rgb.size() / 10);
    options.up = 3;
    CHECK(code_of([&] { cpc::render_preview(upright_y.mesh, upright_y.uvs, texture, options); }) ==
          CPC_ERROR_INVALID_PARAMETER);
}
