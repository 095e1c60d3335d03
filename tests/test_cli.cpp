// SPDX-License-Identifier: Apache-2.0
// cpc-bake end to end: the PLY it writes, its JSON summary, its exit codes
// and messages for bad flags and bad meshes.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <nlohmann/json.hpp>
#include <png.h>

#include "support.hpp"

namespace {

struct Run {
    int code = -1;
    std::string out, err;
};

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

// Runs cpc-bake in `dir` with `args`; `env` is prepended (e.g. "VAR=value ").
Run bake(const std::string& args, const std::string& dir, const std::string& env = "") {
    const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
    const std::string cmd =
        "cd '" + dir + "' && " + env + "'" + CPC_BAKE + "' " + args + " >'" + out + "' 2>'" + err + "'";
    const int status = std::system(cmd.c_str());
    Run r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return r;
}

// stderr without its progress lines, which a phase that runs five seconds prints when stderr is no
// terminal (a slow machine, a sanitized build): what is left is warnings and errors.
std::string without_progress(const std::string& err) {
    static const std::regex progress(R"(cpc-bake: [a-z ]+ [0-9]+% \([0-9]+ s\)\n)");
    return std::regex_replace(err, progress, "");
}

// Bakes `warned` and then `clean` in dir, each with --json: the first warns, on stderr and in the
// JSON's warnings, with every one of `words`; the second warns of nothing.
void check_warns_only_first(const std::string& dir, const std::string& warned, const std::string& clean,
                            const std::vector<std::string>& words) {
    Run r = bake(warned + " --json", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Catch::Contains("cpc-bake: warning: "));
    for (const std::string& w : words) {
        CHECK_THAT(r.err, Catch::Contains(w));
        CHECK_THAT(r.out, Catch::Contains(w));
    }
    r = bake(clean + " --json", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(without_progress(r.err), !Catch::Contains("warning"));
    CHECK_THAT(r.out, Catch::Contains("\"warnings\": []"));
}

std::size_t index_of(const cpc_test::Ply& ply, const std::string& name) {
    for (std::size_t i = 0; i < ply.vertex_properties.size(); ++i)
        if (ply.vertex_properties[i] == name) return i;
    FAIL("no property " << name);
    return 0;
}

}  // namespace

TEST_CASE("cpc-bake with no mesh writes the built-in torus into the current folder", "[cli]") {
    const std::string dir = cpc_test::temp_dir("cli");
    const Run r = bake("--seed 3", dir);
    REQUIRE(r.code == 0);
    CHECK(without_progress(r.err).empty());
    CHECK_THAT(r.out, Catch::Contains("wrote") && Catch::Contains("builtin-torus.cpc.ply"));
    CHECK_THAT(r.out, Catch::Contains("multipliers") && Catch::Contains("vertex updates"));
    // Counts of one read as English: the torus is closed and of one piece.
    CHECK_THAT(r.out, Catch::Contains("40960 vertices, 81920 triangles, 0 boundary edges, 1 component\n"));
    // The engine line names the engine that ran, not auto's table of figures (--json has those).
    const std::size_t engine = r.out.find("\nengine      ");
    REQUIRE(engine != std::string::npos);
    const std::string engine_line = r.out.substr(engine + 1, r.out.find('\n', engine + 1) - engine - 1);
    CHECK(engine_line.size() < 300);
    CHECK_THAT(engine_line, Catch::StartsWith("engine      the opencl engine ran this job (auto, by speed") ||
                                Catch::StartsWith("engine      the reference engine ran this job (auto, by speed"));
    CHECK_THAT(engine_line, !Catch::Contains("per million updates"));
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/builtin-torus.cpc.ply");
    CHECK(ply.binary);
    CHECK(ply.vertices == 320 * 128);
    const std::size_t q = index_of(ply, "q"), lnq = index_of(ply, "lnq");
    index_of(ply, "red");
    for (const auto& v : ply.vertex_values) {
        REQUIRE(v[q] > 0);
        REQUIRE(std::isfinite(v[lnq]));
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --json reports parameters, counts and seconds", "[cli]") {
    const std::string dir = cpc_test::temp_dir("cli");
    const Run r = bake("--builtin icosphere --l 0.05 --L-frac 0.1 --law gamma --gamma-k 3 --pattern smooth "
                       "--seed 9 --threads 2 --ascii --json -o ico.ply",
                       dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("\"synthesis\""));
    CHECK_THAT(r.out, Catch::Contains("\"l\": 0.05"));
    CHECK_THAT(r.out, Catch::Contains("\"name\": \"gamma\""));
    CHECK_THAT(r.out, Catch::Contains("\"k\": 3.0"));
    CHECK_THAT(r.out, Catch::Contains("\"pattern\": \"smooth\""));
    CHECK_THAT(r.out, Catch::Contains("\"metric\": \"fmm\""));  // the default
    CHECK_THAT(r.out, Catch::Contains("\"seed\": 9"));
    CHECK_THAT(r.out, Catch::Contains("\"engine\": \""));
    CHECK_THAT(r.out, Catch::Contains("\"engine_description\": \""));
    CHECK_THAT(r.out, Catch::Contains("\"vertex_updates\""));
    CHECK_THAT(r.out, Catch::Contains("ico.ply"));
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/ico.ply");
    CHECK(!ply.binary);
    CHECK(ply.vertices == 40962);
    // The same seed gives the same texture; a run on one thread agrees.
    const Run again = bake("--builtin icosphere --l 0.05 --L-frac 0.1 --law gamma --gamma-k 3 --pattern smooth "
                           "--seed 9 --threads 1 --ascii -q -o ico1.ply",
                           dir);
    REQUIRE(again.code == 0);
    CHECK(again.out.empty());
    CHECK(slurp(dir + "/ico.ply") == slurp(dir + "/ico1.ply"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake, cpc-analyze and cpc-fit --json stay valid JSON when a path is not UTF-8", "[cli][analyze]") {
    // A Latin-1 name from an archive: the JSON library threw after the outputs were written
    // (cpc-bake exited 1 with no JSON; cpc-analyze aborted).  Its bad bytes now read U+FFFD.
    const std::string dir = cpc_test::temp_dir("cli-latin1");
    // A grid fine enough that cpc-analyze has distance bins between 2l and L/2 to fit.
    const int n = 24;
    std::string obj;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            obj += "v " + std::to_string(double(i) / n) + " " + std::to_string(double(j) / n) + " 0\n";
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = (n + 1) * j + i + 1;
            obj += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + n + 2) + " " +
                   std::to_string(a + n + 1) + "\n";
        }
    cpc_test::write_text(dir + "/sc\xe9ne.obj", obj);
    const Run r = bake("'sc\xe9ne.obj' --l-edges 0.5 --json -o 'f\xe9.ply'", dir);
    REQUIRE(r.code == 0);
    nlohmann::json j;
    REQUIRE_NOTHROW(j = nlohmann::json::parse(r.out));
    CHECK(j["mesh"]["source"] == "sc\xef\xbf\xbdne.obj");
    CHECK(std::filesystem::exists(dir + "/f\xe9.ply"));
    const std::string tools = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/'));
    const std::string cmd =
        "cd '" + dir + "' && '" + tools + "/cpc-analyze' 'f\xe9.ply' --l-edges 0.5 --json >a.json 2>/dev/null";
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK_NOTHROW(nlohmann::json::parse(slurp(dir + "/a.json")));
    // cpc-fit's report names its input too.
    const std::string fit = "cd '" + dir + "' && '" + tools + "/cpc-fit' 'f\xe9.ply' --json >f.json 2>/dev/null";
    const int fitted = std::system(fit.c_str());
    REQUIRE(WIFEXITED(fitted));
    CHECK(WEXITSTATUS(fitted) == 0);
    REQUIRE_NOTHROW(j = nlohmann::json::parse(slurp(dir + "/f.json")));
    CHECK(j["input"] == "f\xef\xbf\xbd.ply");
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake refuses an output named for another format than the one written", "[cli][outputs]") {
    // `-o scan.obj` wrote a PLY under an OBJ's name, `--gltf t.gltf` binary glTF, `--atlas t.png` an EXR.
    const std::string dir = cpc_test::temp_dir("cli-ext");
    struct Case {
        const char* flags;
        const char* message;
    };
    for (const Case& c : {Case{"-o scan.obj", "the PLY 'scan.obj' is written as PLY, not OBJ: name it scan.ply"},
                          Case{"--atlas t.png", "the EXR atlas 't.png' is written as EXR, not PNG: name it t.exr"},
                          Case{"--preview p.exr", "the preview 'p.exr' is written as PNG, not EXR: name it p.png"},
                          Case{"--gltf g.gltf", "the glTF 'g.gltf' is written as GLB, not GLTF: name it g.glb"}}) {
        INFO(c.flags);
        const Run r = bake(std::string("--builtin icosphere --subdivisions 2 --atlas-size 64 ") + c.flags, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains(c.message));
        CHECK(std::filesystem::is_empty(dir));  // nothing written
    }
    // Names without an extension, or of the format written in any case, are the user's choice.
    const Run r = bake("--builtin icosphere --subdivisions 2 -q --atlas-size 64 -o OUT.PLY --atlas tex --preview p", dir);
    CHECK(r.code == 0);
    for (const char* name : {"OUT.PLY", "tex", "tex.obj", "p"}) CHECK(std::filesystem::exists(dir + "/" + name));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake bakes a real scan", "[cli][shared]") {
    const std::string bunny = cpc_test::shared_mesh("bunny.obj");
    if (bunny.empty()) {
        cpc_test::cannot_run("shared mesh bunny.obj not found");
        return;
    }
    const std::string dir = cpc_test::temp_dir("cli");
    const Run r = bake("'" + bunny + "' -o bunny.ply --json", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("\"vertices\": 35947"));
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/bunny.ply");
    CHECK(ply.vertices == 35947);
    CHECK(ply.faces == 69451);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --atlas writes the EXR, the OBJ + MTL beside it, a PLY with s, t and a preview", "[cli][atlas]") {
    const std::string dir = cpc_test::temp_dir("cli-atlas");
    const Run r = bake("--builtin icosphere --subdivisions 3 --atlas-size 256 --atlas tex.exr --preview look.png "
                       "--exr-channels q,lnq --views 2 --preview-size 64 -o m.ply --json",
                       dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    for (const char* f : {"tex.exr", "tex.obj", "tex.mtl", "tex_colour.png", "m.ply", "look.png"})
        CHECK(std::filesystem::exists(dir + "/" + f));
    // The material's colour is the colour texture, not the data (Q above 1 would render blown out).
    CHECK_THAT(slurp(dir + "/tex.mtl"), Catch::Contains("map_Kd tex_colour.png\n"));
    CHECK(slurp(dir + "/tex_colour.png").substr(1, 3) == "PNG");
    CHECK_THAT(slurp(dir + "/tex.obj"), Catch::Contains("mtllib tex.mtl"));
    const std::string png = slurp(dir + "/look.png");
    REQUIRE(png.size() > 8);
    CHECK(png.substr(1, 3) == "PNG");
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/m.ply");
    CHECK(index_of(ply, "s") > 0);
    CHECK(index_of(ply, "t") > 0);
    CHECK(ply.vertices >= 642u);  // seams split the icosphere's 642 vertices
    CHECK(ply.faces == 1280u);
    CHECK_THAT(r.out, Catch::Contains("\"efficiency\""));
    CHECK_THAT(r.out, Catch::Contains("\"uvs\": \"generated\""));
    CHECK_THAT(r.out, Catch::Contains("\"exr\""));
    // 32-bit q and lnq stored as they are by default; zip, or half floats, compress.
    CHECK(Imf::InputFile((dir + "/tex.exr").c_str()).header().compression() == Imf::NO_COMPRESSION);
    for (const char* flags : {"--exr-compression zip", "--half"}) {
        INFO(flags);
        const Run z = bake(std::string("--builtin icosphere --subdivisions 2 --atlas-size 64 --atlas z.exr -o z.ply -q ") +
                               flags,
                           dir);
        REQUIRE(z.code == 0);
        CHECK(Imf::InputFile((dir + "/z.exr").c_str()).header().compression() == Imf::ZIP_COMPRESSION);
    }

    SECTION("bad atlas flags and unwritable outputs are refused") {
        Run bad = bake("--builtin icosphere --subdivisions 2 --atlas t.exr --exr-channels q,depth", dir);
        CHECK(bad.code == 2);
        CHECK_THAT(bad.err, Catch::Contains("depth"));
        bad = bake("--builtin icosphere --subdivisions 2 --atlas t.exr --exr-compression piz", dir);
        CHECK(bad.code == 2);
        CHECK_THAT(bad.err, Catch::Contains("--exr-compression"));
        bad = bake("--builtin icosphere --subdivisions 2 --atlas t.exr --uv mesh", dir);
        CHECK(bad.code == 2);
        CHECK_THAT(bad.err, Catch::Contains("no uvs"));
        bad = bake("--builtin icosphere --subdivisions 2 --atlas-size 8 --atlas t.exr", dir);
        CHECK(bad.code == 2);
        bad = bake("--builtin icosphere --subdivisions 2 --atlas-size 64 --atlas missing/t.exr", dir);
        CHECK(bad.code == 4);
        CHECK(!std::filesystem::exists(dir + "/missing"));
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake's MTL names a colour texture that exists and holds a colour map of the EXR's ln Q", "[cli][atlas]") {
    const std::string dir = cpc_test::temp_dir("cli-material");
    const int res = 128;
    const Run r = bake("--builtin icosphere --subdivisions 3 --atlas-size " + std::to_string(res) +
                           " --atlas tex.exr --exr-channels q,lnq --colormap grey -o m.ply -q",
                       dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    const std::string mtl = slurp(dir + "/tex.mtl");
    std::smatch kd;
    REQUIRE(std::regex_search(mtl, kd, std::regex("map_Kd ([^\n]+)\n")));
    const std::string texture = dir + "/" + kd[1].str();
    REQUIRE(std::filesystem::is_regular_file(texture));
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, texture.c_str()) != 0);
    REQUIRE(png.width == unsigned(res));
    REQUIRE(png.height == unsigned(res));
    png.format = PNG_FORMAT_RGB;
    std::vector<uint8_t> rgb(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, rgb.data(), 0, nullptr) != 0);

    std::vector<float> q(std::size_t(res) * res), lnq(q.size());
    Imf::InputFile exr((dir + "/tex.exr").c_str());
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(q.data()), sizeof(float), sizeof(float) * res));
    fb.insert("lnq", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(lnq.data()), sizeof(float), sizeof(float) * res));
    exr.setFrameBuffer(fb);
    exr.readPixels(0, res - 1);
    // The same texels (PNG and EXR both run top row first): grey levels that never fall as ln Q rises,
    // spread over most of the range.  Raw Q as a colour would clip at 1: a third of the texels white.
    std::vector<std::pair<float, int>> by_lnq;
    std::size_t white = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
        REQUIRE(rgb[3 * i] == rgb[3 * i + 1]);
        REQUIRE(rgb[3 * i + 1] == rgb[3 * i + 2]);
        REQUIRE(std::log(q[i]) == Approx(lnq[i]).margin(1e-4));
        by_lnq.emplace_back(lnq[i], rgb[3 * i]);
        white += rgb[3 * i] == 255;
    }
    std::sort(by_lnq.begin(), by_lnq.end());
    std::size_t falls = 0;
    for (std::size_t i = 1; i < by_lnq.size(); ++i) falls += by_lnq[i].second < by_lnq[i - 1].second;
    CHECK(falls == 0);
    CHECK(by_lnq.back().second - by_lnq.front().second > 200);
    CHECK(white < q.size() / 20);  // the 99th percentile and above, and no more
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --atlas writes the same files byte for byte on any thread count", "[cli][atlas]") {
    const std::string dir = cpc_test::temp_dir("cli-atlas-threads");
    const char* files[] = {"tex.exr", "tex.obj", "tex.mtl", "tex_colour.png", "m.ply", "look.png"};
    std::map<std::string, std::string> first;
    for (int threads : {1, 2, 3}) {
        INFO("threads " << threads);
        const Run r = bake("--builtin icosphere --subdivisions 3 --atlas-size 512 --atlas tex.exr --preview look.png "
                           "--exr-channels q,lnq --views 2 --preview-size 64 -o m.ply -q --threads " +
                               std::to_string(threads),
                           dir);
        INFO(r.err);
        REQUIRE(r.code == 0);
        for (const char* f : files) {
            INFO(f);
            const std::string bytes = slurp(dir + "/" + f);
            REQUIRE(!bytes.empty());
            if (threads == 1)
                first[f] = bytes;
            else
                CHECK(bytes == first[f]);
        }
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake warns when most triangles have no area, and names float far from the origin", "[cli]") {
    // A grid of 24 x 24 points 0.01 apart in a binary PLY of 4-byte floats: near the origin a
    // surface; 10^6 away, where float steps by 0.0625, its points fall onto a few (a georeferenced
    // scan saved in float), and nearly every triangle has no area.  It was baked without a word.
    const std::string dir = cpc_test::temp_dir("cli-degenerate");
    const auto write_grid = [&](const std::string& name, float offset) {
        const int n = 24;
        std::ofstream ply(dir + "/" + name, std::ios::binary);
        ply << "ply\nformat binary_little_endian 1.0\nelement vertex " << n * n
            << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << 2 * (n - 1) * (n - 1)
            << "\nproperty list uchar int vertex_indices\nend_header\n";
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const float p[3] = {offset + 0.01f * float(i), offset + 0.01f * float(j), 0.0f};
                ply.write(reinterpret_cast<const char*>(p), sizeof p);
            }
        for (int j = 0; j + 1 < n; ++j)
            for (int i = 0; i + 1 < n; ++i) {
                const int v = j * n + i;
                const int32_t faces[2][3] = {{v, v + 1, v + n + 1}, {v, v + n + 1, v + n}};
                for (const auto& f : faces) {
                    ply.put(3);
                    ply.write(reinterpret_cast<const char*>(f), sizeof f);
                }
            }
    };
    write_grid("near.ply", 0.0f);
    write_grid("far.ply", 1e6f);
    check_warns_only_first(dir, "far.ply --l 0.02 --L 0.1 -o far.cpc.ply", "near.ply --l 0.02 --L 0.1 -o near.cpc.ply",
                           {"have no area", "from the origin", "single precision"});
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake warns when the mesh is cut where its vertices lie on others (split uv seams)", "[cli]") {
    // A strip of 8 x 1 unit squares; cut.obj splits it between its 4th and 5th square, as files
    // whose vertices are split along uv seams do.  Distances stop at the cut, so the texture
    // breaks along it: the warning says so and names the remedy.
    const std::string dir = cpc_test::temp_dir("cli-coincident");
    const auto write_strip = [&](const std::string& name, bool cut) {
        std::ofstream obj(dir + "/" + name);
        for (int i = 0; i <= 8; ++i) obj << "v " << i << " 0 0\nv " << i << " 1 0\n";
        if (cut) obj << "v 4 0 0\nv 4 1 0\n";  // vertices 19, 20: the right half's copies of 9, 10
        for (int i = 0; i < 8; ++i) {
            int a = 2 * i + 1, b = 2 * i + 2, c = 2 * i + 3, d = 2 * i + 4;
            if (cut && i == 4) a = 19, b = 20;
            obj << "f " << a << " " << c << " " << d << "\nf " << a << " " << d << " " << b << "\n";
        }
    };
    write_strip("cut.obj", true);
    write_strip("whole.obj", false);
    check_warns_only_first(dir, "cut.obj --l 0.2 --L 1 -o cut.ply", "whole.obj --l 0.2 --L 1 -o whole.ply",
                           {"2 of the mesh's vertices lie exactly on others", "merge the vertices"});
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake warns when a mesh's own uvs leave part of the surface outside the unit square", "[cli][atlas]") {
    // Two unit squares side by side; tiled.obj's uvs run on into the next tile, u from 0 to 1 and
    // 1 to 2 (as tiled or UDIM uvs do), so half the surface has no texels of its own; inside.obj
    // keeps both halves in the square.  The half outside was baked without a word.
    const std::string dir = cpc_test::temp_dir("cli-unmapped");
    const auto write_strip = [&](const std::string& name, double scale) {
        std::ofstream obj(dir + "/" + name);
        obj << "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n";
        for (int i = 0; i <= 2; ++i) obj << "vt " << i * scale << " 0\nvt " << i * scale << " " << scale << "\n";
        obj << "f 1/1 2/3 5/4\nf 1/1 5/4 4/2\nf 2/3 3/5 6/6\nf 2/3 6/6 5/4\n";
    };
    write_strip("tiled.obj", 1.0);
    write_strip("inside.obj", 0.5);
    check_warns_only_first(dir, "tiled.obj --l 0.1 --L 1 --atlas-size 64 --atlas t.exr -o t.ply",
                           "inside.obj --l 0.1 --L 1 --atlas-size 64 --atlas i.exr -o i.ply",
                           {"50% of the mesh's surface has its own uvs outside the unit square", "--uv generate"});
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake warns when a mesh's own uvs overlap and names --uv generate", "[cli][atlas]") {
    const std::string dir = cpc_test::temp_dir("cli-overlap");
    // Two unit squares whose uvs cover the same half of the texture.
    {
        std::ofstream obj(dir + "/overlap.obj");
        obj << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3 1 0\nv 2 1 0\n"
               "vt 0 0\nvt 0.5 0\nvt 0.5 0.5\nvt 0 0.5\n"
               "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 5/1 6/2 7/3\nf 5/1 7/3 8/4\n";
    }
    Run r = bake("overlap.obj --l 0.1 --L 1 --atlas-size 64 --atlas o.exr -o o.ply --json", dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Catch::Contains("warning") && Catch::Contains("overlap") && Catch::Contains("--uv generate"));
    CHECK_THAT(r.out, Catch::Contains("\"uvs\": \"mesh\""));
    CHECK_THAT(r.out, Catch::Contains("\"charts\": 2"));
    CHECK_THAT(r.out, Catch::Contains("\"overlapping_texels\": 1024"));  // 32 x 32 texel centres
    CHECK_THAT(r.out, Catch::Contains("--uv generate"));                  // in the JSON's warnings
    r = bake("overlap.obj --l 0.1 --L 1 --atlas-size 64 --atlas o.exr -o o.ply", dir);  // the text report
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("the mesh's uvs (2 islands, 0 mirrored, 1024 overlapping texels)"));
    CHECK_THAT(r.err, Catch::Contains("--uv generate"));
    r = bake("overlap.obj --l 0.1 --L 1 --atlas-size 64 --atlas g.exr -o g.ply --uv generate --json", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, !Catch::Contains("warning"));
    CHECK_THAT(r.out, Catch::Contains("\"overlapping_texels\": 0"));
    CHECK_THAT(r.out, Catch::Contains("\"warnings\": []"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake bakes an atlas and a preview of the bunny in a few seconds", "[cli][atlas][shared]") {
    const std::string bunny = cpc_test::shared_mesh("bunny.obj");
    if (bunny.empty()) {
        cpc_test::cannot_run("shared mesh bunny.obj not found");
        return;
    }
    const std::string dir = cpc_test::temp_dir("cli-bunny");
    const Run r = bake("'" + bunny + "' --atlas bunny.exr --preview bunny.png --json -q", dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    for (const char* f : {"bunny.exr", "bunny.obj", "bunny.mtl", "bunny.cpc.ply", "bunny.png"})
        CHECK(std::filesystem::exists(dir + "/" + f));
    CHECK_THAT(r.out, Catch::Contains("\"flipped_triangles\": 0"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --c-map and friends vary the parameters over the surface", "[cli][maps]") {
    const std::string dir = cpc_test::temp_dir("cli-maps");
    auto expected_multipliers = [](const std::string& json) {
        const size_t at = json.find("\"expected_multipliers\":");
        REQUIRE(at != std::string::npos);
        return std::stod(json.substr(at + 23));
    };
    const Run plain = bake("--builtin icosphere --subdivisions 4 --json -o a.ply", dir);
    REQUIRE(plain.code == 0);
    const Run mapped = bake("--builtin icosphere --subdivisions 4 --c-map height:z:0.25:4 --json -o b.ply", dir);
    INFO(mapped.err);
    REQUIRE(mapped.code == 0);
    CHECK(expected_multipliers(mapped.out) / expected_multipliers(plain.out) == Approx(2.125).epsilon(0.05));
    // A per-vertex scalar of a PLY as the source.
    cpc_test::write_text(dir + "/q.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                          "property float z\nproperty float quality\nelement face 2\n"
                                          "property list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 2\n"
                                          "1 1 0 3\n0 1 0 4\n3 0 1 2\n3 0 2 3\n");
    Run r = bake("q.ply --l 0.05 --L 0.5 --sigma-map property:quality:0.5:1.5 --L-map distance:0,0,0:1:0.8 -o q.out.ply", dir);
    INFO(r.err);
    CHECK(r.code == 0);
    r = bake("--builtin torus --c-map curvature:mean:0.5:2 -o t.ply", dir);
    CHECK(r.code == 0);
    r = bake("q.ply --l 0.05 --L 0.5 --c-map property:confidence:1:2 -o q.out.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("quality"));
    r = bake("--builtin icosphere --subdivisions 2 --c-map height:w:1:2", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("axis"));
    r = bake("--builtin icosphere --subdivisions 2 --l-map height:z:1", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("SOURCE:ARGUMENT:LOW:HIGH"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --curvature-density on a small sphere; cpc-analyze over realisations", "[cli][curvature]") {
    const std::string dir = cpc_test::temp_dir("cli-curvature");
    auto number = [](const std::string& json, const std::string& key) {
        const size_t at = json.find("\"" + key + "\":");
        REQUIRE(at != std::string::npos);
        return std::stod(json.substr(json.find(':', at) + 1));
    };
    const std::string sphere = "--builtin icosphere --subdivisions 3 --l 0.5 --L 3 --json --device reference ";
    const Run plain = bake(sphere + "-o a.ply", dir);
    REQUIRE(plain.code == 0);
    const Run adapted = bake(sphere + "--curvature-density --save-preset k.json -o b.ply", dir);
    INFO(adapted.err);
    REQUIRE(adapted.code == 0);
    CHECK_THAT(adapted.out, Catch::Contains("\"curvature_density\": true"));
    // On the unit sphere the density grows by the mean of (t / sin t)^2, t = r / 2, over the scale law.
    double factor = 0;
    for (int i = 0; i < 2000; ++i) {
        const double r = 0.5 * std::pow(6.0, (i + 0.5) / 2000), t = r / 2;
        factor += std::pow(t / std::sin(t), 2) / (r * r) * std::log(6.0) / 2000;
    }
    factor /= (4.0 - 1.0 / 9) / 2;
    CHECK(number(adapted.out, "expected_multipliers") / number(plain.out, "expected_multipliers") ==
          Approx(factor).epsilon(0.01));
    CHECK_THAT(slurp(dir + "/k.json"), Catch::Contains("\"curvature_density\": true"));
    Run r = bake("--builtin icosphere --subdivisions 3 --preset k.json -o c.ply", dir);
    REQUIRE(r.code == 0);
    CHECK(slurp(dir + "/b.ply") == slurp(dir + "/c.ply"));
    r = bake("--builtin icosphere --subdivisions 3 --curvature-density --anisotropy 3 -o d.ply", dir);
    CHECK(r.code == 0);
    // Several realisations: moments with standard errors across them.
    const std::string analyze = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/cpc-analyze";
    const std::string cmd = "cd '" + dir + "' && '" + analyze + "' a.ply b.ply c.ply --l 0.5 --L 3 --json > out.json";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const std::string out = slurp(dir + "/out.json");
    CHECK(number(out, "fields") == 3);
    for (const char* key : {"\"mean_log_q\"", "\"var_log_q\"", "\"mean_q\"", "\"se\""}) CHECK_THAT(out, Catch::Contains(key));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --displace: the terrain preset writes its relief", "[cli][displace][presets]") {
    const std::string dir = cpc_test::temp_dir("cli-displace");
    const std::string terrain = std::string("--builtin icosphere --subdivisions 3 --preset '") + CPC_PRESETS +
                                "/terrain.json' --json ";
    const Run relief = bake(terrain + "--atlas t.exr --atlas-size 64 -o t.ply", dir);
    INFO(relief.err);
    REQUIRE(relief.code == 0);
    CHECK_THAT(relief.out, Catch::Contains("\"displace\": 0.03"));
    REQUIRE(bake(terrain + "--displace 0 -o f.ply", dir).code == 0);
    const cpc_test::Ply moved = cpc_test::read_ply(dir + "/t.ply"), flat = cpc_test::read_ply(dir + "/f.ply");
    const std::size_t lnq = index_of(flat, "lnq");
    // On the unit sphere the normals point outwards: each vertex rises by 0.03 diagonals times
    // ln Q normalised to [0, 1] (vertices split on seams repeat, so compare by position).
    const size_t at = relief.out.find("\"bbox_diagonal\":");
    REQUIRE(at != std::string::npos);
    const double diagonal = std::stod(relief.out.substr(relief.out.find(':', at) + 1));
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& row : flat.vertex_values) lo = std::min(lo, row[lnq]), hi = std::max(hi, row[lnq]);
    double worst = 0;
    for (std::size_t v = 0; v < flat.vertices; ++v) {
        const auto& a = flat.vertex_values[v];
        const double rise = 0.03 * diagonal * (a[lnq] - lo) / (hi - lo);
        bool found = false;
        for (const auto& b : moved.vertex_values) {
            const double ra = std::hypot(a[0], a[1], a[2]), rb = std::hypot(b[0], b[1], b[2]);
            if (std::fabs(b[lnq] - a[lnq]) > 0 || std::fabs((a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (ra * rb) - 1) > 1e-6)
                continue;
            worst = std::max(worst, std::fabs(rb - ra - rise));
            found = true;
            break;
        }
        REQUIRE(found);
    }
    CHECK(worst < 2e-3 * 0.03 * diagonal);  // float files, and normals a hair off radial
    const std::string obj = slurp(dir + "/t.obj");
    CHECK(obj.find("v ") != std::string::npos);
    Run r = bake("--builtin icosphere --subdivisions 2 --displace 0.1 --channels 3 -o c.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("one-channel"));
    r = bake("--builtin icosphere --subdivisions 2 --displace nan -o n.ply", dir);
    CHECK(r.code == 2);
    r = bake("--builtin icosphere --subdivisions 2 --displace 0.1 --preview x.png --bake texel -o x.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("displaced"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake whose bake fails while the PLY and OBJ are being written leaves no file", "[cli][output]") {
    // The texel bake of a displaced field is refused after the mesh's files have started.
    const std::string dir = cpc_test::temp_dir("cli-bake-fails");
    const Run r = bake("--builtin icosphere --subdivisions 4 --displace 0.1 --bake texel --atlas x.exr "
                       "--atlas-size 256 --preview x.png -o x.ply",
                       dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("displaced"));
    CHECK(std::filesystem::is_empty(dir));  // no output, no staging folder left
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --up: a Z-up mesh file stands upright by default, the built-ins keep y", "[cli][up]") {
    const std::string dir = cpc_test::temp_dir("cli-up");
    // A pyramid three times as tall as wide standing on its base in the xy plane: a Z-up scan.
    cpc_test::write_text(dir + "/zup.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 3\n"
                                           "f 1 3 2\nf 1 4 3\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n");
    auto preview = [&](const std::string& mesh, const std::string& up) {
        const Run r = bake(mesh + " --l 0.2 --L 1 -q --preview p.png --preview-size 48 --views 2 -o m.ply " + up, dir);
        INFO(mesh << " " << up << ": " << r.err);
        REQUIRE(r.code == 0);
        return slurp(dir + "/p.png");
    };
    const std::string standing = preview("zup.obj", "--up z");
    CHECK(preview("zup.obj", "") == standing);  // auto, the default for a file, finds the base
    CHECK(preview("zup.obj", "--up auto") == standing);
    CHECK(preview("zup.obj", "--up y") != standing);  // lying on its side
    const std::string builtin = "--builtin torus";
    CHECK(preview(builtin, "") == preview(builtin, "--up y"));
    CHECK(preview(builtin, "") != preview(builtin, "--up z"));
    const Run bad = bake("zup.obj --up w -q -o m.ply", dir);
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Catch::Contains("--up"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake colour textures, oriented patterns and colour maps", "[cli][channels][orientation]") {
    const std::string dir = cpc_test::temp_dir("cli-colour");
    Run r = bake("--builtin icosphere --subdivisions 3 --channels 3 --correlation 0.3 --atlas c.exr --atlas-size 64 "
                 "--preview c.png --preview-size 32 --views 1 -o c.ply",
                 dir);
    INFO(r.err);
    CHECK(r.code == 0);
    CHECK(std::filesystem::exists(dir + "/c.exr"));
    CHECK(std::filesystem::exists(dir + "/c.png"));
    r = bake("--builtin icosphere --subdivisions 3 --anisotropy 4 --orientation-axis 0,0,1 --colormap sea -o o.ply", dir);
    CHECK(r.code == 0);
    // A direction field from the file's own per-vertex properties.
    cpc_test::write_text(dir + "/d.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                          "property float z\nproperty float dx\nproperty float dy\nproperty float dz\n"
                                          "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                                          "0 0 0 1 0 0\n1 0 0 1 0 0\n1 1 0 1 1 0\n0 1 0 0 1 0\n3 0 1 2\n3 0 2 3\n");
    r = bake("d.ply --l 0.05 --L 0.5 --anisotropy 3 --orientation-property dx,dy,dz -o d.out.ply", dir);
    INFO(r.err);
    CHECK(r.code == 0);
    r = bake("d.ply --l 0.05 --L 0.5 --anisotropy 3 --orientation-property dx,dy,dw -o d.out.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("dw"));
    r = bake("--builtin torus --anisotropy 4 --orientation-curvature max -o k.ply", dir);
    CHECK(r.code == 0);
    r = bake("--builtin torus --anisotropy 4 --orientation-curvature mid -o k.ply", dir);
    CHECK(r.code == 2);
    r = bake("--builtin icosphere --subdivisions 2 --anisotropy 0.5", dir);
    CHECK(r.code == 2);
    r = bake("--builtin icosphere --subdivisions 2 --channels 2", dir);
    CHECK(r.code == 2);
    r = bake("--builtin icosphere --subdivisions 2 --colormap plaid -o p.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("flame"));
    CHECK(!std::filesystem::exists(dir + "/p.ply"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake presets: saved, read back to the same texture, shipped ones run", "[cli][presets]") {
    const std::string dir = cpc_test::temp_dir("cli-presets");
    Run r = bake("--builtin icosphere --subdivisions 3 --law logpoisson --lp-lambda 1.5 --pattern cone --L 0.7 "
                 "--c-map height:z:0.5:2 --seed 4 --save-preset p.json -o a.ply",
                 dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    const std::string preset = slurp(dir + "/p.json");
    CHECK_THAT(preset, Catch::Contains("\"law\": \"logpoisson\""));
    CHECK_THAT(preset, Catch::Contains("\"L\": 0.7"));
    CHECK_THAT(preset, Catch::Contains("height:z:0.5:2"));
    r = bake("--builtin icosphere --subdivisions 3 --preset p.json -o b.ply", dir);
    REQUIRE(r.code == 0);
    CHECK(slurp(dir + "/a.ply") == slurp(dir + "/b.ply"));
    // A flag beside the preset wins.
    r = bake("--builtin icosphere --subdivisions 3 --preset p.json --seed 5 -o c.ply", dir);
    REQUIRE(r.code == 0);
    CHECK(slurp(dir + "/a.ply") != slurp(dir + "/c.ply"));
    for (const char* shipped : {"marble", "lichen", "terrain"}) {
        INFO(shipped);
        r = bake(std::string("--builtin icosphere --subdivisions 5 --preset '") + CPC_PRESETS + "/" + shipped +
                     ".json' -o s.ply",
                 dir);
        CHECK(r.code == 0);
    }
    cpc_test::write_text(dir + "/bad.json", "{\"sigmma\": 0.4}");
    r = bake("--builtin icosphere --subdivisions 2 --preset bad.json", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("sigmma"));
    CHECK_THAT(r.err, Catch::Contains("sigma"));
    cpc_test::write_text(dir + "/type.json", "{\"sigma\": \"wide\"}");
    r = bake("--builtin icosphere --subdivisions 2 --preset type.json", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("wrong type"));
    cpc_test::write_text(dir + "/law.json", "{\"law\": \"cauchy\"}");
    r = bake("--builtin icosphere --subdivisions 2 --preset law.json", dir);
    CHECK(r.code == 2);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake refuses bad flags and bad meshes with a message and an exit code", "[cli]") {
    const std::string dir = cpc_test::temp_dir("cli");
    Run r = bake("--help", dir);
    CHECK(r.code == 0);
    for (const char* flag : {"--l ", "--L ", "--l-edges", "--L-frac", "--c ", "--law", "--sigma", "--pattern", "--seed",
                             "--threads", "--json", "--metric", "-o,--output"})
        CHECK_THAT(r.out, Catch::Contains(flag));

    r = bake("--frobnicate", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("frobnicate"));
    r = bake("--law cauchy", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("cauchy"));
    r = bake("--c -1", dir);
    CHECK(r.code == 2);
    // The built-in mesh's flags where they would do nothing.
    r = bake("--builtin torus --subdivisions 3", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("--subdivisions refines the built-in icosphere"));
    cpc_test::write_text(dir + "/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    for (const char* flags : {"tri.obj --builtin icosphere", "tri.obj --subdivisions 2"}) {
        r = bake(flags, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("with the mesh 'tri.obj' it would do nothing"));
    }
    r = bake("--l 0.5 --L 0.1", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("l must be smaller than L"));
    // A tiny scale is printed as it is (it read "L = 0.000000"), and the hint names the flags of
    // the units given (it said --l-edges to a user who gave --l).
    r = bake("--L 1e-9", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("L = 1e-09)") && Catch::Contains("lower --l-edges or raise --L\n"));
    r = bake("--l 10", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("(l = 10, L = ") && Catch::Contains("lower --l or raise --L-frac\n"));
    r = bake("--l 0.1 --l-edges 3", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("excludes"));
    r = bake("--sigma 0", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("sigma"));
    // A flag where a value belongs is refused, not taken as a file name: `--preview --json` wrote
    // a preview named "--json" and printed no JSON.
    for (const char* flags : {"--builtin icosphere --subdivisions 2 --preview --json",
                              "--builtin icosphere --subdivisions 2 -o --ascii", "--atlas -o x.ply"}) {
        INFO(flags);
        r = bake(flags, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("expected a value, got the flag"));
    }
    CHECK(!std::filesystem::exists(dir + "/--json"));
    CHECK(!std::filesystem::exists(dir + "/--ascii"));
    CHECK(!std::filesystem::exists(dir + "/-o"));

    r = bake("missing.obj", dir);
    CHECK(r.code == 3);  // an unreadable mesh, as the README says
    CHECK_THAT(r.err, Catch::Contains("mesh file not found: missing.obj"));
    cpc_test::write_text(dir + "/broken.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
    r = bake("broken.off -o out.ply", dir);
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("broken.off"));
    cpc_test::write_text(dir + "/notes.txt", "hello\n");
    r = bake("notes.txt -o out.ply", dir);
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("unsupported mesh format"));
    CHECK(!std::filesystem::exists(dir + "/out.ply"));

    r = bake("-o no/such/folder/out.ply", dir);
    CHECK(r.code == 4);
    CHECK_THAT(r.err, Catch::Contains("no/such/folder"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake --device picks the engine, and without OpenCL auto falls back and says so", "[cli][opencl]") {
    const std::string dir = cpc_test::temp_dir("cli");
    Run r = bake("--list-devices", dir);
    CHECK(r.code == 0);
    CHECK(!r.out.empty());
    r = bake("--device reference --json -o ref.ply", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("\"engine\": \"reference\""));
    r = bake("--device banana", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("banana"));
    r = bake("--device 999", dir);
    CHECK(r.code == 2);  // a flag naming a device that is not there
    CHECK_THAT(r.err, Catch::Contains("CPC_ERROR_NO_DEVICE") && Catch::Contains("device 999 does not exist") &&
                          Catch::Contains(" found"));
    // An ICD loader that finds no vendor: no platform at all.
    const std::string no_icd = "OCL_ICD_VENDORS='" + dir + "/none' ";
    r = bake("--json -o fallback.ply", dir, no_icd);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("\"engine\": \"reference\""));
    CHECK_THAT(r.out, Catch::Contains("no OpenCL platform"));
    r = bake("--list-devices", dir, no_icd);
    CHECK(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("no OpenCL devices"));
    r = bake("--device 0", dir, no_icd);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("no OpenCL platform"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake gives the same texture on OpenCL and on the reference engine", "[cli][opencl]") {
    const std::string dir = cpc_test::temp_dir("cli");
    Run a = bake("--device reference -q -o ref.ply --law logpoisson --pattern cone --seed 12", dir);
    Run b = bake("-q -o auto.ply --law logpoisson --pattern cone --seed 12", dir);
    REQUIRE(a.code == 0);
    REQUIRE(b.code == 0);
    CHECK(slurp(dir + "/ref.ply") == slurp(dir + "/auto.ply"));
    std::filesystem::remove_all(dir);
}

namespace {

// The number of `field` in the first object after `key` in cpc-analyze's JSON.
double json_number(const std::string& out, const std::string& key, const std::string& field) {
    const size_t at = out.find("\"" + field + "\"", out.find("\"" + key + "\""));
    REQUIRE(at != std::string::npos);
    return std::stod(out.substr(out.find(':', at) + 1));
}

// cpc-analyze run in dir with args, its JSON report read back.
std::string analyze_json(const std::string& dir, const std::string& args) {
    const std::string analyze = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/cpc-analyze";
    REQUIRE(std::system(("cd '" + dir + "' && '" + analyze + "' " + args + " --json > out.json").c_str()) == 0);
    return slurp(dir + "/out.json");
}

}  // namespace

TEST_CASE("cpc-analyze reports a baked texture's statistics beside the theory, and plots them", "[cli][analyze]") {
    const std::string dir = cpc_test::temp_dir("cli");
    REQUIRE(bake("--builtin icosphere --L 0.4 --seed 7 -q -o ico.ply", dir).code == 0);
    const std::string analyze = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/cpc-analyze";
    const std::string cmd = "cd '" + dir + "' && '" + analyze +
                            "' ico.ply --L 0.4 --samples 400 --json --histogram h.svg --covariance c.svg > out.json";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const std::string out = slurp(dir + "/out.json");
    for (const char* key : {"\"mean_log_q\"", "\"var_log_q\"", "\"mean_q\"", "\"tau\"", "\"log_correlation_slope\"",
                            "\"theory\"", "\"se\""})
        CHECK_THAT(out, Catch::Contains(key));
    // One realisation, standard errors from blocks farther apart than 2L: the measured values
    // sit within a few of them of the theory (the fixed seed makes this deterministic).
    const double mean = json_number(out, "mean_log_q", "value"), mean_se = json_number(out, "mean_log_q", "se");
    const double theory_mean = json_number(out, "theory", "mean_log_q");
    CHECK(std::fabs(mean - theory_mean) < 4 * mean_se);
    const double slope = json_number(out, "log_correlation_slope", "value");
    const double slope_se = json_number(out, "log_correlation_slope", "se");
    const double slope_theory = json_number(out, "log_correlation_slope", "theory_over_these_distances");
    CHECK(std::fabs(slope - slope_theory) < 4 * slope_se);
    for (const char* svg : {"/h.svg", "/c.svg"}) {
        const std::string text = slurp(dir + svg);
        CHECK(text.rfind("<svg", 0) == 0);
        CHECK_THAT(text, Catch::Contains("</svg>"));
    }
    CHECK(std::system(("'" + analyze + "' '" + dir + "/ico.ply' --property nosuch >/dev/null 2>&1").c_str()) != 0);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-analyze measures the texture on the vertices of triangles, not on stray points", "[cli][analyze]") {
    // A scan's points in no triangle hold no texture (cpc-bake writes ln Q = 0, Q = 1 there); they
    // were measured, so a mesh with as many stray points as vertices had its E[ln Q] halved.
    const std::string dir = cpc_test::temp_dir("cli-analyze-stray");
    REQUIRE(bake("--builtin icosphere --subdivisions 5 --l 0.019 --L 0.19 --seed 3 -q --ascii -o ico.ply", dir).code == 0);
    {
        // The same file with a stray copy of every vertex appended, as cpc-bake writes one.
        std::istringstream in(slurp(dir + "/ico.ply"));
        std::ofstream out(dir + "/stray.ply");
        std::vector<std::string> names, vertices;  // the vertex properties' names; the vertex lines
        std::string line;
        bool vertex_element = false;
        while (std::getline(in, line) && line != "end_header") {
            if (line.rfind("element ", 0) == 0) vertex_element = line.rfind("element vertex ", 0) == 0;
            if (vertex_element && line.rfind("element ", 0) == 0) {
                vertices.resize(std::stoul(line.substr(15)));
                line = "element vertex " + std::to_string(2 * vertices.size());
            }
            if (vertex_element && line.rfind("property ", 0) == 0) names.push_back(line.substr(line.rfind(' ') + 1));
            out << line << "\n";
        }
        out << "end_header\n";
        for (std::string& vertex : vertices) {
            REQUIRE(std::getline(in, vertex));
            out << vertex << "\n";
        }
        for (const std::string& vertex : vertices) {
            std::istringstream values(vertex);
            std::string value;
            for (std::size_t k = 0; values >> value; ++k)
                out << (k ? " " : "") << (names[k] == "lnq" ? "0" : names[k] == "q" ? "1" : value);
            out << "\n";
        }
        out << in.rdbuf();
    }
    const std::string args = " --l 0.019 --L 0.19 --samples 200";
    const std::string plain = analyze_json(dir, "ico.ply" + args), stray = analyze_json(dir, "stray.ply" + args);
    for (const char* key : {"mean_log_q", "var_log_q", "mean_q", "log_correlation_slope"})
        CHECK(json_number(stray, key, "value") == json_number(plain, key, "value"));
    CHECK(json_number(stray, "tau", "value") == json_number(plain, "tau", "value"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-analyze's covariance slope leaves out distance bins that hold no vertex pairs", "[cli][analyze]") {
    // Edges near 2l: the distances from 2l to L/2 come in rings and some bins are empty; read
    // as covariance 0 they made the slope +0.16 +- 0.11 against the theory's -0.83.
    const std::string dir = cpc_test::temp_dir("cli");
    REQUIRE(bake("--builtin icosphere --subdivisions 5 --l 0.019 --L 0.19 --c 2 --seed 3 -q -o ico.ply", dir).code == 0);
    const std::string out = analyze_json(dir, "ico.ply --l 0.019 --L 0.19 --c 2 --samples 400 --covariance c.svg");
    const double slope = json_number(out, "log_correlation_slope", "value");
    const double slope_se = json_number(out, "log_correlation_slope", "se");
    const double slope_theory = json_number(out, "log_correlation_slope", "theory_over_these_distances");
    CHECK(slope_theory < 0);
    CHECK(slope_se > 0);
    CHECK(std::fabs(slope - slope_theory) < 3 * slope_se);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-analyze refuses a constant texture and exits 2 for bad model values, as cpc-bake", "[cli][analyze]") {
    // A constant field was measured (variance 0, tau ~1e-15); bad model values exited 1.
    const std::string dir = cpc_test::temp_dir("cli-analyze-refusals");
    {
        const int n = 24;
        std::ofstream ply(dir + "/flat.ply");
        ply << "ply\nformat ascii 1.0\nelement vertex " << n * n
            << "\nproperty float x\nproperty float y\nproperty float z\nproperty float lnq\nelement face "
            << 2 * (n - 1) * (n - 1) << "\nproperty list uchar int vertex_indices\nend_header\n";
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) ply << i / double(n - 1) << " " << j / double(n - 1) << " 0 -0.25\n";
        for (int j = 0; j + 1 < n; ++j)
            for (int i = 0; i + 1 < n; ++i) {
                const int v = j * n + i;
                ply << "3 " << v << " " << v + 1 << " " << v + n + 1 << "\n3 " << v << " " << v + n + 1 << " " << v + n
                    << "\n";
            }
    }
    const std::string analyze = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/')) + "/cpc-analyze";
    const auto run = [&](const std::string& args) {
        const int status = std::system(("cd '" + dir + "' && '" + analyze + "' " + args + " >out.txt 2>err.txt").c_str());
        return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir + "/err.txt"));
    };
    std::pair<int, std::string> r = run("flat.ply --l 0.02 --L 0.3 --json");
    CHECK(r.first == 1);
    CHECK_THAT(r.second, Catch::Contains("flat.ply: the texture is constant: nothing to measure"));
    CHECK(slurp(dir + "/out.txt").empty());  // no measurement of it
    REQUIRE(bake(std::string("--builtin icosphere --subdivisions 2 -q -o f.ply"), dir).code == 0);
    r = run("f.ply --l 1 --L 0.5");
    CHECK(r.first == 2);
    CHECK_THAT(r.second, Catch::Contains("l must be smaller than L"));
    r = run("f.ply --c 0");
    CHECK(r.first == 2);
    CHECK_THAT(r.second, Catch::Contains("--c: expected a positive number, got 0"));
    CHECK(run("f.ply --help").first == 0);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake warns when Q underflows single precision on many vertices", "[cli]") {
    // --sigma 8 --c 4: float q is 0 at every vertex (ln Q near -400), and nothing said so.
    const std::string dir = cpc_test::temp_dir("cli-q-range");
    Run r = bake("--builtin icosphere --subdivisions 2 --sigma 8 --c 4 -q --json -o u.ply", dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Catch::Contains("cpc-bake: warning: Q underflows single precision") && Catch::Contains("lnq"));
    CHECK_THAT(r.out, Catch::Contains("\"warnings\": [\n    \"Q underflows single precision"));
    r = bake("--builtin icosphere --subdivisions 2 -q --json -o d.ply", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(without_progress(r.err), !Catch::Contains("warning"));
    CHECK_THAT(r.out, !Catch::Contains("single precision"));
    std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------- outputs, signals, limits

namespace {

const char* const kSmall = "--builtin icosphere --subdivisions 2 -q ";

// Hidden entries of a folder: staging folders and temporary files left behind.
std::vector<std::string> hidden_entries(const std::string& dir) {
    std::vector<std::string> found;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().filename().string()[0] == '.') found.push_back(e.path().filename().string());
    return found;
}

// cpc-bake started in `dir` with stderr to err.txt; its process id.
// cpc-bake with `args` in `dir`, started through `wrapper` (a command and its arguments) if given.
pid_t start_bake(const std::string& args, const std::string& dir, const std::string& wrapper = "") {
    const std::string cmd = "cd '" + dir + "' && exec " + wrapper + "'" + CPC_BAKE + "' " + args + " >/dev/null 2>err.txt";
    const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
    pid_t pid = -1;
    REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) == 0);
    return pid;
}

int exit_code_of(pid_t pid) {
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

TEST_CASE("cpc-bake refuses outputs that are not regular files before any work", "[cli][outputs]") {
    const std::string dir = cpc_test::temp_dir("cli-targets");
    REQUIRE(::mkfifo((dir + "/pipe.ply").c_str(), 0644) == 0);
    std::filesystem::create_directory(dir + "/folder.exr");
    struct Case {
        std::string flags, named;
    };
    for (const Case& c : {Case{"-o pipe.ply", "pipe.ply"}, Case{"-o /dev/full", "/dev/full"},
                          Case{"--atlas folder.exr", "folder.exr"}, Case{"--atlas /dev/full", "/dev/full"},
                          Case{"--preview /dev/null", "/dev/null"}, Case{"--gltf folder.exr", "folder.exr"},
                          Case{"--save-preset pipe.ply", "pipe.ply"}}) {
        INFO(c.flags);
        const Run r = bake(kSmall + c.flags + " --l 0.1", dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains(c.named) && Catch::Contains("not a regular file"));
    }
    struct stat st {};
    REQUIRE(::stat((dir + "/pipe.ply").c_str(), &st) == 0);
    CHECK(S_ISFIFO(st.st_mode));
    REQUIRE(::stat("/dev/full", &st) == 0);
    CHECK(S_ISCHR(st.st_mode));
    CHECK(std::filesystem::is_directory(dir + "/folder.exr"));
    for (const char* f : {"folder.obj", "folder.mtl", "full.obj", "builtin-icosphere.cpc.ply"})
        CHECK(!std::filesystem::exists(dir + "/" + f));
    CHECK(!std::filesystem::exists("/dev/full.obj"));
    CHECK(hidden_entries(dir).empty());
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake writes through a symbolic link to a regular file and keeps the link", "[cli][outputs]") {
    const std::string dir = cpc_test::temp_dir("cli-link");
    std::filesystem::create_directory(dir + "/real");
    cpc_test::write_text(dir + "/real/out.ply", "old");
    std::filesystem::create_symlink("real/out.ply", dir + "/link.ply");
    std::filesystem::create_symlink("real/gone.ply", dir + "/dangling.ply");
    Run r = bake(std::string(kSmall) + "-o link.ply", dir);
    REQUIRE(r.code == 0);
    CHECK(std::filesystem::is_symlink(dir + "/link.ply"));
    CHECK(cpc_test::read_ply(dir + "/real/out.ply").vertices == 162);
    CHECK(hidden_entries(dir + "/real").empty());
    r = bake(std::string(kSmall) + "-o dangling.ply", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("dangling.ply") && Catch::Contains("missing file"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake never overwrites an input: the mesh, its MTL, its textures, the preset", "[cli][outputs]") {
    const std::string dir = cpc_test::temp_dir("cli-inputs");
    const std::string obj = "\xEF\xBB\xBF  mtllib looks.mtl\nmtllib scan.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
                            "f 1/1 2/2 3/3\nf 1/1 2/2 4/3\nf 1/1 3/2 4/3\nf 2/1 3/2 4/3\n";
    cpc_test::write_text(dir + "/scan.obj", obj);
    cpc_test::write_text(dir + "/scan.mtl", "newmtl m\nmap_Kd -bm 1 skin.png\n");
    cpc_test::write_text(dir + "/skin.png", "png");
    cpc_test::write_text(dir + "/p.json", "{\"seed\": 3}\n");
    // A second material library (its line indented, after a byte-order mark), of another name
    // than the mesh, whose texture is named as an atlas's colour texture would be; and a PLY
    // naming its texture in its header.
    cpc_test::write_text(dir + "/looks.mtl", "newmtl n\nmap_Kd paint_colour.png\nmap_Ks -s 1 1 1 old paint.png\n");
    cpc_test::write_text(dir + "/old paint.png", "png");
    cpc_test::write_text(dir + "/paint_colour.png", "png");
    const std::string ply = "ply\nformat ascii 1.0\ncomment TextureFile photo.png\nelement vertex 3\n"
                            "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    cpc_test::write_text(dir + "/photo.ply", ply);
    cpc_test::write_text(dir + "/photo.png", "png");
    struct Case {
        std::string flags, message;
    };
    for (const Case& c : {Case{"-o scan.obj", "the PLY 'scan.obj' is the input mesh"},
                          Case{"--atlas scan.exr", "is the input mesh 'scan.obj'"},
                          Case{"--atlas other.exr -o scan.mtl", "is the mesh's MTL"},
                          Case{"--preview skin.png", "is a texture of the mesh"},
                          Case{"--atlas skin.png", "the EXR atlas 'skin.png' is a texture of the mesh"},
                          Case{"--gltf scan.obj", "the glTF 'scan.obj' is the input mesh"},
                          Case{"--preset p.json --save-preset p.json", "is the preset"},
                          Case{"--atlas t.exr -o t.obj", "both name"},
                          Case{"--atlas look.exr --preview look.exr", "both name"},
                          Case{"--atlas looks.exr", "the atlas's MTL 'looks.mtl' is the mesh's MTL"},
                          Case{"--atlas paint.exr", "the atlas's colour texture 'paint_colour.png' is a texture of"},
                          Case{"-o paint_colour.png", "the PLY 'paint_colour.png' is a texture"},
                          Case{"--preview 'old paint.png'", "the preview 'old paint.png' is a texture"}}) {
        INFO(c.flags);
        const Run r = bake("scan.obj --l 0.2 --L 0.9 -q " + c.flags, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains(c.message));
    }
    for (const char* flags : {"--preview photo.png", "--atlas photo.png", "-o photo.png"}) {
        INFO(flags);
        const Run r = bake(std::string("photo.ply --l 0.2 --L 0.9 -q ") + flags, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("'photo.png' is a texture of the mesh"));
    }
    CHECK(slurp(dir + "/looks.mtl") == "newmtl n\nmap_Kd paint_colour.png\nmap_Ks -s 1 1 1 old paint.png\n");
    CHECK(slurp(dir + "/photo.ply") == ply);
    for (const char* f : {"paint_colour.png", "photo.png", "old paint.png"}) CHECK(slurp(dir + "/" + f) == "png");
    CHECK(slurp(dir + "/scan.obj") == obj);
    CHECK(slurp(dir + "/scan.mtl") == "newmtl m\nmap_Kd -bm 1 skin.png\n");
    CHECK(slurp(dir + "/skin.png") == "png");
    CHECK(slurp(dir + "/p.json") == "{\"seed\": 3}\n");
    for (const char* f : {"scan.cpc.ply", "other.exr", "other.obj", "t.exr", "look.exr", "scan.exr", "skin.obj",
                          "looks.obj", "looks.exr", "paint.obj", "paint.exr", "photo.obj", "photo.cpc.ply"})
        CHECK(!std::filesystem::exists(dir + "/" + f));
    CHECK(hidden_entries(dir).empty());
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake writes every output of a run or none, and detects write errors", "[cli][outputs]") {
    const std::string dir = cpc_test::temp_dir("cli-all-or-none");
    const std::string outputs = "--atlas tex.exr --atlas-size 64 --preview look.png --preview-size 32 --views 1 "
                                "--save-preset p.json -o out.ply ";
    Run r = bake(std::string(kSmall) + outputs + "--seed 1", dir);
    REQUIRE(r.code == 0);
    std::map<std::string, std::string> previous;
    for (const char* f : {"out.ply", "tex.exr", "tex.obj", "tex.mtl", "look.png", "p.json"}) previous[f] = slurp(dir + "/" + f);
    SECTION("a disk that fills up part way leaves the previous set") {
        // Room for the PLY, but not for the larger OBJ (nor the stored EXR): the run fails and
        // nothing of it lands.
        const auto ply_size = std::filesystem::file_size(dir + "/out.ply");
        REQUIRE(ply_size < std::filesystem::file_size(dir + "/tex.obj"));
        {
            cpc_test::FileSizeLimit limit(ply_size + 16);
            r = bake(std::string(kSmall) + outputs + "--seed 2", dir);
        }
        CHECK(r.code == 4);
        CHECK_THAT(r.err, Catch::Contains("cannot write") && Catch::Contains(" 'tex."));
        CHECK_THAT(r.err, !Catch::Contains(".cpc-bake-"));  // the user's names, not the staging folder's
    }
    SECTION("a preset that cannot be written fails the run") {
        // A long colour gradient makes the preset the largest output.
        std::string gradient;
        for (int i = 0; i < 400; ++i) gradient += (i ? ",#" : "#") + std::string(i % 2 ? "102030" : "a0b0c0");
        const std::string small = "--builtin icosphere --subdivisions 0 --l 0.05 --L 1 -q --save-preset p.json "
                                  "-o out.ply --colormap '" + gradient + "' ";
        {
            cpc_test::FileSizeLimit limit(2000);
            r = bake(small, dir);
        }
        CHECK(r.code == 4);
        CHECK_THAT(r.err, Catch::Contains("p.json"));
    }
    SECTION("standard output that cannot be written fails the run") {
        const std::string cmd = "cd '" + dir + "' && '" + CPC_BAKE + "' " + kSmall + "--json -o j.ply >/dev/full 2>err.txt";
        const int status = std::system(cmd.c_str());
        CHECK((WIFEXITED(status) ? WEXITSTATUS(status) : -1) == 4);
        CHECK_THAT(slurp(dir + "/err.txt"), Catch::Contains("standard output"));
        std::filesystem::remove(dir + "/err.txt");
        std::filesystem::remove(dir + "/j.ply");
    }
    for (const auto& [name, content] : previous) CHECK(slurp(dir + "/" + name) == content);
    CHECK(hidden_entries(dir).empty());
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake cancelled by SIGINT or SIGTERM exits 5 and leaves no output or temporary file", "[cli][signals]") {
    for (const int signal : {SIGINT, SIGTERM}) {
        INFO("signal " << signal);
        const std::string dir = cpc_test::temp_dir("cli-signal");
        const pid_t pid = start_bake("--device reference --threads 1 --c 40 --progress --atlas t.exr -o out.ply", dir);
        // Signalled once synthesis is under way (its first progress line).
        const auto t0 = std::chrono::steady_clock::now();
        while (slurp(dir + "/err.txt").find("synthesis") == std::string::npos &&
               std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        REQUIRE(::kill(pid, signal) == 0);
        CHECK(exit_code_of(pid) == 5);
        CHECK_THAT(slurp(dir + "/err.txt"), Catch::Contains(signal == SIGINT ? "cancelled by SIGINT" : "cancelled by SIGTERM"));
        for (const char* f : {"out.ply", "t.exr", "t.obj", "t.mtl"}) CHECK(!std::filesystem::exists(dir + "/" + f));
        CHECK(hidden_entries(dir).empty());
        std::filesystem::remove_all(dir);
    }
}

TEST_CASE("cpc-bake accepts seeds that are integers 0..2^64-1 exactly and refuses the rest by name", "[cli][seed]") {
    const std::string dir = cpc_test::temp_dir("cli-seed");
    Run r = bake(std::string(kSmall) + "--json --seed 18446744073709551615 -o max.ply", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("\"seed\": 18446744073709551615"));
    r = bake(std::string(kSmall) + "--seed 0 -o zero.ply", dir);
    CHECK(r.code == 0);
    for (const char* seed : {"-1", "18446744073709551616", "99999999999999999999999", "1.5", "1e3", "+4", "0x10", "''"}) {
        INFO(seed);
        r = bake(std::string(kSmall) + "--seed " + seed, dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("--seed") && Catch::Contains("18446744073709551615"));
    }
    for (const char* seed : {"1.5", "-1", "1e23", "18446744073709551616", "\"7\""}) {
        INFO(seed);
        cpc_test::write_text(dir + "/p.json", std::string("{\"seed\": ") + seed + "}");
        r = bake(std::string(kSmall) + "--preset p.json", dir);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("seed") && Catch::Contains("18446744073709551615"));
    }
    cpc_test::write_text(dir + "/p.json", "{\"seed\": 18446744073709551615}");
    r = bake(std::string(kSmall) + "--preset p.json -o preset.ply", dir);
    CHECK(r.code == 0);
    CHECK(slurp(dir + "/preset.ply") == slurp(dir + "/max.ply"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake refuses --orientation-axis 0,0,0 with anisotropy", "[cli][orientation]") {
    const std::string dir = cpc_test::temp_dir("cli-axis");
    const Run r = bake(std::string(kSmall) + "--anisotropy 4 --orientation-axis 0,0,0", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("orientation_axis") && Catch::Contains("direction"));
    CHECK(!std::filesystem::exists(dir + "/builtin-icosphere.cpc.ply"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake refuses work and memory beyond its limits unless they are raised", "[cli][limits]") {
    const std::string dir = cpc_test::temp_dir("cli-limits");
    Run r = bake("--c 1e6 -q", dir);  // the torus: minutes of work
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("expected ") && Catch::Contains("multipliers, above the limit of 1.68e+07"));
    // This mesh expects about 190 vertex updates (162 vertices, pi ln(L / l) = 1.16) and 9 multipliers.
    r = bake(std::string(kSmall) + "--max-work 100", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("vertex updates"));
    r = bake(std::string(kSmall) + "--max-multipliers 5", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("multipliers"));
    r = bake(std::string(kSmall) + "--c 30 --max-work 1e9 -o raised.ply", dir);
    CHECK(r.code == 0);
    r = bake(std::string(kSmall) + "--preview big.png --preview-size 8192 --views 8", dir);
    CHECK(r.code == 2);
    // The default atlas (2048^2 texels at 32 bytes) and 8 views of 8192^2 pixels at 5 bytes.
    CHECK_THAT(r.err, Catch::Contains("about 2.6 GiB") && Catch::Contains("limit of 2.0 GiB") &&
                          Catch::Contains("--max-memory"));
    CHECK(!std::filesystem::exists(dir + "/big.png"));
    r = bake(std::string(kSmall) + "--atlas a.exr --max-memory 1M", dir);
    CHECK(r.code == 2);
    r = bake(std::string(kSmall) + "--atlas a.exr --atlas-size 64 --max-memory 1M -o a.ply", dir);
    CHECK(r.code == 0);
    r = bake(std::string(kSmall) + "--max-memory lots", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("--max-memory"));
    std::filesystem::remove_all(dir);
}

namespace {

// The peak resident memory of one cpc-bake run, in bytes (its exit code must be 0), as
// cpc_peak_rss reports it: the run's own, whatever this process's size (a child of this
// process would report at least this process's peak).
double peak_memory_of(const std::string& args, const std::string& dir) {
    const std::string file = dir + "/peak.txt";
    std::filesystem::remove(file);
    REQUIRE(exit_code_of(start_bake(args, dir, "'" + std::string(CPC_PEAK_RSS) + "' '" + file + "' ")) == 0);
    std::istringstream in(slurp(file));
    double bytes = 0;
    REQUIRE(in >> bytes);
    return bytes;
}

}  // namespace

// The estimates that --max-memory (and the library's max_memory) compare against the limit:
// 32 bytes per atlas texel, 5 per preview pixel and 4 MiB a preview.  What the images add to the peak RSS of a run
// without them must not exceed the estimate, and the estimate must not exceed twice that.
TEST_CASE("cpc-bake's memory estimate for atlases and previews is within a factor 2 of what they use", "[cli][limits]") {
    const std::string dir = cpc_test::temp_dir("cli-memory");
    // The reference engine's run holds no OpenCL runtime whose memory could hide the images'.
    for (const char* engine : {"", "--device reference "}) {
        INFO("engine flags: '" << engine << "'");
        const std::string small = std::string(kSmall) + engine + "--l 0.3 --max-memory 8G ";
        // A first run may build kernels or measure the engines for the cache, a peak of its own.
        peak_memory_of(small + "-o warm.ply", dir);
        const double base = peak_memory_of(small + "-o base.ply", dir);
        const double atlas = peak_memory_of(small + "--atlas a.exr --atlas-size 1024 -o a.ply", dir) - base;
        const double atlas_estimate = 32.0 * 1024 * 1024;
        INFO("atlas: " << atlas / 1048576 << " MiB used, " << atlas_estimate / 1048576 << " MiB estimated");
        CHECK(atlas <= atlas_estimate);
        CHECK(atlas_estimate <= 2 * atlas);
        // The preview on a 64-texel atlas (its 128 KiB count with the run's).
        const double preview = peak_memory_of(small + "--preview p.png --atlas-size 64 --preview-size 1024 --views 3 -o p.ply",
                                              dir) - base;
        const double preview_estimate = 5.0 * 1024 * 1024 * 3 + 4.0 * 1048576 + 32.0 * 64 * 64;
        INFO("preview: " << preview / 1048576 << " MiB used, " << preview_estimate / 1048576 << " MiB estimated");
        CHECK(preview <= preview_estimate);
        CHECK(preview_estimate <= 2 * preview);
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake -o - writes the binary PLY alone to standard output and the summary to standard error",
          "[cli][stdout]") {
    const std::string dir = cpc_test::temp_dir("cli-stdout");
    const std::string small = "--builtin icosphere --subdivisions 2 --l 0.3 --seed 4 ";
    Run r = bake(small + "-q -o file.ply", dir);
    REQUIRE(r.code == 0);
    r = bake(small + "-o -", dir);
    REQUIRE(r.code == 0);
    CHECK(r.out == slurp(dir + "/file.ply"));  // byte for byte the PLY, nothing else
    CHECK(r.out.rfind("ply\nformat binary_little_endian 1.0\n", 0) == 0);
    CHECK_THAT(r.err, Catch::Contains("wrote       standard output") && Catch::Contains("multipliers"));
    CHECK(!std::filesystem::exists(dir + "/-"));
    r = bake(small + "--json -o -", dir);  // --json goes to standard error beside it
    REQUIRE(r.code == 0);
    CHECK(r.out == slurp(dir + "/file.ply"));
    CHECK_THAT(r.err, Catch::Contains("\"ply\": \"-\"") && Catch::Contains("\"vertex_updates\""));
    // With the other outputs: they are written as files, standard output still holds the PLY alone.
    std::filesystem::create_directory(dir + "/tmp");  // where the PLY waits: left empty
    r = bake(small + "-q --atlas a.exr --atlas-size 64 -o -", dir, "TMPDIR='" + dir + "/tmp' ");
    REQUIRE(r.code == 0);
    CHECK(r.out.rfind("ply\n", 0) == 0);
    CHECK(std::filesystem::exists(dir + "/a.exr"));
    CHECK(std::filesystem::is_empty(dir + "/tmp"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake -o - exits 4 when standard output cannot be written, and commits no other output", "[cli][stdout]") {
    const std::string dir = cpc_test::temp_dir("cli-stdout-full");
    const std::string cmd = "cd '" + dir + "' && '" + CPC_BAKE +
                            "' --builtin icosphere --subdivisions 2 --l 0.3 -q --atlas a.exr --atlas-size 64 -o - "
                            ">/dev/full 2>err.txt";
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 4);
    CHECK_THAT(slurp(dir + "/err.txt"), Catch::Contains("standard output") && Catch::Contains("No space left"));
    CHECK(!std::filesystem::exists(dir + "/a.exr"));
    CHECK(!std::filesystem::exists(dir + "/a.obj"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake and cpc-analyze take the model's flags from one table, with the same checks", "[cli][analyze]") {
    const std::string dir = cpc_test::temp_dir("cli-model-flags");
    const std::string tools = std::string(CPC_BAKE).substr(0, std::string(CPC_BAKE).rfind('/'));
    REQUIRE(bake(std::string(kSmall) + "--l 0.3 -o f.ply", dir).code == 0);
    const auto run = [&](const std::string& tool, const std::string& args) {
        const std::string cmd = "cd '" + dir + "' && '" + tools + "/" + tool + "' " + args + " >out.txt 2>&1";
        const int status = std::system(cmd.c_str());
        return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir + "/out.txt"));
    };
    const std::string bake_help = run("cpc-bake", "--help").second, analyze_help = run("cpc-analyze", "f.ply --help").second;
    for (const char* flag : {"--l ", "--l-edges", "--L ", "--L-frac", "--c ", "--law", "--sigma", "--lp-lambda", "--lp-beta",
                             "--gamma-k", "--uniform-a", "--w1", "--w2", "--pattern", "--metric"}) {
        INFO(flag);
        CHECK_THAT(bake_help, Catch::Contains(flag));
        CHECK_THAT(analyze_help, Catch::Contains(flag));
    }
    CHECK_THAT(analyze_help, Catch::Contains("Model: Smallest scale l, absolute (mesh units)"));
    for (const std::string& tool : {"cpc-bake", "cpc-analyze"}) {
        INFO(tool);
        const std::string field = tool == "cpc-analyze" ? "f.ply " : "";
        const auto [code, text] = run(tool, field + "--c 0");
        CHECK(code != 0);
        CHECK_THAT(text, Catch::Contains("expected a positive number, got 0"));
        CHECK_THAT(run(tool, field + "--law nosuch").second, Catch::Contains("--law") && Catch::Contains("nosuch"));
        CHECK(run(tool, field + "--l 0.1 --l-edges 2").first != 0);  // one of the two
    }
    // A flag where a value belongs is refused by every tool, not taken as a name.
    for (const std::string& args : {"cpc-analyze f.ply --property --json", "cpc-fit f.ply --preset-out --json"}) {
        INFO(args);
        const std::string tool = args.substr(0, args.find(' '));
        const auto [code, text] = run(tool, args.substr(tool.size() + 1));
        CHECK(code != 0);
        CHECK_THAT(text, Catch::Contains("expected a value, got the flag '--json'"));
        CHECK(!std::filesystem::exists(dir + "/--json"));
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake prints a progress line on a stderr that is not a terminal", "[cli][progress]") {
    const std::string dir = cpc_test::temp_dir("cli-progress");
    const Run r = bake("--builtin icosphere --subdivisions 3 --progress --atlas t.exr --atlas-size 64 -o p.ply", dir);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Catch::Contains("cpc-bake: synthesis") && Catch::Contains("%"));
    CHECK_THAT(r.err, Catch::Contains("cpc-bake: atlas"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake says which file is missing or wrong, with the documented exit codes", "[cli][messages]") {
    const std::string dir = cpc_test::temp_dir("cli-messages");
    std::filesystem::create_directory(dir + "/folder.obj");
    Run r = bake("folder.obj", dir);
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("folder.obj") && Catch::Contains("not a regular file"));
    REQUIRE(::mkfifo((dir + "/pipe.ply").c_str(), 0644) == 0);
    r = bake("pipe.ply", dir);  // refused without opening it: an open would wait for a writer
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("pipe.ply") && Catch::Contains("a FIFO"));
    r = bake("--preset nowhere.json", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("preset file not found: nowhere.json"));
    CHECK_THAT(r.err, !Catch::Contains("json.exception"));
    // A small mesh under the default scales: l (2 edges) above L (a quarter diagonal).
    r = bake("--builtin icosphere --subdivisions 0", dir);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("l must be smaller than L") && Catch::Contains("--l-edges") &&
                          Catch::Contains("--L-frac"));
    r = bake("--c 0", dir);
    CHECK(r.code == 2);
    CHECK(r.err.size() < 200);  // no 310-digit bound
    r = bake("--anisotropy 0.5", dir);
    CHECK(r.code == 2);
    CHECK(r.err.size() < 200);
    std::filesystem::remove_all(dir);
}

TEST_CASE("cpc-bake finishes a commit a SIGKILL cut short and removes what killed runs left", "[cli][signals]") {
    const std::string dir = cpc_test::temp_dir("cli-recover");
    // A process id that no longer runs: one that has exited and been reaped.
    const pid_t dead = start_bake("--version", dir);
    REQUIRE(exit_code_of(dead) == 0);
    const std::string prefix = dir + "/.cpc-bake-" + std::to_string(dead) + "-";
    // Killed after its commit point: the PLY renamed, the PNG still staged (with the journal).
    std::filesystem::create_directory(prefix + "aaaaaa");
    std::filesystem::create_directory(prefix + "bbbbbb");
    cpc_test::write_text(prefix + "bbbbbb/look.png", "new png");
    cpc_test::write_text(prefix + "bbbbbb/.leader", prefix + "aaaaaa\n");
    cpc_test::write_text(prefix + "aaaaaa/.commit", prefix + "aaaaaa/out.ply\t" + dir + "/out.ply\n" + prefix +
                                                        "bbbbbb/look.png\t" + dir + "/look.png\n");
    cpc_test::write_text(dir + "/out.ply", "new ply");
    cpc_test::write_text(dir + "/look.png", "old png");
    // Killed before it: only removed.
    std::filesystem::create_directory(prefix + "cccccc");
    cpc_test::write_text(prefix + "cccccc/t.exr", "half an exr");
    // The next run writing into this folder, here one that then fails on its parameters.
    const Run r = bake(std::string(kSmall) + "-o out.ply --preview look.png --sigma 0", dir);
    CHECK(r.code == 2);
    CHECK(slurp(dir + "/out.ply") == "new ply");
    CHECK(slurp(dir + "/look.png") == "new png");
    CHECK(!std::filesystem::exists(dir + "/t.exr"));
    CHECK(hidden_entries(dir).empty());
    std::filesystem::remove_all(dir);
}
