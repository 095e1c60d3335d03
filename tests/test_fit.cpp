// SPDX-License-Identifier: Apache-2.0
// cpc_mesh_fit and cpc-fit: the cascade recovered from one texture it made, the
// misuse refused, grey images read as grids, and the round trip through a
// preset onto another mesh.
#include <catch2/catch.hpp>

#include <cpc.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include <png.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "support.hpp"

namespace {

struct Context {
    cpc_context ctx = nullptr;
    Context() { REQUIRE(cpc_context_create(nullptr, &ctx) == CPC_SUCCESS); }
    ~Context() { cpc_context_destroy(&ctx); }
};

struct Mesh {
    cpc_mesh mesh = nullptr;
    ~Mesh() { cpc_mesh_destroy(&mesh); }
};

std::vector<double> synthesize(cpc_context ctx, cpc_mesh mesh, const cpc_params& p) {
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    size_t n = 0;
    cpc_field_get_vertex_count(field, &n);
    std::vector<double> lnq(n);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, lnq.data(), n) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    return lnq;
}

double mean_log_w_squared(const cpc_params& p) {
    if (p.law == CPC_LAW_LOGNORMAL) return p.sigma * p.sigma * (1 + p.sigma * p.sigma / 4);
    const double b = std::log(p.lp_beta), mean = p.lp_lambda * (1 - p.lp_beta + b);
    return p.lp_lambda * b * b + mean * mean;
}

cpc_params plane_params(int32_t law, double c, double ratio, uint64_t seed) {
    cpc_params p;
    cpc_params_init(&p);
    p.law = law;
    p.c = c;
    p.L = 0.07, p.L_unit = CPC_UNIT_ABSOLUTE;
    p.l = p.L / ratio, p.l_unit = CPC_UNIT_ABSOLUTE;
    p.seed = seed;
    return p;
}

std::string run(const std::string& dir, const std::string& tool, const std::string& args) {
    const std::string bin = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/" + tool;
    const std::string cmd = "cd '" + dir + "' && '" + bin + "' " + args + " > out.txt 2> err.txt";
    const int status = std::system(cmd.c_str());
    std::ifstream in(dir + "/out.txt");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(tool << " " << args);
    REQUIRE(status == 0);
    return text;
}

}  // namespace

TEST_CASE("cpc_mesh_fit recovers c E[(ln W)^2], L and the law of one texture within its standard errors", "[fit]") {
    Context c;
    Mesh plane;
    REQUIRE(cpc_mesh_create_grid(c.ctx, 1.0, 1.0, 150, 150, 0.0, 1, 7, &plane.mesh) == CPC_SUCCESS);
    struct Case {
        cpc_params p;
    };
    cpc_params lognormal = plane_params(CPC_LAW_LOGNORMAL, 2.0, 20.0, 11);
    lognormal.sigma = 0.3;
    cpc_params logpoisson = plane_params(CPC_LAW_LOGPOISSON, 0.5, 10.0, 12);
    logpoisson.lp_lambda = 0.5, logpoisson.lp_beta = 0.45;
    // L a small fraction of the plane: some 100 blocks 2L wide, as the fit needs (README).
    for (cpc_params* p : {&lognormal, &logpoisson}) {
        const double ratio = p->L / p->l;
        p->L = 0.045, p->l = p->L / ratio;
    }
    for (const cpc_params& p : {lognormal, logpoisson}) {
        const std::vector<double> lnq = synthesize(c.ctx, plane.mesh, p);
        cpc_fit_report r;
        REQUIRE(cpc_fit_report_init(&r) == CPC_SUCCESS);
        REQUIRE(cpc_mesh_fit(plane.mesh, lnq.data(), lnq.size(), nullptr, &r) == CPC_SUCCESS);
        const double s = p.c * mean_log_w_squared(p);
        INFO("law " << p.law << ": s " << s << " fitted " << r.c_mean_log_w_squared.value << " +- "
                    << r.c_mean_log_w_squared.se << "; L " << p.L << " fitted " << r.L.value << " +- " << r.L.se
                    << "; " << r.reason);
        CHECK(r.law == p.law);
        // The errors are real ones: a few blocks' worth, not a vertex count's.
        CHECK(r.blocks >= 20);
        CHECK(r.c_mean_log_w_squared.se > 0.01 * s);
        CHECK(r.c_mean_log_w_squared.se < 0.25 * s);
        CHECK(std::fabs(r.c_mean_log_w_squared.value - s) < 3 * r.c_mean_log_w_squared.se);
        CHECK(std::fabs(r.L.value - p.L) < 3 * r.L.se);
        CHECK(r.L.se < 0.25 * p.L);
        // E[Q] = 1 was made; E[ln Q] = -pi c ln(L/l) E[ln W]... within its error.
        CHECK(std::fabs(r.mean_q.value - 1) < 3 * r.mean_q.se);
        CHECK(r.covariance_dof > 5);
        // The fitted model turns back into parameters of the same law and scales.
        cpc_params back;
        cpc_params_init(&back);
        REQUIRE(cpc_fit_report_get_params(&r, &back) == CPC_SUCCESS);
        CHECK(back.law == r.law);
        CHECK(back.L == r.L.value);
        CHECK(back.l == r.l.value);
        CHECK(back.l_unit == CPC_UNIT_ABSOLUTE);
        CHECK(back.c == r.c.value);
    }
}

TEST_CASE("cpc_mesh_fit recovers c E[(ln W)^2] and L of a sparse cascade whose l lies far below the mesh spacing",
          "[fit]") {
    // Few multipliers (c 0.5), L a few edge lengths and L/l 200: the variance then holds scales the
    // covariance cannot see, and the far bins, where few large multipliers are shared, are noisy.  The
    // fit weights each covariance point by its block variance and measures past 2L.
    Context c;
    Mesh plane;
    REQUIRE(cpc_mesh_create_grid(c.ctx, 1.0, 1.0, 150, 150, 0.0, 1, 7, &plane.mesh) == CPC_SUCCESS);
    cpc_params p = plane_params(CPC_LAW_LOGNORMAL, 0.5, 200.0, 31);
    p.L = 0.05, p.l = p.L / 200;
    p.sigma = 0.4;
    const std::vector<double> lnq = synthesize(c.ctx, plane.mesh, p);
    cpc_fit_report r;
    REQUIRE(cpc_fit_report_init(&r) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_fit(plane.mesh, lnq.data(), lnq.size(), nullptr, &r) == CPC_SUCCESS);
    const double s = p.c * mean_log_w_squared(p);
    INFO("s " << s << " fitted " << r.c_mean_log_w_squared.value << " +- " << r.c_mean_log_w_squared.se << "; L "
              << p.L << " fitted " << r.L.value << " +- " << r.L.se);
    CHECK(std::fabs(r.c_mean_log_w_squared.value - s) < 3 * r.c_mean_log_w_squared.se);
    CHECK(std::fabs(r.c_mean_log_w_squared.value - s) < 0.25 * s);
    CHECK(std::fabs(r.L.value - p.L) < 3 * r.L.se);
    CHECK(std::fabs(r.L.value - p.L) < 0.2 * p.L);
    CHECK(r.L.se > 0);  // not pinned at the largest L measured
}

TEST_CASE("cpc_mesh_fit is deterministic and refuses what it cannot fit, naming the problem", "[fit]") {
    Context c;
    Mesh plane;
    REQUIRE(cpc_mesh_create_grid(c.ctx, 1.0, 1.0, 40, 40, 0.0, 0, 1, &plane.mesh) == CPC_SUCCESS);
    cpc_params p = plane_params(CPC_LAW_LOGNORMAL, 1.0, 8.0, 3);
    p.L = 0.1;
    p.l = 0.025;
    std::vector<double> lnq = synthesize(c.ctx, plane.mesh, p);
    cpc_fit_options o;
    REQUIRE(cpc_fit_options_init(&o) == CPC_SUCCESS);
    o.samples = 64;
    cpc_fit_report a, b;
    cpc_fit_report_init(&a);
    cpc_fit_report_init(&b);
    REQUIRE(cpc_mesh_fit(plane.mesh, lnq.data(), lnq.size(), &o, &a) == CPC_SUCCESS);
    o.threads = 1;
    REQUIRE(cpc_mesh_fit(plane.mesh, lnq.data(), lnq.size(), &o, &b) == CPC_SUCCESS);
    CHECK(a.c_mean_log_w_squared.value == b.c_mean_log_w_squared.value);
    CHECK(a.L.se == b.L.se);
    CHECK(std::string(a.reason) == b.reason);

    auto refused = [&](const std::vector<double>& v, size_t count, const cpc_fit_options* opt, const char* words) {
        cpc_fit_report r;
        cpc_fit_report_init(&r);
        r.law = 77;
        CHECK(cpc_mesh_fit(plane.mesh, v.data(), count, opt, &r) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(std::string(cpc_last_error()).find(words) != std::string::npos);
        CHECK(r.law == 77);  // untouched
    };
    refused(lnq, lnq.size() - 1, nullptr, "count");
    refused(std::vector<double>(lnq.size(), 0.5), lnq.size(), nullptr, "constant");
    std::vector<double> bad = lnq;
    bad[5] = NAN;
    refused(bad, bad.size(), nullptr, "not finite");
    cpc_fit_options q;
    cpc_fit_options_init(&q);
    q.quantity = CPC_QUANTITY_Q;
    refused(lnq, lnq.size(), &q, "not > 0");  // ln Q has negative values
    cpc_fit_options_init(&q);
    q.max_distance = 2;
    refused(lnq, lnq.size(), &q, "max_distance");
    cpc_fit_options_init(&q);
    q.samples = 3;
    refused(lnq, lnq.size(), &q, "samples");
    cpc_fit_report r;
    cpc_fit_report_init(&r);
    CHECK(cpc_mesh_fit(nullptr, lnq.data(), lnq.size(), nullptr, &r) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_mesh_fit(plane.mesh, nullptr, lnq.size(), nullptr, &r) == CPC_ERROR_NULL_ARGUMENT);
    r.size = 0;
    CHECK(cpc_mesh_fit(plane.mesh, lnq.data(), lnq.size(), nullptr, &r) == CPC_ERROR_STRUCT_SIZE);
    cpc_fit_report empty;
    cpc_fit_report_init(&empty);
    cpc_params back;
    cpc_params_init(&back);
    CHECK(cpc_fit_report_get_params(&empty, &back) == CPC_ERROR_INVALID_PARAMETER);
}

TEST_CASE("a grey EXR channel becomes a grid mesh whose vertex property holds the pixels", "[fit]") {
    const std::string dir = cpc_test::temp_dir("fit-exr");
    const int w = 5, h = 3;
    std::vector<float> pixels(w * h);
    for (int i = 0; i < w * h; ++i) pixels[i] = 1.0f + float(i);
    {
        Imf::Header header(w, h);
        header.channels().insert("lum", Imf::Channel(Imf::FLOAT));
        Imf::OutputFile file((dir + "/g.exr").c_str(), header);
        Imf::FrameBuffer frame;
        frame.insert("lum", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), sizeof(float), sizeof(float) * w));
        file.setFrameBuffer(frame);
        file.writePixels(h);
    }
    Context c;
    Mesh m;
    cpc_image_read_options o;
    REQUIRE(cpc_image_read_options_init(&o) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_create_from_image(c.ctx, (dir + "/g.exr").c_str(), &o, &m.mesh) == CPC_SUCCESS);  // the first
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(m.mesh, &info) == CPC_SUCCESS);
    CHECK(info.vertex_count == size_t(w * h));
    CHECK(info.bbox_max[0] == Approx(1.0));
    CHECK(info.bbox_max[1] == Approx(0.5));  // (h - 1) / (w - 1)
    std::vector<double> v(w * h);
    REQUIRE(cpc_mesh_get_property(m.mesh, "value", v.data(), v.size()) == CPC_SUCCESS);
    // Vertex j * w + i holds pixel (i, h - 1 - j): the bottom row first.
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) CHECK(v[j * w + i] == pixels[(h - 1 - j) * w + i]);
    o.channel = "nosuch";
    Mesh none;
    CHECK(cpc_mesh_create_from_image(c.ctx, (dir + "/g.exr").c_str(), &o, &none.mesh) == CPC_ERROR_FILE_FORMAT);
    CHECK(std::string(cpc_last_error()).find("lum") != std::string::npos);  // lists those there are
    CHECK(none.mesh == nullptr);
    CHECK(cpc_mesh_create_from_image(c.ctx, (dir + "/missing.png").c_str(), nullptr, &none.mesh) ==
          CPC_ERROR_FILE_NOT_FOUND);
    cpc_test::write_text(dir + "/x.txt", "not an image");
    CHECK(cpc_mesh_create_from_image(c.ctx, (dir + "/x.txt").c_str(), nullptr, &none.mesh) == CPC_ERROR_FILE_FORMAT);
    cpc_test::write_text(dir + "/x.png", "not a png");
    CHECK(cpc_mesh_create_from_image(c.ctx, (dir + "/x.png").c_str(), nullptr, &none.mesh) == CPC_ERROR_FILE_FORMAT);
}

namespace {

double json_number(const std::string& text, const std::string& path) {
    // The first number after each key of a dotted path ("var_log_q.value").
    size_t at = 0;
    std::string rest = path;
    while (!rest.empty()) {
        const size_t dot = rest.find('.');
        const std::string key = "\"" + rest.substr(0, dot) + "\"";
        at = text.find(key, at);
        REQUIRE(at != std::string::npos);
        at += key.size();
        rest = dot == std::string::npos ? "" : rest.substr(dot + 1);
    }
    return std::strtod(text.c_str() + text.find(':', at) + 1, nullptr);
}

}  // namespace

TEST_CASE("cpc-fit of a texture, cpc-bake --preset of the fit on another mesh: cpc-analyze finds the input's "
          "statistics within their errors",
          "[fit][cli]") {
    const std::string dir = cpc_test::temp_dir("fit-roundtrip");
    // The input on a sphere, the look-alike on a torus (no boundary on either).
    run(dir, "cpc-bake", "--builtin icosphere --subdivisions 6 --c 1.5 --sigma 0.35 --L 0.25 --l 0.017 --seed 5 -q -o a.ply");
    run(dir, "cpc-bake", "--builtin torus -q -o torus.ply");
    const std::string fit = run(dir, "cpc-fit", "a.ply --json --preset-out p.json --preset-mesh torus.ply");
    const std::string preset = run(dir, "cpc-bake", "torus.ply --preset p.json --seed 9 -q -o b.ply && cat p.json");
    CHECK(preset.find("\"law\": \"lognormal\"") != std::string::npos);
    CHECK(fit.find("\"warnings\": []") != std::string::npos);  // a good fit: none of the small mesh's warnings
    const double l = json_number(fit, "l.value"), L = json_number(fit, "L.value");
    const double L_b = json_number(preset, "L_frac") * std::sqrt(2.8 * 2.8 * 2 + 0.8 * 0.8);  // the torus's diagonal
    const std::string a = run(dir, "cpc-analyze", "a.ply --json --l " + std::to_string(l) + " --L " + std::to_string(L));
    const std::string b = run(dir, "cpc-analyze",
                              "b.ply --json --l " + std::to_string(L_b * l / L) + " --L " + std::to_string(L_b));
    for (const char* stat : {"var_log_q", "log_correlation_slope", "mean_log_q"}) {
        const double va = json_number(a, std::string(stat) + ".value"), sa = json_number(a, std::string(stat) + ".se");
        const double vb = json_number(b, std::string(stat) + ".value"), sb = json_number(b, std::string(stat) + ".se");
        INFO(stat << ": input " << va << " +- " << sa << ", look-alike " << vb << " +- " << sb);
        CHECK(std::fabs(va - vb) < 3 * std::sqrt(sa * sa + sb * sb));
        CHECK(sa < 0.3 * std::fabs(va));  // the comparison has teeth
    }
}

namespace {

void write_png16(const std::string& path, int w, int h, const std::vector<uint16_t>& levels) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    image.width = png_uint_32(w), image.height = png_uint_32(h);
    image.format = PNG_FORMAT_LINEAR_Y;  // 16-bit grey
    REQUIRE(png_image_write_to_file(&image, path.c_str(), 0, levels.data(), 0, nullptr) != 0);
}

// A cascade on the image's own grid (width 1, pixels 1 / (n - 1) apart) as a 16-bit PNG of
// I = (Q / scale)^(1 / a), bottom row last.
void write_cascade_png(const std::string& path, int n, const cpc_params& p, double a, double scale) {
    Context c;
    Mesh grid;
    REQUIRE(cpc_mesh_create_grid(c.ctx, 1.0, 1.0, n - 1, n - 1, 0.0, 0, 1, &grid.mesh) == CPC_SUCCESS);
    const std::vector<double> lnq = synthesize(c.ctx, grid.mesh, p);
    std::vector<uint16_t> levels(n * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            levels[(n - 1 - j) * n + i] =
                uint16_t(std::min(65535.0, std::round(65536 * std::exp((lnq[j * n + i] - std::log(scale)) / a))));
    write_png16(path, n, n, levels);
}

}  // namespace

TEST_CASE("a 16-bit grey PNG is read level by level, optionally decoded from sRGB", "[fit]") {
    const std::string dir = cpc_test::temp_dir("fit-png");
    const std::vector<uint16_t> levels = {0, 1000, 30000, 65535, 7, 8, 9, 10};
    write_png16(dir + "/g.png", 4, 2, levels);
    Context c;
    for (int srgb : {0, 1}) {
        cpc_image_read_options o;
        cpc_image_read_options_init(&o);
        o.srgb = srgb;
        Mesh m;
        REQUIRE(cpc_mesh_create_from_image(c.ctx, (dir + "/g.png").c_str(), &o, &m.mesh) == CPC_SUCCESS);
        std::vector<double> v(8);
        REQUIRE(cpc_mesh_get_property(m.mesh, "value", v.data(), v.size()) == CPC_SUCCESS);
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 4; ++i) {
                const double e = (levels[(1 - j) * 4 + i] + 0.5) / 65536.0;  // bottom row first
                const double linear = e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
                CHECK(v[j * 4 + i] == Approx(srgb ? linear : e).epsilon(1e-12));
            }
    }
}

TEST_CASE("cpc-fit fits a 16-bit PNG of Q as a grid, refuses a property the mesh lacks and leaves no preset on "
          "failure",
          "[fit][cli]") {
    const std::string dir = cpc_test::temp_dir("fit-cli");
    const int n = 128;
    cpc_params p = plane_params(CPC_LAW_LOGNORMAL, 2.0, 12.0, 21);
    p.sigma = 0.3;
    p.L = 0.08;
    p.l = p.L / 12;
    write_cascade_png(dir + "/t.png", n, p, 1.0, 40.0);  // I = Q / 40
    // The quicker, rougher fit of 1500 centres: this case is about reading the image, and its
    // checks are in the fit's own standard errors.
    const std::string fit = run(dir, "cpc-fit", "t.png --json --samples 1500");
    INFO(fit);
    const double s = p.c * mean_log_w_squared(p);
    CHECK(std::fabs(json_number(fit, "c_mean_log_w_squared.value") - s) < 3 * json_number(fit, "c_mean_log_w_squared.se"));
    CHECK(std::fabs(json_number(fit, "L.value") - p.L) < 3 * json_number(fit, "L.se"));
    CHECK(json_number(fit, "log_offset") == Approx(std::log(40.0)).margin(3 * json_number(fit, "mean_q.se") / json_number(fit, "mean_q.value")));

    run(dir, "cpc-bake", "--builtin icosphere --subdivisions 3 -q -o ico.ply");
    const std::string bin = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/cpc-fit";
    CHECK(std::system(("cd '" + dir + "' && '" + bin + "' ico.ply --property nosuch --preset-out p.json 2> err.txt").c_str()) != 0);
    std::ifstream err(dir + "/err.txt");
    const std::string message((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
    CHECK(message.find("nosuch") != std::string::npos);
    CHECK(!std::ifstream(dir + "/p.json").good());
}

TEST_CASE("cpc-fit --fit-exponent recovers a of an image whose values are Q^(1/a) scaled, with its standard error",
          "[fit][cli]") {
    const std::string dir = cpc_test::temp_dir("fit-exponent");
    const int n = 160;
    cpc_params p = plane_params(CPC_LAW_LOGNORMAL, 2.0, 12.0, 23);
    p.sigma = 0.3;
    p.L = 0.06;
    p.l = 0.005;
    const double a = 2.5;  // ln Q = a ln I + b: I = (Q / 100)^(1 / a), below 1 everywhere
    write_cascade_png(dir + "/t.png", n, p, a, 100.0);
    const double s = p.c * mean_log_w_squared(p);  // held: the covariance of ln I then gives a
    // 1500 centres, the quicker fit: the checks are in the fit's own standard errors.
    const std::string fit = run(dir, "cpc-fit", "t.png --json --samples 1500 --fit-exponent " + std::to_string(s));
    INFO(fit);
    const double fa = json_number(fit, "exponent.value"), se = json_number(fit, "exponent.se");
    CHECK(std::fabs(fa - a) < 3 * se);
    CHECK(se > 0.005 * a);
    CHECK(se < 0.15 * a);
    CHECK(json_number(fit, "c_mean_log_w_squared.value") == Approx(s).epsilon(1e-4));  // held
    CHECK(std::fabs(json_number(fit, "L.value") - p.L) < 3 * json_number(fit, "L.se"));
    // Without the option a stays 1 and c E[(ln W)^2] is that of ln I: a^2 smaller.
    const std::string plain = run(dir, "cpc-fit", "t.png --json --samples 1500");
    CHECK(json_number(plain, "exponent.value") == 1);
    CHECK(json_number(plain, "c_mean_log_w_squared.value") * a * a == Approx(s).epsilon(3 * se / a * 2));
}

TEST_CASE("cpc-fit warns when its blocks are too few for the standard errors or a scale sits on a bound",
          "[fit][cli]") {
    // On a 642-vertex icosphere (8 blocks) the fit was confidently wrong (L 0.43 +- 0.07 against
    // 0.87, tau chi2 13858 on 3 orders) and said nothing.
    const std::string dir = cpc_test::temp_dir("fit-warnings");
    run(dir, "cpc-bake", "--builtin icosphere --subdivisions 3 -q -o s.ply");
    const std::string fit = run(dir, "cpc-fit", "s.ply --json");
    INFO(fit);
    const double blocks = json_number(fit, "blocks");
    REQUIRE(blocks < 16);
    CHECK_THAT(fit, Catch::Contains("\"warnings\": [") && Catch::Contains("blocks of") &&
                        Catch::Contains("(16 or more wanted)"));
    // L went to the largest the fronts allow, the same in every leave-out: a bound, not a measurement.
    REQUIRE(!(json_number(fit, "L.se") > 1e-9 * json_number(fit, "L.value")));
    CHECK_THAT(fit, Catch::Contains("L = ") && Catch::Contains("sits on a bound of the fit"));
    std::ifstream err(dir + "/err.txt");
    const std::string message((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
    CHECK_THAT(message, Catch::Contains("cpc-fit: warning: only 8 blocks"));
    const std::string text = run(dir, "cpc-fit", "s.ply");
    CHECK_THAT(text, Catch::Contains("warning: only ") && Catch::Contains("warning: L = "));
}

TEST_CASE("cpc-fit warns when the covariance's chi2 rules the disk cascade out", "[fit][cli]") {
    // The sum of two cascades, L = 0.05 and L = 1.2: one disk covariance cannot follow both.
    const std::string dir = cpc_test::temp_dir("fit-chi2");
    run(dir, "cpc-bake", "--builtin icosphere --subdivisions 5 --L 0.05 --l 0.02 --c 3 --seed 2 -q -o a.ply");
    run(dir, "cpc-bake", "--builtin icosphere --subdivisions 5 --L 1.2 --l 0.6 --c 3 --seed 3 -q -o b.ply");
    const cpc_test::Ply a = cpc_test::read_ply(dir + "/a.ply"), b = cpc_test::read_ply(dir + "/b.ply");
    std::size_t lnq = 0;
    while (a.vertex_properties[lnq] != "lnq") ++lnq;
    {
        std::ofstream out(dir + "/sum.ply");
        out << "ply\nformat ascii 1.0\nelement vertex " << a.vertices
            << "\nproperty double x\nproperty double y\nproperty double z\nproperty double lnq\nelement face " << a.faces
            << "\nproperty list uchar int vertex_indices\nend_header\n";
        out.precision(17);
        for (std::size_t v = 0; v < a.vertices; ++v) {
            const std::vector<double>& p = a.vertex_values[v];
            out << p[0] << " " << p[1] << " " << p[2] << " " << p[lnq] + b.vertex_values[v][lnq] << "\n";
        }
        for (const std::vector<int64_t>& f : a.face_indices) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
    }
    const std::string fit = run(dir, "cpc-fit", "sum.ply --json --samples 1500");
    INFO(fit);
    const double chi2 = json_number(fit, "goodness.covariance_chi2"), dof = json_number(fit, "goodness.covariance_dof");
    REQUIRE(dof == 20);
    REQUIRE(chi2 > 65.5);  // p < 1e-6 on 20 degrees of freedom lies beyond 65.5
    CHECK_THAT(fit, Catch::Contains("\"covariance chi2 ") && Catch::Contains("on 20 degrees of freedom (p < 1e-6)"));
    // One cascade on the same mesh and centres: no such warning (chi2 within its degrees of freedom).
    const std::string one = run(dir, "cpc-fit", "a.ply --json --samples 1500");
    INFO(one);
    CHECK(json_number(one, "goodness.covariance_chi2") < 65.5);
    CHECK_THAT(one, !Catch::Contains("\"covariance chi2 "));
}
