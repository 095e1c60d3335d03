// SPDX-License-Identifier: Apache-2.0
// The public C API as a user sees it, through libcpc.so: handles, ownership,
// size-first structs, result codes and messages, and every misuse.
#include <catch2/catch.hpp>

#include <cpc.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <sys/stat.h>

#include "support.hpp"

namespace {

struct Context {
    cpc_context ctx = nullptr;
    Context() { REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS); }
    ~Context() { cpc_context_destroy(&ctx); }
};

const float kSquare[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
const uint32_t kSquareTris[] = {0, 1, 2, 0, 2, 3};

cpc_mesh_desc square_desc() {
    cpc_mesh_desc d;
    cpc_mesh_desc_init(&d);
    d.positions = kSquare;
    d.vertex_count = 4;
    d.triangles = kSquareTris;
    d.triangle_count = 2;
    return d;
}

std::string last(cpc_context ctx) { return cpc_context_last_error(ctx); }

std::string slurp_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_CASE("versions of header and library agree", "[api]") {
    CHECK(cpc_version_number() == CPC_VERSION_NUMBER);
    const std::string v = cpc_version_string();
    CHECK(v == std::to_string(CPC_VERSION_MAJOR) + "." + std::to_string(CPC_VERSION_MINOR) + "." +
                   std::to_string(CPC_VERSION_PATCH));
}

TEST_CASE("result codes have names and messages, with a fallback for unknown codes", "[api]") {
    CHECK(std::string(cpc_result_name(CPC_SUCCESS)) == "CPC_SUCCESS");
    CHECK(std::string(cpc_result_name(CPC_ERROR_EMPTY_MESH)) == "CPC_ERROR_EMPTY_MESH");
    CHECK(std::string(cpc_result_name(CPC_ERROR_INTERNAL)) == "CPC_ERROR_INTERNAL");
    for (cpc_result r = CPC_SUCCESS; r <= CPC_ERROR_INTERNAL; ++r) {
        CHECK(std::string(cpc_result_name(r)).rfind("CPC_", 0) == 0);
        CHECK(std::strlen(cpc_result_message(r)) > 4);
    }
    for (cpc_result r : {-1, CPC_ERROR_INTERNAL + 1, 1 << 30}) {
        CHECK(std::string(cpc_result_name(r)) == "CPC_ERROR_UNKNOWN");
        CHECK(std::string(cpc_result_message(r)) == "unknown result code");
    }
}

TEST_CASE("codes are pinned: released values never change", "[api]") {
    CHECK(CPC_ERROR_NULL_ARGUMENT == 1);
    CHECK(CPC_ERROR_INVALID_PARAMETER == 3);
    CHECK(CPC_ERROR_FILE_WRITE == 10);
    CHECK(CPC_ERROR_CANCELLED == 12);
    CHECK(CPC_ERROR_INTERNAL == 18);
    CHECK(sizeof(cpc_result) == 4);
}

TEST_CASE("public struct sizes are pinned (LP64)", "[api][abi]") {
    // A change here is an ABI change: append fields only, and update tests/abi with it.
    CHECK(sizeof(cpc_context_options) == 56);
    CHECK(sizeof(cpc_mesh_desc) == 96);
    CHECK(sizeof(cpc_mesh_info) == 152);
    CHECK(sizeof(cpc_params) == 256);
    CHECK(sizeof(cpc_field_stats) == 40);
    CHECK(sizeof(cpc_field_report) == 136);
    CHECK(sizeof(cpc_ply_options) == 40);
    CHECK(sizeof(cpc_device_info) == 656);
    CHECK(sizeof(cpc_theory) == 72);
    CHECK(sizeof(cpc_atlas_options) == 48);
    CHECK(sizeof(cpc_atlas_info) == 112);
    CHECK(sizeof(cpc_bake_options) == 32);
    CHECK(sizeof(cpc_image_info) == 64);
    CHECK(sizeof(cpc_exr_options) == 48);
    CHECK(offsetof(cpc_exr_options, compression) == 40);  // appended
    CHECK(sizeof(cpc_preview_options) == 72);
    CHECK(sizeof(cpc_map_desc) == 64);
    CHECK(sizeof(cpc_block_desc) == 24);
    CHECK(sizeof(cpc_block_info) == 64);
    CHECK(sizeof(cpc_displace_options) == 24);
    CHECK(sizeof(cpc_color_options) == 32);
    CHECK(sizeof(cpc_gltf_options) == 32);
    CHECK(sizeof(cpc_png_options) == 32);
    CHECK(sizeof(cpc_fit_options) == 56);
    CHECK(sizeof(cpc_fit_report) == 1976);
    CHECK(sizeof(cpc_fit_value) == 16);
    CHECK(sizeof(cpc_image_read_options) == 24);
    CHECK(offsetof(cpc_params, size) == 0);
    CHECK(offsetof(cpc_params, seed) == 120);
}

TEST_CASE("NULL handles and outputs are refused with NULL_ARGUMENT", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_params params;
    cpc_params_init(&params);
    CHECK(cpc_context_create(nullptr, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_mesh_create_icosphere(nullptr, 1, 1, &mesh) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_mesh_create_icosphere(c.ctx, 1, 1, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_mesh_load(c.ctx, nullptr, &mesh) == CPC_ERROR_NULL_ARGUMENT);
    CHECK_THAT(last(c.ctx), Catch::Contains("path"));
    CHECK(cpc_field_synthesize(c.ctx, nullptr, &params, &field) == CPC_ERROR_NULL_ARGUMENT);
    CHECK_THAT(last(c.ctx), Catch::Contains("mesh"));
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 2, &mesh) == CPC_SUCCESS);
    CHECK(cpc_field_synthesize(c.ctx, mesh, nullptr, &field) == CPC_ERROR_NULL_ARGUMENT);
    CHECK_THAT(last(c.ctx), Catch::Contains("params"));
    CHECK(cpc_field_synthesize(c.ctx, mesh, &params, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_field_get(nullptr, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, &params, 1) == CPC_ERROR_NULL_ARGUMENT);
    CHECK_THAT(last(nullptr), Catch::Contains("field"));
    CHECK(cpc_mesh_get_info(mesh, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_context_destroy(nullptr) == CPC_ERROR_NULL_ARGUMENT);
    // Destroying a NULL handle is a no-op.
    cpc_field none = nullptr;
    CHECK(cpc_field_destroy(&none) == CPC_SUCCESS);
    cpc_mesh_destroy(&mesh);
    CHECK(mesh == nullptr);
}

namespace {

// An _init must set the size of the struct the caller compiled, give the documented
// defaults (checked where each struct is used) and refuse NULL.
template <class T>
void check_init(cpc_result (*init)(T*)) {
    T s;
    std::memset(&s, 0xab, sizeof s);
    REQUIRE(init(&s) == CPC_SUCCESS);
    CHECK(s.size == sizeof(T));
    CHECK(init(nullptr) == CPC_ERROR_NULL_ARGUMENT);
}

}  // namespace

TEST_CASE("every _init sets its struct's size and refuses NULL", "[api]") {
    check_init(cpc_context_options_init);
    check_init(cpc_device_info_init);
    check_init(cpc_mesh_desc_init);
    check_init(cpc_image_read_options_init);
    check_init(cpc_mesh_info_init);
    check_init(cpc_map_desc_init);
    check_init(cpc_params_init);
    check_init(cpc_theory_init);
    check_init(cpc_field_stats_init);
    check_init(cpc_field_report_init);
    check_init(cpc_displace_options_init);
    check_init(cpc_color_options_init);
    check_init(cpc_ply_options_init);
    check_init(cpc_gltf_options_init);
    check_init(cpc_atlas_options_init);
    check_init(cpc_atlas_info_init);
    check_init(cpc_bake_options_init);
    check_init(cpc_image_info_init);
    check_init(cpc_exr_options_init);
    check_init(cpc_preview_options_init);
    check_init(cpc_png_options_init);
    check_init(cpc_fit_options_init);
    check_init(cpc_fit_report_init);
    check_init(cpc_block_desc_init);
    check_init(cpc_block_info_init);
    cpc_field_report report;
    REQUIRE(cpc_field_report_init(&report) == CPC_SUCCESS);
    CHECK(std::string(report.engine).empty());  // a string, never NULL
    cpc_block_desc block;
    REQUIRE(cpc_block_desc_init(&block) == CPC_SUCCESS);
    CHECK(block.count == 1);
}

TEST_CASE("info structs on every handle are written only as far as the caller's size reaches", "[api]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 2, &mesh) == CPC_SUCCESS);
    cpc_params params;
    cpc_params_init(&params);
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &params, &field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 64;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(c.ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_image image = nullptr;
    REQUIRE(cpc_image_bake(c.ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);
    // Each answer cut after its first field: that field written, the next byte untouched.
    auto first_field_only = [](auto* out, size_t end, auto get) {
        std::memset(static_cast<void*>(out), 0xab, sizeof *out);
        out->size = end;
        REQUIRE(get(out) == CPC_SUCCESS);
        CHECK(out->size == end);
        unsigned char next;
        std::memcpy(&next, reinterpret_cast<unsigned char*>(out) + end, 1);
        CHECK(next == 0xab);
    };
    cpc_atlas_info ai;
    first_field_only(&ai, offsetof(cpc_atlas_info, generated), [&](cpc_atlas_info* i) { return cpc_atlas_get_info(atlas, i); });
    CHECK(ai.resolution == 64);
    cpc_image_info ii;
    first_field_only(&ii, offsetof(cpc_image_info, height), [&](cpc_image_info* i) { return cpc_image_get_info(image, i); });
    CHECK(ii.width == 64);
    cpc_field_report fr;
    first_field_only(&fr, offsetof(cpc_field_report, L), [&](cpc_field_report* r) { return cpc_field_get_report(field, r); });
    CHECK(fr.l > 0);
    cpc_block_info bi;
    first_field_only(&bi, offsetof(cpc_block_info, index), [&](cpc_block_info* i) { return cpc_mesh_get_block_info(mesh, i); });
    CHECK(bi.is_block == 0);
    cpc_field_stats fs;
    first_field_only(&fs, offsetof(cpc_field_stats, max), [&](cpc_field_stats* s) { return cpc_field_get_stats(field, CPC_QUANTITY_LNQ, s); });
    CHECK(fs.min < 0);
    // A NULL handle is refused before the struct is looked at.
    cpc_atlas_info_init(&ai);
    CHECK(cpc_atlas_get_info(nullptr, &ai) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_image_get_info(nullptr, &ii) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_field_get_report(nullptr, &fr) == CPC_ERROR_NULL_ARGUMENT);
    cpc_image_destroy(&image);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("a struct whose size was not set is refused with STRUCT_SIZE", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 2, &mesh) == CPC_SUCCESS);
    cpc_params params;
    cpc_params_init(&params);
    params.size = 0;
    cpc_field field = nullptr;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &params, &field) == CPC_ERROR_STRUCT_SIZE);
    CHECK_THAT(last(c.ctx), Catch::Contains("params->size"));
    params.size = size_t(1) << 40;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &params, &field) == CPC_ERROR_STRUCT_SIZE);
    cpc_mesh_info info;
    std::memset(&info, 0, sizeof info);
    CHECK(cpc_mesh_get_info(mesh, &info) == CPC_ERROR_STRUCT_SIZE);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("structs are read only as far as the caller's size reaches", "[api]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 3, &mesh) == CPC_SUCCESS);
    // An older caller whose params end before `c`: everything after gets defaults.
    cpc_params params;
    cpc_params_init(&params);
    params.c = 50.0;  // beyond the caller's size: must be ignored
    params.seed = 99;  // likewise
    params.size = offsetof(cpc_params, c);
    cpc_field short_field = nullptr, default_field = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &params, &short_field) == CPC_SUCCESS);
    cpc_params defaults;
    cpc_params_init(&defaults);
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &defaults, &default_field) == CPC_SUCCESS);
    cpc_field_report a, b;
    cpc_field_report_init(&a);
    cpc_field_report_init(&b);
    cpc_field_get_report(short_field, &a);
    cpc_field_get_report(default_field, &b);
    CHECK(a.c == 1.0);
    CHECK(a.multipliers == b.multipliers);
    // An output struct with a smaller size is filled only that far.
    cpc_mesh_info info;
    std::memset(&info, 0xab, sizeof info);
    info.size = offsetof(cpc_mesh_info, triangle_count);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    CHECK(info.vertex_count == 642);
    unsigned char tail;
    std::memcpy(&tail, reinterpret_cast<unsigned char*>(&info) + offsetof(cpc_mesh_info, triangle_count), 1);
    CHECK(tail == 0xab);
    cpc_field_destroy(&short_field);
    cpc_field_destroy(&default_field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("caller arrays: float and double, strides, copies", "[api][mesh]") {
    Context c;
    SECTION("packed floats") {
        cpc_mesh_desc d = square_desc();
        cpc_mesh mesh = nullptr;
        REQUIRE(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_SUCCESS);
        cpc_mesh_info info;
        cpc_mesh_info_init(&info);
        REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
        CHECK(info.vertex_count == 4);
        CHECK(info.triangle_count == 2);
        CHECK(info.edge_count == 5);
        CHECK(info.boundary_edge_count == 4);
        CHECK(info.area == Approx(1.0));
        CHECK(info.has_uvs == 0);
        cpc_mesh_destroy(&mesh);
    }
    SECTION("interleaved doubles with a stride, and uvs") {
        struct Vertex {
            double p[3];
            double n[3];
            float uv[2];
        };
        std::vector<Vertex> v(4);
        for (int i = 0; i < 4; ++i) {
            for (int k = 0; k < 3; ++k) v[i].p[k] = 2.0 * kSquare[3 * i + k], v[i].n[k] = NAN;
            v[i].uv[0] = kSquare[3 * i], v[i].uv[1] = kSquare[3 * i + 1];
        }
        cpc_mesh_desc d = square_desc();
        d.positions = v.data();
        d.position_type = CPC_SCALAR_FLOAT64;
        d.position_stride = sizeof(Vertex);
        d.uvs = &v[0].uv;
        d.uv_stride = sizeof(Vertex);
        cpc_mesh mesh = nullptr;
        REQUIRE(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_SUCCESS);
        v.clear();  // the mesh holds a copy
        cpc_mesh_info info;
        cpc_mesh_info_init(&info);
        REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
        CHECK(info.area == Approx(4.0));
        CHECK(info.has_uvs == 1);
        CHECK(info.bbox_diagonal == Approx(std::sqrt(8.0)));
        cpc_mesh_destroy(&mesh);
    }
    SECTION("a stride smaller than one vertex is refused") {
        cpc_mesh_desc d = square_desc();
        d.position_stride = 8;
        cpc_mesh mesh = nullptr;
        CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_INVALID_PARAMETER);
        CHECK_THAT(last(c.ctx), Catch::Contains("stride"));
        CHECK(mesh == nullptr);
        d = square_desc();
        d.position_type = 7;
        CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_INVALID_PARAMETER);
    }
}

TEST_CASE("bad meshes get their own codes and messages naming the problem", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    cpc_mesh_desc d = square_desc();
    d.vertex_count = 0;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_EMPTY_MESH);
    CHECK_THAT(last(c.ctx), Catch::Contains("vertex_count"));
    d = square_desc();
    d.triangle_count = 0;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_EMPTY_MESH);
    float nan_square[12];
    std::memcpy(nan_square, kSquare, sizeof nan_square);
    nan_square[7] = NAN;
    d = square_desc();
    d.positions = nan_square;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_NONFINITE_VALUE);
    CHECK_THAT(last(c.ctx), Catch::Contains("vertex 2"));
    const uint32_t bad[] = {0, 1, 2, 0, 2, 4};
    d = square_desc();
    d.triangles = bad;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_INDEX_OUT_OF_RANGE);
    CHECK_THAT(last(c.ctx), Catch::Contains("triangle 1") && Catch::Contains("vertex 4"));
    CHECK(mesh == nullptr);
    CHECK(cpc_mesh_load(c.ctx, "no/such/mesh.obj", &mesh) == CPC_ERROR_FILE_NOT_FOUND);
    CHECK_THAT(last(c.ctx), Catch::Contains("no/such/mesh.obj"));
}

TEST_CASE("bad parameters are refused by name", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 3, &mesh) == CPC_SUCCESS);
    cpc_field field = nullptr;
    auto attempt = [&](void (*tweak)(cpc_params&)) {
        cpc_params p;
        cpc_params_init(&p);
        tweak(p);
        return cpc_field_synthesize(c.ctx, mesh, &p, &field);
    };
    CHECK(attempt([](cpc_params& p) { p.l = 1, p.l_unit = CPC_UNIT_ABSOLUTE, p.L = 0.5, p.L_unit = CPC_UNIT_ABSOLUTE; }) ==
          CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("l must be smaller than L"));
    CHECK(attempt([](cpc_params& p) { p.c = 0; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("c (intensity)"));
    CHECK(attempt([](cpc_params& p) { p.c = -2; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(attempt([](cpc_params& p) { p.l = NAN; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("l must be finite"));
    CHECK(attempt([](cpc_params& p) { p.sigma = 0; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("sigma"));
    CHECK(attempt([](cpc_params& p) { p.law = 42; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("law"));
    CHECK(attempt([](cpc_params& p) { p.pattern = -1; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(attempt([](cpc_params& p) { p.L_unit = 9; }) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(attempt([](cpc_params& p) { p.l = 1e-6, p.l_unit = CPC_UNIT_ABSOLUTE; }) == CPC_ERROR_TOO_MUCH_WORK);
    CHECK_THAT(last(c.ctx), Catch::Contains("multipliers"));
    CHECK(field == nullptr);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("tau(q) is refused where the moment does not exist instead of NaN or a finite wrong value", "[api][misuse]") {
    cpc_params p;
    cpc_params_init(&p);
    double tau = 0;
    // The log-normal disk: tau(2) = pi c (exp(sigma^2) - 1).
    REQUIRE(cpc_params_get_tau(&p, 2.0, &tau) == CPC_SUCCESS);
    CHECK(tau == Approx(M_PI * (std::exp(0.16) - 1.0)).epsilon(1e-9));
    tau = 7;
    CHECK(cpc_params_get_tau(&p, 1e9, &tau) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("tau(1e+09) overflows"));
    CHECK(tau == 7);
    p.law = CPC_LAW_GAMMA;  // E[W^q] = Gamma(k + q) / (Gamma(k) k^q): finite only for q > -k
    REQUIRE(cpc_params_get_tau(&p, -3.5, &tau) == CPC_SUCCESS);
    CHECK(std::isfinite(tau));
    tau = 7;
    CHECK(cpc_params_get_tau(&p, -4.5, &tau) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("diverges for q <= -gamma_k (4)"));
    CHECK(tau == 7);
}

TEST_CASE("a fit report's params are refused when its law is not one a fit gives", "[api][misuse]") {
    cpc_fit_report r;
    cpc_fit_report_init(&r);
    r.law = CPC_LAW_LOGNORMAL;
    r.l.value = 0.01, r.L.value = 0.1, r.c.value = 2, r.sigma.value = 0.3;
    cpc_params back;
    cpc_params_init(&back);
    REQUIRE(cpc_fit_report_get_params(&r, &back) == CPC_SUCCESS);
    CHECK(back.law == CPC_LAW_LOGNORMAL);
    CHECK(back.sigma == 0.3);
    r.law = 77;
    cpc_params_init(&back);
    CHECK(cpc_fit_report_get_params(&r, &back) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("report->law is 77"));
    CHECK(back.law == CPC_LAW_LOGNORMAL);
}

TEST_CASE("yes-or-no writer options other than 0 or 1 are refused by name and write nothing", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_atlas atlas = nullptr;
    cpc_image image = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 2, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 32;
    REQUIRE(cpc_atlas_create(c.ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    REQUIRE(cpc_image_bake(c.ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);
    const std::string dir = cpc_test::temp_dir("api");
    const std::string ply = dir + "/f.ply", exr = dir + "/f.exr";
    cpc_ply_options po;
    cpc_ply_options_init(&po);
    po.ascii = 7;  // e.g. a count or a mode given where the flag goes
    CHECK(cpc_field_write_ply(field, ply.c_str(), &po) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("options.ascii must be 0 or 1, not 7"));
    cpc_ply_options_init(&po);
    po.colors = -1;
    CHECK(cpc_atlas_write_ply(atlas, field, ply.c_str(), &po) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("options.colors must be 0 or 1, not -1"));
    cpc_exr_options eo;
    cpc_exr_options_init(&eo);
    eo.half = 16;
    CHECK(cpc_image_write_exr(image, exr.c_str(), &eo) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("options.half must be 0 or 1, not 16"));
    CHECK(cpc_image_write_exr_rgb(image, image, image, exr.c_str(), &eo) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_FALSE(std::filesystem::exists(ply));
    CHECK_FALSE(std::filesystem::exists(exr));
    po.colors = 0, po.ascii = 1;
    CHECK(cpc_field_write_ply(field, ply.c_str(), &po) == CPC_SUCCESS);
    CHECK(std::filesystem::exists(ply));
    std::filesystem::remove_all(dir);
    cpc_image_destroy(&image);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("the last error is kept per context and per thread, and reaches the callback", "[api]") {
    struct Log {
        int calls = 0;
        cpc_result code = 0;
        std::string text;
    } log;
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.error_callback = [](void* user, cpc_result r, const char* m) {
        auto* l = static_cast<Log*>(user);
        ++l->calls, l->code = r, l->text = m;
    };
    o.error_user = &log;
    cpc_context a = nullptr, b = nullptr;
    REQUIRE(cpc_context_create(&o, &a) == CPC_SUCCESS);
    REQUIRE(cpc_context_create(nullptr, &b) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    CHECK(cpc_mesh_create_icosphere(a, -1, 1, &mesh) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(log.calls == 1);
    CHECK(log.code == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(log.text, Catch::Contains("radius"));
    CHECK_THAT(last(a), Catch::Contains("radius"));
    CHECK(last(b).empty());
    std::string other_thread;
    std::thread([&] { other_thread = last(a); }).join();
    CHECK(other_thread.empty());
    cpc_context_options bad;
    cpc_context_options_init(&bad);
    bad.threads = -3;
    cpc_context none = nullptr;
    CHECK(cpc_context_create(&bad, &none) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(none == nullptr);
    CHECK_THAT(last(nullptr), Catch::Contains("threads"));
    const char* engine = nullptr;
    CHECK(cpc_context_get_engine_name(a, &engine) == CPC_SUCCESS);
    CHECK((std::string(engine) == "reference" || std::string(engine) == "opencl"));
    const char* text = nullptr;
    CHECK(cpc_context_describe(a, &text) == CPC_SUCCESS);
    CHECK_THAT(std::string(text), Catch::Contains(std::string(engine) == "opencl" ? "OpenCL" : "reference"));
    cpc_context_destroy(&a);
    cpc_context_destroy(&b);
}

TEST_CASE("a field gives ln Q and Q, statistics and percentiles, and outlives its mesh", "[api][field]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_grid(c.ctx, 1, 1, 60, 60, 0.2, 1, 3, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.law = CPC_LAW_TWOPOINT;
    p.pattern = CPC_PATTERN_CONE;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    cpc_mesh_destroy(&mesh);  // the field keeps what it needs
    size_t n = 0;
    REQUIRE(cpc_field_get_vertex_count(field, &n) == CPC_SUCCESS);
    REQUIRE(n == 61 * 61);
    std::vector<double> lnq(n), q(n);
    std::vector<float> qf(n);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, lnq.data(), n) == CPC_SUCCESS);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT64, q.data(), n) == CPC_SUCCESS);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, qf.data(), n) == CPC_SUCCESS);
    double lo = 1e300, hi = -1e300, sum = 0;
    for (size_t i = 0; i < n; ++i) {
        REQUIRE(std::isfinite(lnq[i]));
        CHECK(q[i] == Approx(std::exp(lnq[i])));
        CHECK(qf[i] == float(q[i]));
        lo = std::min(lo, lnq[i]), hi = std::max(hi, lnq[i]), sum += lnq[i];
    }
    CHECK(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, lnq.data(), n - 1) == CPC_ERROR_BUFFER_TOO_SMALL);
    CHECK_THAT(last(nullptr), Catch::Contains(std::to_string(n)));
    CHECK(cpc_field_get(field, 5, CPC_SCALAR_FLOAT64, lnq.data(), n) == CPC_ERROR_INVALID_PARAMETER);
    cpc_field_stats st;
    cpc_field_stats_init(&st);
    REQUIRE(cpc_field_get_stats(field, CPC_QUANTITY_LNQ, &st) == CPC_SUCCESS);
    CHECK(st.min == lo);
    CHECK(st.max == hi);
    CHECK(st.mean == Approx(sum / n));
    CHECK(st.stddev > 0);
    double p0, p50, p100;
    REQUIRE(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 0, &p0) == CPC_SUCCESS);
    REQUIRE(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 50, &p50) == CPC_SUCCESS);
    REQUIRE(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 100, &p100) == CPC_SUCCESS);
    CHECK(p0 == lo);
    CHECK(p100 == hi);
    CHECK((p50 > lo && p50 < hi));
    CHECK(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 101, &p0) == CPC_ERROR_INVALID_PARAMETER);
    // Any percentile interpolates between order statistics of the sorted values (the two-point
    // law repeats many), while queries select them and once the values are sorted.
    std::vector<double> sorted = lnq;
    std::sort(sorted.begin(), sorted.end());
    for (double pct : {0.0, 0.5, 1.0, 13.7, 50.0, 99.0, 99.99, 100.0, 33.3, 66.6}) {
        const double pos = pct / 100.0 * double(n - 1);
        const size_t i = size_t(std::floor(pos));
        const double want = i + 1 >= n ? sorted.back() : sorted[i] + (pos - double(i)) * (sorted[i + 1] - sorted[i]);
        double got = 0;
        REQUIRE(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, pct, &got) == CPC_SUCCESS);
        CHECK(got == want);
    }
    cpc_field_report r;
    cpc_field_report_init(&r);
    REQUIRE(cpc_field_get_report(field, &r) == CPC_SUCCESS);
    CHECK(r.K < 0);  // cone pattern: M(f) < 1 for f in (0, 1)
    CHECK(r.multipliers > 0);
    CHECK(r.vertex_updates >= r.multipliers);
    CHECK(r.l == Approx(2.0 * info.mean_edge_length));
    CHECK(r.L == Approx(0.25 * info.bbox_diagonal));
    CHECK(r.seconds_total >= r.seconds_synthesis);
    const char* engine = nullptr;
    cpc_context_get_engine_name(c.ctx, &engine);
    // An OpenCL context may run the default metric on the reference engine (the same texture).
    CHECK((std::string(r.engine) == engine || std::string(r.engine) == "reference"));
    cpc_field_destroy(&field);
}

TEST_CASE("the synthesis is cancellable from the progress callback", "[api]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 5, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    int calls = 0;
    p.progress = [](void* user, double) { return ++*static_cast<int*>(user) >= 1 ? 1 : 0; };
    p.progress_user = &calls;
    cpc_field field = nullptr;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_ERROR_CANCELLED);
    CHECK(field == nullptr);
    CHECK(calls == 1);  // the first answer is heard
    p.progress = [](void*, double) { return 0; };
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("PLY output is complete or absent, never partial", "[api][io]") {
    Context c;
    const std::string dir = cpc_test::temp_dir("ply");
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_torus(c.ctx, 1, 0.3, 40, 20, &mesh) == CPC_SUCCESS);
    cpc_field field = nullptr;
    cpc_params p;
    cpc_params_init(&p);
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    std::vector<double> lnq(800);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, lnq.data(), lnq.size()) == CPC_SUCCESS);

    for (int ascii : {0, 1}) {
        const std::string path = dir + (ascii ? "/a.ply" : "/b.ply");
        cpc_ply_options o;
        cpc_ply_options_init(&o);
        o.ascii = ascii;
        REQUIRE(cpc_field_write_ply(field, path.c_str(), &o) == CPC_SUCCESS);
        const cpc_test::Ply ply = cpc_test::read_ply(path);
        CHECK(ply.binary == !ascii);
        CHECK(ply.vertex_properties ==
              std::vector<std::string>{"x", "y", "z", "q", "lnq", "red", "green", "blue"});
        REQUIRE(ply.vertices == 800);
        CHECK(ply.faces == 1600);
        for (size_t v = 0; v < 800; ++v) {
            CHECK(ply.vertex_values[v][4] == Approx(lnq[v]).epsilon(1e-6).margin(1e-6));
            CHECK(ply.vertex_values[v][3] == Approx(std::exp(lnq[v])).epsilon(1e-6));
        }
        for (const auto& f : ply.face_indices) REQUIRE(f.size() == 3);
    }
    // Colours span the map: a robust range from the 1st to the 99th percentile.
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/b.ply");
    double dark = 1e9, bright = -1e9;
    for (const auto& row : ply.vertex_values) {
        const double lum = row[5] + row[6] + row[7];
        dark = std::min(dark, lum), bright = std::max(bright, lum);
    }
    CHECK(dark < 150);
    CHECK(bright > 550);

    // Failures leave nothing behind and never touch a good file.
    const std::string good = dir + "/b.ply";
    const auto before = std::filesystem::file_size(good);
    CHECK(cpc_field_write_ply(field, (dir + "/missing/x.ply").c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("missing"));
    CHECK(cpc_field_write_ply(field, dir.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
    cpc_ply_options o;
    cpc_ply_options_init(&o);
    o.low_percentile = 60, o.high_percentile = 40;
    CHECK(cpc_field_write_ply(field, good.c_str(), &o) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(std::filesystem::file_size(good) == before);
    {
        // A disk that fills halfway through the file: FILE_WRITE, the old file intact.
        cpc_test::FileSizeLimit full(4096);
        CHECK(cpc_field_write_ply(field, good.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
    }
    CHECK(std::filesystem::file_size(good) == before);
    size_t entries = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        CHECK(e.path().filename().string()[0] != '.');  // no temporary files left
        ++entries;
    }
    CHECK(entries == 2);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    std::filesystem::remove_all(dir);
}

TEST_CASE("engines are chosen by the context options", "[api][opencl]") {
    cpc_context_options o;
    cpc_context_options_init(&o);
    CHECK(o.device_index == -1);
    o.engine = CPC_ENGINE_REFERENCE;
    o.threads = 3;
    cpc_context ref = nullptr;
    REQUIRE(cpc_context_create(&o, &ref) == CPC_SUCCESS);
    const char* text = nullptr;
    REQUIRE(cpc_context_describe(ref, &text) == CPC_SUCCESS);
    CHECK(std::string(text) == "reference CPU engine, 3 threads");
    cpc_context_destroy(&ref);

    size_t devices = 0;
    REQUIRE(cpc_device_get_count(&devices) == CPC_SUCCESS);
    cpc_device_info info;
    cpc_device_info_init(&info);
    CHECK(cpc_device_get_info(devices, &info) == CPC_ERROR_INVALID_PARAMETER);
    o.engine = CPC_ENGINE_OPENCL;
    o.device_index = int32_t(devices);  // one past the last
    cpc_context none = nullptr;
    CHECK(cpc_context_create(&o, &none) == CPC_ERROR_NO_DEVICE);
    CHECK(none == nullptr);
    // The automatic engine refuses it too, naming it and the count, rather than falling back
    // on the reference engine as for a machine without OpenCL.
    o.engine = CPC_ENGINE_AUTO;
    CHECK(cpc_context_create(&o, &none) == CPC_ERROR_NO_DEVICE);
    CHECK(none == nullptr);
    const std::string count = devices == 0 ? "none found" : std::to_string(devices) + " found";
    CHECK_THAT(cpc_last_error(), Catch::Contains("device " + std::to_string(devices) + " does not exist") &&
                                     Catch::Contains(count));
    o.engine = CPC_ENGINE_OPENCL;
    o.device_index = -7;
    CHECK(cpc_context_create(&o, &none) == CPC_ERROR_INVALID_PARAMETER);
    for (size_t i = 0; i < devices; ++i) {
        REQUIRE(cpc_device_get_info(i, &info) == CPC_SUCCESS);
        CHECK(std::strlen(info.name) > 0);
        if (!info.supported) continue;
        o.device_index = int32_t(i);
        cpc_context dev = nullptr;
        REQUIRE(cpc_context_create(&o, &dev) == CPC_SUCCESS);
        REQUIRE(cpc_context_describe(dev, &text) == CPC_SUCCESS);
        CHECK_THAT(std::string(text), Catch::Contains(info.name));
        cpc_context_destroy(&dev);
    }
}

TEST_CASE("only cpc_ symbols are exported", "[api]") {
    // Internal C++ symbols are hidden: looking one up in the process fails.
    CHECK(cpc_version_number() > 0);
    const std::string cmd = std::string("nm -D --defined-only $(ldd ") + CPC_BAKE +
                            " | awk '/libcpc/ {print $3}') | awk '$2 ~ /[TDBR]/ && $3 !~ /^cpc_/' | wc -l";
    FILE* pipe = popen(cmd.c_str(), "r");
    REQUIRE(pipe);
    int leaked = -1;
    REQUIRE(std::fscanf(pipe, "%d", &leaked) == 1);
    pclose(pipe);
    CHECK(leaked == 0);
}

TEST_CASE("two contexts in two threads give the same textures as one at a time", "[api][concurrency]") {
    auto run = [](uint64_t seed, std::vector<double>& out) {
        cpc_context ctx = nullptr;
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = CPC_ENGINE_REFERENCE;
        o.threads = 2;
        if (cpc_context_create(&o, &ctx) != CPC_SUCCESS) return;
        cpc_mesh mesh = nullptr;
        cpc_mesh_create_torus(ctx, 1.0, 0.35, 90, 40, &mesh);
        cpc_params p;
        cpc_params_init(&p);
        p.seed = seed;
        cpc_field field = nullptr;
        if (cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS) {
            out.resize(90 * 40);
            cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, out.data(), out.size());
        }
        cpc_field_destroy(&field);
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    };
    std::vector<double> a1, b1, a2, b2;
    run(1, a1);
    run(2, b1);
    std::thread ta([&] { run(1, a2); }), tb([&] { run(2, b2); });
    ta.join();
    tb.join();
    REQUIRE(a1.size() == 3600);
    CHECK(a2 == a1);
    CHECK(b2 == b1);
    CHECK(a1 != b1);
}

TEST_CASE("one mesh shared by threads synthesising on one context", "[api][concurrency]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 4, &mesh) == CPC_SUCCESS);
    std::vector<std::vector<float>> out(4);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            cpc_params p;
            cpc_params_init(&p);
            p.seed = 7;  // all the same: each thread must get the same texture
            cpc_field field = nullptr;
            if (cpc_field_synthesize(c.ctx, mesh, &p, &field) != CPC_SUCCESS) return;
            out[t].resize(2562);
            cpc_field_get(field, CPC_QUANTITY_Q, CPC_SCALAR_FLOAT32, out[t].data(), out[t].size());
            cpc_field_destroy(&field);
        });
    for (auto& t : threads) t.join();
    REQUIRE(out[0].size() == 2562);
    for (int t = 1; t < 4; ++t) CHECK(out[t] == out[0]);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("parameter maps: built from the mesh, followed by the synthesis, checked", "[api][maps]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1.0, 3, &mesh) == CPC_SUCCESS);
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    std::vector<double> cmap(info.vertex_count);
    cpc_map_desc md;
    REQUIRE(cpc_map_desc_init(&md) == CPC_SUCCESS);
    md.source = CPC_MAP_HEIGHT;
    md.axis = 2;
    md.low = 0.25;
    md.high = 4.0;
    REQUIRE(cpc_mesh_make_map(mesh, &md, cmap.data(), cmap.size()) == CPC_SUCCESS);
    CHECK(*std::min_element(cmap.begin(), cmap.end()) == Approx(0.25));
    CHECK(*std::max_element(cmap.begin(), cmap.end()) == Approx(4.0));
    CHECK(cpc_mesh_make_map(mesh, &md, cmap.data(), 3) == CPC_ERROR_BUFFER_TOO_SMALL);
    md.source = CPC_MAP_PROPERTY;
    md.property = "quality";
    CHECK(cpc_mesh_make_map(mesh, &md, cmap.data(), cmap.size()) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx) + std::string(cpc_last_error()), Catch::Contains("quality"));
    md.source = CPC_MAP_HEIGHT;
    REQUIRE(cpc_mesh_make_map(mesh, &md, cmap.data(), cmap.size()) == CPC_SUCCESS);
    CHECK(cpc_mesh_get_property(mesh, "quality", cmap.data(), cmap.size()) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_mesh_get_property(mesh, nullptr, cmap.data(), cmap.size()) == CPC_ERROR_NULL_ARGUMENT);

    cpc_params p;
    cpc_params_init(&p);
    CHECK(p.c_map == nullptr);
    p.c_map = cmap.data();
    p.map_length = 12;
    cpc_field field = nullptr;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("map_length"));
    p.map_length = info.vertex_count;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_field_report rep;
    cpc_field_report_init(&rep);
    REQUIRE(cpc_field_get_report(field, &rep) == CPC_SUCCESS);
    // Either engine draws maps (auto picks by speed), the same texture on both.
    CHECK((std::string(rep.engine) == "reference" || std::string(rep.engine) == "opencl"));
    // Without the map the count is c A (l^-2 - L^-2) / 2; the map's mean factor moves it.
    cpc_params uniform;
    cpc_params_init(&uniform);
    cpc_field plain = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &uniform, &plain) == CPC_SUCCESS);
    cpc_field_report rep_plain;
    cpc_field_report_init(&rep_plain);
    REQUIRE(cpc_field_get_report(plain, &rep_plain) == CPC_SUCCESS);
    CHECK(rep.expected_multipliers / rep_plain.expected_multipliers == Approx((0.25 + 4.0) / 2).epsilon(0.05));
    // The same texture on any thread count.
    cpc_context_options co;
    cpc_context_options_init(&co);
    co.threads = 1;
    cpc_context one = nullptr;
    REQUIRE(cpc_context_create(&co, &one) == CPC_SUCCESS);
    cpc_field again = nullptr;
    REQUIRE(cpc_field_synthesize(one, mesh, &p, &again) == CPC_SUCCESS);
    std::vector<double> a(info.vertex_count), b(info.vertex_count);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, a.data(), a.size()) == CPC_SUCCESS);
    REQUIRE(cpc_field_get(again, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, b.data(), b.size()) == CPC_SUCCESS);
    CHECK(a == b);
    // A factor that is not positive is refused, naming its vertex.
    cmap[9] = 0.0;
    cpc_field bad = nullptr;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &bad) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("vertex 9"));
    cpc_field_destroy(&again);
    cpc_context_destroy(&one);
    cpc_field_destroy(&plain);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("a mesh description with more vertices than 32-bit indices name is refused before allocating", "[api][misuse]") {
    Context c;
    cpc_mesh_desc d = square_desc();  // positions for 4 vertices: nothing may read past them
    d.vertex_count = (size_t(1) << 32) + 1;
    cpc_mesh mesh = nullptr;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("vertex_count") && Catch::Contains("4294967297"));
    CHECK(mesh == nullptr);
    d = square_desc();
    d.triangle_count = (size_t(1) << 32) + 1;
    CHECK(cpc_mesh_create(c.ctx, &d, &mesh) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("triangle_count"));
}

TEST_CASE("the expected vertex updates are bounded by params.max_vertex_updates", "[api][limits]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 3, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    CHECK(p.max_vertex_updates == uint64_t(1) << 30);
    p.l = 0.05, p.l_unit = CPC_UNIT_ABSOLUTE;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_field_report rep;
    cpc_field_report_init(&rep);
    REQUIRE(cpc_field_get_report(field, &rep) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    // The estimate, 642 vertices * pi c ln(L / l), against the count: within a few percent on a sphere.
    const double expected = 642 * 3.14159265358979 * std::log(rep.L / rep.l);
    CHECK(double(rep.vertex_updates) == Approx(expected).epsilon(0.15));
    p.max_vertex_updates = uint64_t(expected / 2);
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_ERROR_TOO_MUCH_WORK);
    CHECK_THAT(last(c.ctx), Catch::Contains("vertex updates") && Catch::Contains("max_vertex_updates"));
    CHECK(field == nullptr);
    p.max_vertex_updates = uint64_t(expected * 2);
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("oriented patterns refuse an orientation axis of length zero", "[api][misuse]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 2, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.anisotropy = 3;
    p.orientation_axis[0] = p.orientation_axis[1] = p.orientation_axis[2] = 0;
    cpc_field field = nullptr;
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(last(c.ctx), Catch::Contains("orientation_axis"));
    p.anisotropy = 1;  // round patterns need no direction
    CHECK(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("atlas building is cancellable from its progress callback", "[api][atlas]") {
    Context c;
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(c.ctx, 1, 3, &mesh) == CPC_SUCCESS);
    cpc_atlas_options o;
    cpc_atlas_options_init(&o);
    o.resolution = 256;
    std::vector<double> seen;
    o.progress = [](void* user, double f) {
        static_cast<std::vector<double>*>(user)->push_back(f);
        return 0;
    };
    o.progress_user = &seen;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(c.ctx, mesh, &o, &atlas) == CPC_SUCCESS);
    cpc_atlas_destroy(&atlas);
    REQUIRE(seen.size() >= 4);  // between the phases: charts, packing, texel map
    CHECK(seen.front() == 0.0);
    CHECK(seen.back() == 1.0);
    CHECK(std::is_sorted(seen.begin(), seen.end()));
    for (size_t stop = 1; stop <= seen.size(); ++stop) {  // a cancel at any of them is heard there
        INFO("cancelled at call " << stop);
        size_t calls = 0;
        std::pair<size_t*, size_t> state{&calls, stop};
        o.progress = [](void* user, double) {
            auto* s = static_cast<std::pair<size_t*, size_t>*>(user);
            return ++*s->first >= s->second ? 1 : 0;
        };
        o.progress_user = &state;
        CHECK(cpc_atlas_create(c.ctx, mesh, &o, &atlas) == CPC_ERROR_CANCELLED);
        CHECK(atlas == nullptr);
        CHECK(calls == stop);
    }
    cpc_mesh_destroy(&mesh);
}

TEST_CASE("writers refuse non-regular targets and the mesh's own file, and follow symbolic links", "[api][io]") {
    Context c;
    const std::string dir = cpc_test::temp_dir("api-targets");
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
    cpc_test::write_text(dir + "/tet.obj", obj);
    cpc_test::write_text(dir + "/tet.mtl", "newmtl m\n");
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_load(c.ctx, (dir + "/tet.obj").c_str(), &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.l = 0.1, p.l_unit = CPC_UNIT_ABSOLUTE;
    p.L = 1, p.L_unit = CPC_UNIT_ABSOLUTE;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 64;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(c.ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_image image = nullptr;
    REQUIRE(cpc_image_bake(c.ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);

    // The mesh's own file, by any name that reaches it, and the MTL beside it: every writer.
    for (const std::string& target : {dir + "/tet.obj", dir + "/./tet.obj", dir + "/tet.mtl"}) {
        INFO(target);
        CHECK(cpc_field_write_ply(field, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("input"));
        CHECK(cpc_atlas_write_ply(atlas, field, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_exr(image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_preview(image, atlas, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_png(image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_png_rgb(image, image, image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_exr_rgb(image, image, image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_preview_rgb(image, image, image, atlas, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_atlas_write_obj(atlas, target.c_str(), "t.exr") == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_field_write_gltf(field, atlas, image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
    }
    // An OBJ of another name whose MTL would be the mesh's own.
    CHECK(cpc_atlas_write_obj(atlas, (dir + "/tet.OBJ.obj").c_str(), nullptr) == CPC_SUCCESS);
    CHECK(cpc_atlas_write_obj(atlas, (dir + "/tet.dat").c_str(), "t.exr") == CPC_ERROR_FILE_WRITE);
    CHECK(slurp_file(dir + "/tet.mtl") == "newmtl m\n");
    CHECK(slurp_file(dir + "/tet.obj") == obj);

    // A FIFO, a device and a folder stay what they are.
    REQUIRE(::mkfifo((dir + "/pipe").c_str(), 0644) == 0);
    std::filesystem::create_directory(dir + "/folder");
    for (const std::string& target : {dir + "/pipe", std::string("/dev/full"), dir + "/folder"}) {
        INFO(target);
        CHECK(cpc_field_write_ply(field, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_exr(image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
    }
    CHECK(std::filesystem::is_fifo(dir + "/pipe"));
    CHECK(std::filesystem::is_character_file("/dev/full"));
    CHECK(std::filesystem::is_directory(dir + "/folder"));

    // A link to a regular file: the file is replaced, the link kept.
    cpc_test::write_text(dir + "/real.ply", "old");
    std::filesystem::create_symlink("real.ply", dir + "/link.ply");
    CHECK(cpc_field_write_ply(field, (dir + "/link.ply").c_str(), nullptr) == CPC_SUCCESS);
    CHECK(std::filesystem::is_symlink(dir + "/link.ply"));
    CHECK(cpc_test::read_ply(dir + "/real.ply").vertices == 4);
    cpc_image_destroy(&image);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    std::filesystem::remove_all(dir);
}

TEST_CASE("writers refuse the MTL an OBJ's mtllib names, its textures and a PLY's TextureFile", "[api][io]") {
    Context c;
    const std::string dir = cpc_test::temp_dir("api-companions");
    const std::string tet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
    // After a UTF-8 byte-order mark, indented.
    const std::string obj = "\xEF\xBB\xBF  mtllib skin tone.mtl\n" + tet + "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
    const std::string mtl = "newmtl m\nmap_Kd -bm 1 albedo.png\r\nbump normal map.png\n";
    const std::string ply = "ply\nformat ascii 1.0\ncomment TextureFile scan texture.png\nelement vertex 4\n"
                            "property float x\nproperty float y\nproperty float z\nelement face 4\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                            "3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n";
    const std::vector<std::pair<std::string, std::string>> files = {
        {"scan.obj", obj}, {"skin tone.mtl", mtl}, {"albedo.png", "a"}, {"normal map.png", "n"},
        {"scan.ply", ply}, {"scan texture.png", "t"}};
    for (const auto& [name, text] : files) cpc_test::write_text(dir + "/" + name, text);
    cpc_params p;
    cpc_params_init(&p);
    p.l = 0.1, p.l_unit = CPC_UNIT_ABSOLUTE;
    p.L = 1, p.L_unit = CPC_UNIT_ABSOLUTE;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 64;
    const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
        {"scan.obj", {"skin tone.mtl", "albedo.png", "normal map.png"}}, {"scan.ply", {"scan texture.png"}}};
    for (const auto& [mesh_name, companions] : cases) {
        cpc_mesh mesh = nullptr;
        cpc_field field = nullptr;
        cpc_atlas atlas = nullptr;
        cpc_image image = nullptr;
        REQUIRE(cpc_mesh_load(c.ctx, (dir + "/" + mesh_name).c_str(), &mesh) == CPC_SUCCESS);
        REQUIRE(cpc_field_synthesize(c.ctx, mesh, &p, &field) == CPC_SUCCESS);
        REQUIRE(cpc_atlas_create(c.ctx, mesh, &ao, &atlas) == CPC_SUCCESS);
        REQUIRE(cpc_image_bake(c.ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);
        for (const std::string& name : companions) {
            const std::string target = dir + "/" + name;
            INFO(mesh_name << ": " << name);
            CHECK(cpc_image_write_png(image, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
            CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("input"));
            CHECK(cpc_image_write_preview(image, atlas, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
            CHECK(cpc_field_write_ply(field, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
            CHECK(cpc_atlas_write_obj(atlas, target.c_str(), nullptr) == CPC_ERROR_FILE_WRITE);
        }
        // An OBJ whose own MTL would be the mesh's is refused; a file the mesh does not name is written.
        if (mesh_name == "scan.obj")
            CHECK(cpc_atlas_write_obj(atlas, (dir + "/skin tone.obj").c_str(), "t.png") == CPC_ERROR_FILE_WRITE);
        CHECK(cpc_image_write_png(image, (dir + "/other.png").c_str(), nullptr) == CPC_SUCCESS);
        cpc_image_destroy(&image);
        cpc_atlas_destroy(&atlas);
        cpc_field_destroy(&field);
        cpc_mesh_destroy(&mesh);
    }
    for (const auto& [name, text] : files) CHECK(slurp_file(dir + "/" + name) == text);
    std::filesystem::remove_all(dir);
}
