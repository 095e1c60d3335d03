// SPDX-License-Identifier: Apache-2.0
// Atlases and baked images through the public API: the mesh's own uvs
// (spot), seams, coverage, gutters, EXR files read back with OpenEXR, and
// the OBJ, PLY and preview outputs.
#include <catch2/catch.hpp>

#include <cstddef>

#include <cpc.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "support.hpp"

namespace {

struct Baked {
    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_atlas atlas = nullptr;
    cpc_image image = nullptr;
    int res = 0;
    std::vector<float> uvs, vertex_lnq, texel_lnq;
    std::vector<uint8_t> coverage;
    std::vector<uint32_t> triangles;
    ~Baked() {
        cpc_image_destroy(&image);
        cpc_atlas_destroy(&atlas);
        cpc_field_destroy(&field);
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    }
};

// Loads (or makes) a mesh, synthesises with the defaults but for l, and bakes it.
void bake(Baked& b, const std::string& path, int32_t uv_source, int res, double l_edges, int32_t mode = CPC_BAKE_VERTEX) {
    REQUIRE(cpc_context_create(nullptr, &b.ctx) == CPC_SUCCESS);
    if (path.empty())
        REQUIRE(cpc_mesh_create_icosphere(b.ctx, 1.0, 3, &b.mesh) == CPC_SUCCESS);
    else
        REQUIRE(cpc_mesh_load(b.ctx, path.c_str(), &b.mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.l = l_edges;
    p.seed = 5;
    REQUIRE(cpc_field_synthesize(b.ctx, b.mesh, &p, &b.field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.uv_source = uv_source;
    ao.resolution = res;
    INFO(cpc_context_last_error(b.ctx));
    REQUIRE(cpc_atlas_create(b.ctx, b.mesh, &ao, &b.atlas) == CPC_SUCCESS);
    cpc_bake_options bo;
    cpc_bake_options_init(&bo);
    bo.mode = mode;
    REQUIRE(cpc_image_bake(b.ctx, b.field, b.atlas, &bo, &b.image) == CPC_SUCCESS);
    b.res = res;
    cpc_mesh_info mi;
    cpc_mesh_info_init(&mi);
    cpc_mesh_get_info(b.mesh, &mi);
    b.uvs.resize(6 * mi.triangle_count);
    REQUIRE(cpc_atlas_get_uvs(b.atlas, CPC_SCALAR_FLOAT32, b.uvs.data(), b.uvs.size()) == CPC_SUCCESS);
    b.vertex_lnq.resize(mi.vertex_count);
    REQUIRE(cpc_field_get(b.field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, b.vertex_lnq.data(), mi.vertex_count) ==
            CPC_SUCCESS);
    b.texel_lnq.resize(std::size_t(res) * res);
    REQUIRE(cpc_image_get(b.image, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, b.texel_lnq.data(), b.texel_lnq.size()) ==
            CPC_SUCCESS);
    b.coverage.resize(b.texel_lnq.size());
    REQUIRE(cpc_image_get_coverage(b.image, b.coverage.data(), b.coverage.size()) == CPC_SUCCESS);
    // The triangles, read back from an OBJ of the atlas (the API gives no index access).
    const std::string dir = cpc_test::temp_dir("atlas-tris");
    REQUIRE(cpc_atlas_write_obj(b.atlas, (dir + "/m.obj").c_str(), nullptr) == CPC_SUCCESS);
    std::ifstream in(dir + "/m.obj");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("f ", 0) != 0) continue;
        unsigned a, ta, c, tc, e, te;
        REQUIRE(std::sscanf(line.c_str(), "f %u/%u/%*u %u/%u/%*u %u/%u/%*u", &a, &ta, &c, &tc, &e, &te) == 6);
        b.triangles.insert(b.triangles.end(), {a - 1, c - 1, e - 1});
    }
    REQUIRE(b.triangles.size() == 3 * mi.triangle_count);
}

// Texel index holding uv, or -1 outside the image.
long texel_at(double u, double v, int res) {
    const double x = u * res, y = (1 - v) * res;
    if (!(x >= 0 && y >= 0 && x < res && y < res)) return -1;
    return long(y) * res + long(x);
}

bool inside_triangle(const float* t, double u, double v) {
    auto cross = [](double ax, double ay, double bx, double by, double cx, double cy) {
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    };
    const double d0 = cross(t[0], t[1], t[2], t[3], u, v), d1 = cross(t[2], t[3], t[4], t[5], u, v),
                 d2 = cross(t[4], t[5], t[0], t[1], u, v);
    return (d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0);
}

// The steepest slope of ln Q in uv (the gradient of the linear interpolant)
// over the triangles around each vertex and its neighbours: a texel centre
// near a vertex lies in that two-ring.
std::vector<double> uv_gradients(const Baked& b) {
    std::vector<double> g(b.vertex_lnq.size(), 0.0);
    for (std::size_t t = 0; t < b.triangles.size() / 3; ++t) {
        const float* uv = &b.uvs[6 * t];
        const uint32_t* v = &b.triangles[3 * t];
        const double e1u = uv[2] - uv[0], e1v = uv[3] - uv[1], e2u = uv[4] - uv[0], e2v = uv[5] - uv[1];
        const double det = e1u * e2v - e1v * e2u;
        if (det == 0) continue;
        const double d1 = double(b.vertex_lnq[v[1]]) - b.vertex_lnq[v[0]], d2 = double(b.vertex_lnq[v[2]]) - b.vertex_lnq[v[0]];
        const double gu = (d1 * e2v - d2 * e1v) / det, gv = (e1u * d2 - e2u * d1) / det;
        for (int k = 0; k < 3; ++k) g[v[k]] = std::max(g[v[k]], std::hypot(gu, gv));
    }
    std::vector<double> ring = g;
    for (std::size_t t = 0; t < b.triangles.size() / 3; ++t)
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) ring[b.triangles[3 * t + i]] = std::max(ring[b.triangles[3 * t + i]], g[b.triangles[3 * t + j]]);
    return ring;
}

}  // namespace

TEST_CASE("spot's own uvs: the baked texture shows each vertex's value, seams agree, no gaps", "[atlas][shared]") {
    const std::string path = cpc_test::shared_mesh("spot.obj");
    if (path.empty()) {
        cpc_test::cannot_run("shared mesh spot.obj not found");
        return;
    }
    Baked b;
    const int res = 1024;
    bake(b, path, CPC_UV_MESH, res, 4.0);
    cpc_atlas_info info;
    cpc_atlas_info_init(&info);
    REQUIRE(cpc_atlas_get_info(b.atlas, &info) == CPC_SUCCESS);
    CHECK(info.generated == 0);
    CHECK(info.triangle_count == 5856);
    const std::vector<double> grad = uv_gradients(b);
    const double texel = 1.0 / res;

    SECTION("at each corner's uv the texel holds the vertex's value within one texel of interpolation") {
        std::size_t checked = 0;
        for (std::size_t t = 0; t < b.triangles.size() / 3; ++t)
            for (int k = 0; k < 3; ++k) {
                const double u = b.uvs[6 * t + 2 * k], v = b.uvs[6 * t + 2 * k + 1];
                const long i = texel_at(u, v, res);
                if (i < 0) continue;  // a few of spot's uvs lie just outside the square
                const uint32_t vert = b.triangles[3 * t + k];
                REQUIRE(b.coverage[i] == 2);
                // The texel centre is within sqrt(2)/2 texel of the corner.
                const double bound = grad[vert] * 0.75 * texel + 1e-5;
                REQUIRE(std::abs(b.texel_lnq[i] - b.vertex_lnq[vert]) <= bound);
                ++checked;
            }
        CHECK(checked > 17000);
    }

    SECTION("every texel whose centre lies in a triangle is covered") {
        for (std::size_t t = 0; t < b.triangles.size() / 3; ++t) {
            const float* uv = &b.uvs[6 * t];
            const double lo_u = std::min({uv[0], uv[2], uv[4]}), hi_u = std::max({uv[0], uv[2], uv[4]});
            const double lo_v = std::min({uv[1], uv[3], uv[5]}), hi_v = std::max({uv[1], uv[3], uv[5]});
            for (long y = std::max(0L, long((1 - hi_v) * res) - 1); y <= std::min(long(res) - 1, long((1 - lo_v) * res) + 1); ++y)
                for (long x = std::max(0L, long(lo_u * res) - 1); x <= std::min(long(res) - 1, long(hi_u * res) + 1); ++x) {
                    const double u = (x + 0.5) / res, v = 1 - (y + 0.5) / res;
                    if (inside_triangle(uv, u, v)) REQUIRE(b.coverage[std::size_t(y) * res + x] == 2);
                }
            // Even a triangle smaller than a texel covers the texel under its centroid.
            const long c = texel_at((uv[0] + uv[2] + uv[4]) / 3, (uv[1] + uv[3] + uv[5]) / 3, res);
            if (c >= 0) REQUIRE(b.coverage[c] == 2);
        }
    }

    SECTION("across each uv seam both sides show the same surface values") {
        // Edges whose two triangles give a shared vertex different uvs.
        std::map<std::pair<uint32_t, uint32_t>, std::vector<std::pair<std::size_t, int>>> edges;
        for (std::size_t t = 0; t < b.triangles.size() / 3; ++t)
            for (int k = 0; k < 3; ++k) {
                uint32_t a = b.triangles[3 * t + k], c = b.triangles[3 * t + (k + 1) % 3];
                edges[{std::min(a, c), std::max(a, c)}].push_back({t, k});
            }
        std::size_t seams = 0;
        for (const auto& [key, sides] : edges) {
            if (sides.size() != 2) continue;
            double mid[2][2];
            for (int s = 0; s < 2; ++s) {
                const std::size_t t = sides[s].first;
                const int k = sides[s].second, k2 = (k + 1) % 3, k3 = (k + 2) % 3;
                // The edge midpoint, moved a texel into its own triangle.
                const double mu = 0.5 * (b.uvs[6 * t + 2 * k] + b.uvs[6 * t + 2 * k2]);
                const double mv = 0.5 * (b.uvs[6 * t + 2 * k + 1] + b.uvs[6 * t + 2 * k2 + 1]);
                const double du = b.uvs[6 * t + 2 * k3] - mu, dv = b.uvs[6 * t + 2 * k3 + 1] - mv;
                const double len = std::hypot(du, dv);
                mid[s][0] = mu + (len > 0 ? du / len * texel : 0);
                mid[s][1] = mv + (len > 0 ? dv / len * texel : 0);
            }
            if (std::hypot(mid[0][0] - mid[1][0], mid[0][1] - mid[1][1]) < 4 * texel) continue;  // not a seam
            const long i0 = texel_at(mid[0][0], mid[0][1], res), i1 = texel_at(mid[1][0], mid[1][1], res);
            if (i0 < 0 || i1 < 0) continue;
            ++seams;
            // Both texels lie within about two texels of the same edge midpoint.
            const double bound = std::max(grad[key.first], grad[key.second]) * 2.5 * texel + 1e-5;
            REQUIRE(std::abs(b.texel_lnq[i0] - b.texel_lnq[i1]) <= bound);
        }
        CHECK(seams > 50);
    }

    SECTION("gutters: every texel within 16 of a covered one is filled") {
        std::vector<int> ring(b.coverage.size(), 1 << 20);
        std::vector<std::size_t> frontier;
        for (std::size_t i = 0; i < b.coverage.size(); ++i)
            if (b.coverage[i] == 2) ring[i] = 0, frontier.push_back(i);
        for (int r = 1; r <= 16; ++r) {
            std::vector<std::size_t> next;
            for (std::size_t i : frontier) {
                const long x = long(i % res), y = long(i / res);
                for (long dy = -1; dy <= 1; ++dy)
                    for (long dx = -1; dx <= 1; ++dx) {
                        const long nx = x + dx, ny = y + dy;
                        if (nx < 0 || ny < 0 || nx >= res || ny >= res) continue;
                        const std::size_t j = std::size_t(ny) * res + nx;
                        if (ring[j] > r) ring[j] = r, next.push_back(j);
                    }
            }
            frontier.swap(next);
        }
        std::size_t gutter = 0;
        for (std::size_t i = 0; i < ring.size(); ++i) {
            REQUIRE(std::isfinite(b.texel_lnq[i]));
            if (ring[i] >= 1 && ring[i] <= 16) {
                REQUIRE(b.coverage[i] == 1);
                ++gutter;
            }
        }
        cpc_image_info ii;
        cpc_image_info_init(&ii);
        REQUIRE(cpc_image_get_info(b.image, &ii) == CPC_SUCCESS);
        CHECK(ii.gutter_texels == gutter);
    }
}

TEST_CASE("the EXR atlas reads back through OpenEXR with its channels, size and values", "[atlas][exr]") {
    Baked b;
    const int res = 256;
    bake(b, "", CPC_UV_AUTO, res, 2.0);
    const std::string dir = cpc_test::temp_dir("atlas-exr");
    cpc_exr_options eo;
    cpc_exr_options_init(&eo);
    CHECK(eo.channels == CPC_EXR_Q);
    eo.channels = CPC_EXR_Q | CPC_EXR_LNQ | CPC_EXR_RGB;
    const std::string path = dir + "/t.exr";
    REQUIRE(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_SUCCESS);
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    REQUIRE(dw.max.x - dw.min.x + 1 == res);
    REQUIRE(dw.max.y - dw.min.y + 1 == res);
    CHECK(file.header().compression() == Imf::ZIP_COMPRESSION);
    std::vector<std::string> names;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) names.push_back(it.name());
    CHECK(names == std::vector<std::string>{"B", "G", "R", "Y", "lnq"});
    std::vector<float> y(std::size_t(res) * res), lnq(y.size()), r(y.size());
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), sizeof(float), sizeof(float) * res));
    fb.insert("lnq", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(lnq.data()), sizeof(float), sizeof(float) * res));
    fb.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(r.data()), sizeof(float), sizeof(float) * res));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    for (std::size_t i = 0; i < y.size(); ++i) {
        REQUIRE(lnq[i] == b.texel_lnq[i]);
        REQUIRE(y[i] == Approx(std::exp(double(b.texel_lnq[i]))).epsilon(1e-6));
        REQUIRE(r[i] >= 0.0f);
        REQUIRE(r[i] <= 1.0f);
    }
    SECTION("half floats on request") {
        eo.half = 1;
        eo.channels = CPC_EXR_Q;
        REQUIRE(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_SUCCESS);
        Imf::InputFile half(path.c_str());
        CHECK(half.header().channels().findChannel("Y")->type == Imf::HALF);
        CHECK(half.header().channels().findChannel("lnq") == nullptr);
    }
    SECTION("compression: automatic where it pays, either kind on request, the same values") {
        CHECK(eo.compression == CPC_EXR_COMPRESSION_AUTO);
        struct Case {
            int32_t channels, half, compression;
            Imf::Compression expected;
        };
        const Case cases[] = {
            {CPC_EXR_Q, 0, CPC_EXR_COMPRESSION_AUTO, Imf::NO_COMPRESSION},  // float Q: its low bytes are noise
            {CPC_EXR_Q | CPC_EXR_LNQ, 0, CPC_EXR_COMPRESSION_AUTO, Imf::NO_COMPRESSION},
            {CPC_EXR_Q, 1, CPC_EXR_COMPRESSION_AUTO, Imf::ZIP_COMPRESSION},
            {CPC_EXR_RGB, 0, CPC_EXR_COMPRESSION_AUTO, Imf::ZIP_COMPRESSION},
            {CPC_EXR_Q, 0, CPC_EXR_COMPRESSION_ZIP, Imf::ZIP_COMPRESSION},
            {CPC_EXR_Q | CPC_EXR_RGB, 1, CPC_EXR_COMPRESSION_NONE, Imf::NO_COMPRESSION},
        };
        for (const Case& c : cases) {
            INFO("channels " << c.channels << " half " << c.half << " compression " << c.compression);
            eo.channels = c.channels, eo.half = c.half, eo.compression = c.compression;
            REQUIRE(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_SUCCESS);
            Imf::InputFile in(path.c_str());
            CHECK(in.header().compression() == c.expected);
            if (c.channels != CPC_EXR_Q || c.half) continue;
            std::vector<float> q(y.size());
            Imf::FrameBuffer frame;
            frame.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(q.data()), sizeof(float), sizeof(float) * res));
            in.setFrameBuffer(frame);
            in.readPixels(dw.min.y, dw.max.y);
            CHECK(q == y);  // float Q alike stored or zipped
        }
        for (int32_t bad : {-1, 3, 99}) {
            eo.compression = bad;
            CHECK(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_ERROR_INVALID_PARAMETER);
            CHECK_THAT(cpc_last_error(), Catch::Contains("compression"));
            CHECK(cpc_image_write_exr_rgb(b.image, b.image, b.image, path.c_str(), &eo) == CPC_ERROR_INVALID_PARAMETER);
        }
        // A caller built before the field: its size stops short of it, so AUTO holds whatever lies there.
        eo.channels = CPC_EXR_Q, eo.half = 0, eo.compression = 99;
        eo.size = offsetof(cpc_exr_options, compression);
        REQUIRE(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_SUCCESS);
        CHECK(Imf::InputFile(path.c_str()).header().compression() == Imf::NO_COMPRESSION);
        // Three images as R G B (their Q): AUTO zips half floats only.
        cpc_exr_options_init(&eo);
        for (int32_t half : {0, 1})
            for (int32_t compression : {CPC_EXR_COMPRESSION_AUTO, CPC_EXR_COMPRESSION_NONE, CPC_EXR_COMPRESSION_ZIP}) {
                INFO("rgb, half " << half << ", compression " << compression);
                eo.half = half, eo.compression = compression;
                REQUIRE(cpc_image_write_exr_rgb(b.image, b.image, b.image, path.c_str(), &eo) == CPC_SUCCESS);
                const bool zip = compression == CPC_EXR_COMPRESSION_ZIP || (compression == CPC_EXR_COMPRESSION_AUTO && half);
                CHECK(Imf::InputFile(path.c_str()).header().compression() ==
                      (zip ? Imf::ZIP_COMPRESSION : Imf::NO_COMPRESSION));
            }
    }
    SECTION("bad options and unwritable paths are refused, leaving nothing") {
        eo.channels = 0;
        CHECK(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_ERROR_INVALID_PARAMETER);
        cpc_exr_options_init(&eo);
        CHECK(cpc_image_write_exr(b.image, (dir + "/no/such/dir/t.exr").c_str(), &eo) == CPC_ERROR_FILE_WRITE);
        CHECK(!std::filesystem::exists(dir + "/no"));
        // A disk that fills halfway: every output refused, the files already there intact.
        const std::string obj = dir + "/t.obj", ply = dir + "/t.ply", png = dir + "/t.png";
        REQUIRE(cpc_atlas_write_obj(b.atlas, obj.c_str(), "t.exr") == CPC_SUCCESS);
        REQUIRE(cpc_atlas_write_ply(b.atlas, b.field, ply.c_str(), nullptr) == CPC_SUCCESS);
        REQUIRE(cpc_image_write_preview(b.image, b.atlas, png.c_str(), nullptr) == CPC_SUCCESS);
        std::map<std::string, std::uintmax_t> sizes;
        for (const std::string& f : {path, obj, ply, png}) sizes[f] = std::filesystem::file_size(f);
        {
            cpc_test::FileSizeLimit full(2048);
            CHECK(cpc_image_write_exr(b.image, path.c_str(), &eo) == CPC_ERROR_FILE_WRITE);
            CHECK(cpc_atlas_write_obj(b.atlas, obj.c_str(), "t.exr") == CPC_ERROR_FILE_WRITE);
            CHECK(cpc_atlas_write_ply(b.atlas, b.field, ply.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
            CHECK(cpc_image_write_preview(b.image, b.atlas, png.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        }
        for (const auto& [f, size] : sizes) CHECK(std::filesystem::file_size(f) == size);
        for (const auto& e : std::filesystem::directory_iterator(dir))
            CHECK(e.path().filename().string()[0] != '.');  // no temporary files left
    }
}

TEST_CASE("atlas and bake options are checked, and misuse is refused", "[atlas]") {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr, other = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 2, &mesh) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 2, &other) == CPC_SUCCESS);
    cpc_atlas atlas = nullptr;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    CHECK(ao.resolution == 2048);
    CHECK(ao.gutter == 16);
    ao.resolution = 8;
    CHECK(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(std::string(cpc_context_last_error(ctx)).find("resolution") != std::string::npos);
    ao.resolution = 1 << 20;
    CHECK(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_ERROR_INVALID_PARAMETER);
    cpc_atlas_options_init(&ao);
    ao.uv_source = CPC_UV_MESH;  // an icosphere has no uvs
    CHECK(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(std::string(cpc_context_last_error(ctx)).find("no uvs") != std::string::npos);
    CHECK(atlas == nullptr);
    ao.uv_source = CPC_UV_AUTO;
    ao.resolution = 128;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_field field = nullptr;
    cpc_params p;
    cpc_params_init(&p);
    REQUIRE(cpc_field_synthesize(ctx, other, &p, &field) == CPC_SUCCESS);
    cpc_image image = nullptr;
    CHECK(cpc_image_bake(ctx, field, atlas, nullptr, &image) == CPC_ERROR_INVALID_PARAMETER);  // another mesh's field
    CHECK(image == nullptr);
    cpc_field_destroy(&field);
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_bake_options bo;
    cpc_bake_options_init(&bo);
    bo.mode = 7;
    CHECK(cpc_image_bake(ctx, field, atlas, &bo, &image) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_image_bake(ctx, field, atlas, nullptr, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    float small[4];
    CHECK(cpc_atlas_get_uvs(atlas, CPC_SCALAR_FLOAT32, small, 4) == CPC_ERROR_BUFFER_TOO_SMALL);
    cpc_field_destroy(&field);
    cpc_atlas_destroy(&atlas);
    CHECK(atlas == nullptr);
    cpc_mesh_destroy(&other);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

TEST_CASE("texel-mode bakes are cancellable and the same on any thread count", "[atlas][texel]") {
    auto run = [](int threads, std::vector<float>& out) {
        cpc_context_options co;
        cpc_context_options_init(&co);
        co.threads = threads;
        cpc_context ctx = nullptr;
        REQUIRE(cpc_context_create(&co, &ctx) == CPC_SUCCESS);
        cpc_mesh mesh = nullptr;
        REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 2, &mesh) == CPC_SUCCESS);
        cpc_params p;
        cpc_params_init(&p);
        p.l = 0.3;  // below the edge length: detail inside triangles
        cpc_field field = nullptr;
        REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
        cpc_atlas_options ao;
        cpc_atlas_options_init(&ao);
        ao.resolution = 256;
        cpc_atlas atlas = nullptr;
        REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
        cpc_bake_options bo;
        cpc_bake_options_init(&bo);
        bo.mode = CPC_BAKE_TEXEL;
        cpc_image image = nullptr;
        REQUIRE(cpc_image_bake(ctx, field, atlas, &bo, &image) == CPC_SUCCESS);
        out.resize(256 * 256);
        REQUIRE(cpc_image_get(image, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, out.data(), out.size()) == CPC_SUCCESS);
        cpc_image_destroy(&image);
        bo.progress = [](void*, double f) { return f > 0.1 ? 1 : 0; };
        CHECK(cpc_image_bake(ctx, field, atlas, &bo, &image) == CPC_ERROR_CANCELLED);
        CHECK(image == nullptr);
        cpc_atlas_destroy(&atlas);
        cpc_field_destroy(&field);
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    };
    std::vector<float> one, two;
    run(1, one);
    run(2, two);
    CHECK(one == two);
    for (float x : one) REQUIRE(std::isfinite(x));
}

TEST_CASE("caller meshes keep their per-corner uvs, seams included, in the atlas", "[atlas]") {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    // A unit square of two triangles whose second triangle sits elsewhere in uv: a seam along the diagonal.
    const float positions[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const uint32_t triangles[] = {0, 1, 2, 0, 2, 3};
    const double corner_uvs[] = {0.1, 0.1, 0.4, 0.1, 0.4, 0.4, 0.6, 0.6, 0.9, 0.9, 0.6, 0.9};
    cpc_mesh_desc d;
    cpc_mesh_desc_init(&d);
    d.positions = positions;
    d.vertex_count = 4;
    d.triangles = triangles;
    d.triangle_count = 2;
    d.corner_uvs = corner_uvs;
    d.corner_uv_type = CPC_SCALAR_FLOAT64;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create(ctx, &d, &mesh) == CPC_SUCCESS);
    cpc_mesh_info mi;
    cpc_mesh_info_init(&mi);
    REQUIRE(cpc_mesh_get_info(mesh, &mi) == CPC_SUCCESS);
    CHECK(mi.has_uvs == 1);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.uv_source = CPC_UV_MESH;
    ao.resolution = 64;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    double uvs[12];
    REQUIRE(cpc_atlas_get_uvs(atlas, CPC_SCALAR_FLOAT64, uvs, 12) == CPC_SUCCESS);
    for (int i = 0; i < 12; ++i) CHECK(uvs[i] == corner_uvs[i]);
    cpc_atlas_info info;
    cpc_atlas_info_init(&info);
    REQUIRE(cpc_atlas_get_info(atlas, &info) == CPC_SUCCESS);
    CHECK(info.generated == 0);
    // Two right triangles of 0.3 x 0.3 in uv: 0.09 of the square, to within their rims of texels.
    CHECK(info.efficiency == Approx(0.09).margin(0.01));
    cpc_atlas_destroy(&atlas);
    // A non-finite corner uv is refused.
    const double bad[] = {0.1, 0.1, 0.4, 0.1, 0.4, NAN, 0.6, 0.6, 0.9, 0.9, 0.6, 0.9};
    d.corner_uvs = bad;
    cpc_mesh other = nullptr;
    CHECK(cpc_mesh_create(ctx, &d, &other) == CPC_ERROR_NONFINITE_VALUE);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

namespace {

// The info of an atlas of the given triangles with the given corner uvs (float64, 6 per triangle).
cpc_atlas_info own_uv_atlas_info(const std::vector<float>& positions, const std::vector<uint32_t>& triangles,
                                 const std::vector<double>& corner_uvs, int32_t uv_source, int resolution) {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    cpc_mesh_desc d;
    cpc_mesh_desc_init(&d);
    d.positions = positions.data();
    d.vertex_count = positions.size() / 3;
    d.triangles = triangles.data();
    d.triangle_count = triangles.size() / 3;
    d.corner_uvs = corner_uvs.data();
    d.corner_uv_type = CPC_SCALAR_FLOAT64;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create(ctx, &d, &mesh) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.uv_source = uv_source;
    ao.resolution = resolution;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_atlas_info info;
    cpc_atlas_info_init(&info);
    REQUIRE(cpc_atlas_get_info(atlas, &info) == CPC_SUCCESS);
    cpc_atlas_destroy(&atlas);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    return info;
}

}  // namespace

TEST_CASE("a mesh's own uvs are checked: islands, mirrored islands and overlapping texels are reported", "[atlas]") {
    // Three unit squares side by side in space, each of two triangles.  In uv: the first square at
    // [0.1, 0.4]^2; the second mirrored (u reversed) at [0.6, 0.9] x [0.1, 0.4]; the third shifted by
    // 0.1 onto the first, so they overlap in a 0.2 x 0.3 strip.
    const std::vector<float> positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0, 3, 0, 0, 3, 1, 0, 2, 1, 0,
                                          4, 0, 0, 5, 0, 0, 5, 1, 0, 4, 1, 0};
    const std::vector<uint32_t> triangles = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 8, 9, 10, 8, 10, 11};
    const double a = 0.1, b = 0.4;
    const std::vector<double> corner_uvs = {a, a, b, a, b, b, a, a, b, b, a, b,
                                            0.9, a, 0.6, a, 0.6, b, 0.9, a, 0.6, b, 0.9, b,
                                            a + 0.1, a, b + 0.1, a, b + 0.1, b, a + 0.1, a, b + 0.1, b, a + 0.1, b};
    cpc_atlas_info info = own_uv_atlas_info(positions, triangles, corner_uvs, CPC_UV_MESH, 100);
    CHECK(info.generated == 0);
    CHECK(info.chart_count == 3);
    CHECK(info.mirrored_charts == 1);
    CHECK(info.flipped_triangles == 0);  // the mirrored island is one mirrored chart, not two flipped triangles
    // The strip [0.2, 0.4] x [0.1, 0.4] at 100 texels: 20 x 30 texel centres, give or take the rims.
    CHECK(info.overlapping_texels >= 19 * 29);
    CHECK(info.overlapping_texels <= 21 * 31);

    // Generated charts never overlap.
    info = own_uv_atlas_info(positions, triangles, corner_uvs, CPC_UV_GENERATE, 100);
    CHECK(info.generated == 1);
    CHECK(info.overlapping_texels == 0);
    CHECK(info.mirrored_charts == 0);
}

TEST_CASE("own uvs folded over a shared edge (a mirrored half, a projection) are two islands that overlap", "[atlas]") {
    // Two unit squares meeting at a right angle along the edge x = 0 (an open book), each of two
    // triangles.  Both map onto [0.1, 0.4]^2, folded over the spine's uvs, which they share: the
    // uvs join across the spine, as a mirrored half's do along its mirror line, yet the two pages
    // show one texture.
    const std::vector<float> positions = {0, 0, 0, 0, 1, 0, 1, 1, 0, 1, 0, 0, 0, 1, 1, 0, 0, 1};
    const std::vector<uint32_t> triangles = {0, 3, 2, 0, 2, 1, 0, 1, 4, 0, 4, 5};
    const double a = 0.1, b = 0.4;
    // Spine (vertices 0, 1) at u = a; each page's far edge at u = b.
    const std::vector<double> corner_uvs = {a, a, b, a, b, b, a, a, b, b, a, b,
                                            a, a, a, b, b, b, a, a, b, b, b, a};
    const cpc_atlas_info info = own_uv_atlas_info(positions, triangles, corner_uvs, CPC_UV_MESH, 100);
    CHECK(info.chart_count == 2);
    CHECK(info.mirrored_charts == 1);  // one page is the other's mirror image
    CHECK(info.flipped_triangles == 0);
    // The whole square [0.1, 0.4]^2 at 100 texels: 30 x 30 texel centres, give or take the rims.
    CHECK(info.overlapping_texels >= 29 * 29);
    CHECK(info.overlapping_texels <= 31 * 31);
}

TEST_CASE("one atlas shared by threads baking at once gives the images of one at a time", "[atlas][concurrency]") {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_torus(ctx, 1.0, 0.4, 48, 24, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 128;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    auto bake_one = [&](int32_t mode, std::vector<float>& out) {
        cpc_bake_options bo;
        cpc_bake_options_init(&bo);
        bo.mode = mode;
        cpc_image image = nullptr;
        if (cpc_image_bake(ctx, field, atlas, &bo, &image) != CPC_SUCCESS) return false;
        out.resize(128 * 128);
        const bool ok = cpc_image_get(image, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT32, out.data(), out.size()) == CPC_SUCCESS;
        cpc_image_destroy(&image);
        return ok;
    };
    std::vector<float> vertex_alone, texel_alone;
    REQUIRE(bake_one(CPC_BAKE_VERTEX, vertex_alone));
    REQUIRE(bake_one(CPC_BAKE_TEXEL, texel_alone));
    std::vector<float> results[4];
    bool ok[4] = {false, false, false, false};
    std::vector<std::thread> threads;
    for (int i = 0; i < 4; ++i)
        threads.emplace_back([&, i] { ok[i] = bake_one(i % 2 ? CPC_BAKE_TEXEL : CPC_BAKE_VERTEX, results[i]); });
    for (auto& t : threads) t.join();
    for (int i = 0; i < 4; ++i) {
        REQUIRE(ok[i]);
        CHECK(results[i] == (i % 2 ? texel_alone : vertex_alone));
    }
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

TEST_CASE("colour maps reach the PLY colours, the EXR's rgb and the preview", "[atlas][colormap]") {
    Baked b;
    bake(b, "", CPC_UV_AUTO, 128, 2.0);
    const std::string dir = cpc_test::temp_dir("colormap");
    cpc_ply_options po;
    cpc_ply_options_init(&po);
    CHECK(po.colormap == nullptr);
    po.colormap = "grey";
    REQUIRE(cpc_field_write_ply(b.field, (dir + "/g.ply").c_str(), &po) == CPC_SUCCESS);
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/g.ply");
    // Grey: equal channels, brighter with ln Q.
    std::vector<std::pair<double, double>> by_value;
    for (const auto& row : ply.vertex_values) {
        REQUIRE(row[5] == row[6]);
        REQUIRE(row[6] == row[7]);
        by_value.push_back({row[4], row[5]});
    }
    std::sort(by_value.begin(), by_value.end());
    for (std::size_t i = 1; i < by_value.size(); ++i) REQUIRE(by_value[i].second >= by_value[i - 1].second);
    po.colormap = "plaid";
    CHECK(cpc_field_write_ply(b.field, (dir + "/x.ply").c_str(), &po) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("flame"));
    CHECK(!std::filesystem::exists(dir + "/x.ply"));
    cpc_exr_options eo;
    cpc_exr_options_init(&eo);
    eo.channels = CPC_EXR_RGB;
    eo.colormap = "#000000,#0000ff";
    REQUIRE(cpc_image_write_exr(b.image, (dir + "/c.exr").c_str(), &eo) == CPC_SUCCESS);
    Imf::InputFile file((dir + "/c.exr").c_str());
    std::vector<float> red(128 * 128), blue(red.size());
    Imf::FrameBuffer fb;
    fb.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(red.data()), sizeof(float), sizeof(float) * 128));
    fb.insert("B", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(blue.data()), sizeof(float), sizeof(float) * 128));
    file.setFrameBuffer(fb);
    file.readPixels(0, 127);
    CHECK(*std::max_element(red.begin(), red.end()) == 0.0f);  // black to blue: no red anywhere
    CHECK(*std::max_element(blue.begin(), blue.end()) == Approx(1.0f));
    cpc_preview_options vo;
    cpc_preview_options_init(&vo);
    vo.colormap = "sea";
    vo.view_size = 64;
    CHECK(cpc_image_write_preview(b.image, b.atlas, (dir + "/p.png").c_str(), &vo) == CPC_SUCCESS);
    vo.colormap = "#zz0000,#000000";
    CHECK(cpc_image_write_preview(b.image, b.atlas, (dir + "/q.png").c_str(), &vo) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("correlated channels: each a texture of the parameters, correlated as asked", "[atlas][channels]") {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_grid(ctx, 1.0, 1.0, 80, 80, 0.2, 1, 9u, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.L = 0.1;
    p.L_unit = CPC_UNIT_ABSOLUTE;
    const size_t n = 81 * 81;
    auto pearson = [](const std::vector<double>& a, const std::vector<double>& b) {
        double ma = 0, mb = 0;
        for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
        ma /= double(a.size()), mb /= double(b.size());
        double sab = 0, saa = 0, sbb = 0;
        for (size_t i = 0; i < a.size(); ++i)
            sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
        return sab / std::sqrt(saa * sbb);
    };
    for (double rho : {0.0, 0.4, 1.0}) {
        INFO("correlation " << rho);
        std::vector<double> r01, r12;
        for (uint64_t seed = 1; seed <= 16; ++seed) {
            p.seed = seed;
            cpc_field f[3] = {nullptr, nullptr, nullptr};
            REQUIRE(cpc_field_synthesize_channels(ctx, mesh, &p, rho, 3, f) == CPC_SUCCESS);
            std::vector<double> x[3];
            for (int k = 0; k < 3; ++k) {
                x[k].resize(n);
                REQUIRE(cpc_field_get(f[k], CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, x[k].data(), n) == CPC_SUCCESS);
                cpc_field_destroy(&f[k]);
            }
            r01.push_back(pearson(x[0], x[1]));
            r12.push_back(pearson(x[1], x[2]));
        }
        for (const auto* r : {&r01, &r12}) {
            double mean = 0, var = 0;
            for (double v : *r) mean += v;
            mean /= double(r->size());
            for (double v : *r) var += (v - mean) * (v - mean);
            const double se = std::sqrt(var / double(r->size() - 1) / double(r->size()));
            INFO("measured " << mean << " +- " << se);
            if (rho == 1.0)
                CHECK(mean == Approx(1.0));
            else
                CHECK(std::abs(mean - rho) < 4 * se + 1e-9);
        }
    }
    cpc_field f[3] = {nullptr, nullptr, nullptr};
    CHECK(cpc_field_synthesize_channels(ctx, mesh, &p, 1.5, 3, f) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_field_synthesize_channels(ctx, mesh, &p, 0.5, 0, f) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(f[0] == nullptr);
    // Baked and written as one colour EXR; texel bakes sum the channel's cascades.
    REQUIRE(cpc_field_synthesize_channels(ctx, mesh, &p, 0.5, 3, f) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 64;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_bake_options bo;
    cpc_bake_options_init(&bo);
    bo.mode = CPC_BAKE_TEXEL;
    cpc_image im[3] = {nullptr, nullptr, nullptr};
    for (int k = 0; k < 3; ++k) REQUIRE(cpc_image_bake(ctx, f[k], atlas, &bo, &im[k]) == CPC_SUCCESS);
    const std::string dir = cpc_test::temp_dir("channels");
    REQUIRE(cpc_image_write_exr_rgb(im[0], im[1], im[2], (dir + "/rgb.exr").c_str(), nullptr) == CPC_SUCCESS);
    Imf::InputFile file((dir + "/rgb.exr").c_str());
    std::vector<std::string> names;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) names.push_back(it.name());
    CHECK(names == std::vector<std::string>{"B", "G", "R"});
    REQUIRE(cpc_image_write_preview_rgb(im[0], im[1], im[2], atlas, (dir + "/rgb.png").c_str(), nullptr) == CPC_SUCCESS);
    for (int k = 0; k < 3; ++k) {
        cpc_image_destroy(&im[k]);
        cpc_field_destroy(&f[k]);
    }
    cpc_atlas_destroy(&atlas);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

TEST_CASE("cpc_atlas_create reports progress while it builds and, cancelled part way, returns CANCELLED and no atlas",
          "[atlas][cancel]") {
    cpc_context ctx = nullptr;
    REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 4, &mesh) == CPC_SUCCESS);  // 5,120 faces
    struct Log {
        std::vector<double> seen;
        double cancel_at = 2;  // never
    } log;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 512;
    ao.progress = [](void* user, double f) {
        Log& l = *static_cast<Log*>(user);
        l.seen.push_back(f);
        return f >= l.cancel_at ? 1 : 0;
    };
    ao.progress_user = &log;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_atlas_destroy(&atlas);
    REQUIRE(log.seen.size() >= 2);
    CHECK(log.seen.front() == 0.0);
    CHECK(log.seen.back() == 1.0);
    for (size_t i = 1; i < log.seen.size(); ++i) REQUIRE(log.seen[i] >= log.seen[i - 1]);
    // Charts are 80% of the work, their packing 0.8 * [0.3, 0.9); the texel map the last 20%.
    const auto reports_in = [&](double from, double to) {
        return std::count_if(log.seen.begin(), log.seen.end(), [&](double f) { return f > from && f < to; });
    };
    CHECK(reports_in(0.0, 0.8) >= 20);
    CHECK(reports_in(0.8, 1.0) >= 1);

    for (const double at : {0.5, 0.9}) {  // packing; the texel map
        INFO("cancelled at " << at);
        log = Log{};
        log.cancel_at = at;
        CHECK(cpc_atlas_create(ctx, mesh, &ao, &atlas) == CPC_ERROR_CANCELLED);
        CHECK(atlas == nullptr);
        CHECK(std::string(cpc_context_last_error(ctx)).find("cancelled") != std::string::npos);
        REQUIRE(!log.seen.empty());
        CHECK(log.seen.back() >= at);
        CHECK(log.seen.back() < 1.0);  // stopped where it was asked, not at the end
    }
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

TEST_CASE("cpc_image_write_preview reports progress while it renders and, cancelled part way, returns CANCELLED and "
          "writes no file",
          "[atlas][cancel][preview]") {
    Baked b;
    bake(b, "", CPC_UV_AUTO, 128, 2.0);
    const std::string dir = cpc_test::temp_dir("preview-cancel");
    const std::string png = dir + "/p.png";
    struct Log {
        std::vector<double> seen;
        double cancel_at = 2;  // never
    } log;
    cpc_preview_options vo;
    cpc_preview_options_init(&vo);
    CHECK(vo.progress == nullptr);
    vo.view_size = 256;
    vo.views = 4;
    vo.progress = [](void* user, double f) {
        Log& l = *static_cast<Log*>(user);
        l.seen.push_back(f);
        return f >= l.cancel_at ? 1 : 0;
    };
    vo.progress_user = &log;
    REQUIRE(cpc_image_write_preview(b.image, b.atlas, png.c_str(), &vo) == CPC_SUCCESS);
    REQUIRE(std::filesystem::exists(png));
    REQUIRE(log.seen.size() >= 4);  // at least each view's end
    CHECK(log.seen.back() == 1.0);
    for (size_t i = 1; i < log.seen.size(); ++i) REQUIRE(log.seen[i] >= log.seen[i - 1]);
    for (const double f : log.seen) REQUIRE((f >= 0.0 && f <= 1.0));
    std::filesystem::remove(png);

    log = Log{};
    log.cancel_at = 0.5;  // in the third of four views
    CHECK(cpc_image_write_preview(b.image, b.atlas, png.c_str(), &vo) == CPC_ERROR_CANCELLED);
    CHECK(std::string(cpc_last_error()).find("cancelled") != std::string::npos);
    REQUIRE(!log.seen.empty());
    CHECK(log.seen.back() >= 0.5);
    CHECK(log.seen.back() < 1.0);  // stopped there, not at the end
    CHECK(!std::filesystem::exists(png));
    for (const auto& e : std::filesystem::directory_iterator(dir)) FAIL("left behind: " << e.path());
}
