// SPDX-License-Identifier: Apache-2.0
// The writers of baked output: EXR atlases read back through OpenEXR, OBJ and
// MTL pairs, PLY with uvs split at seams, and that failures never leave a
// partial file or touch an existing one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csetjmp>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <tuple>
#include <thread>

#include <sys/resource.h>

#include <png.h>

#include <Imath/ImathBox.h>
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include "io/corner_pairs.hpp"
#include "io/exr_writer.hpp"
#include "io/obj_writer.hpp"
#include "io/ply_writer.hpp"
#include "io/png_writer.hpp"
#include "mesh/generators.hpp"
#include "support.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace fs = std::filesystem;

namespace {

// The error a call throws: its code and message (CPC_SUCCESS when none).
struct Outcome {
    cpc_result code = CPC_SUCCESS;
    std::string message;
};

Outcome outcome_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const cpc::Error& e) {
        return {e.code(), e.what()};
    }
    return {};
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::set<std::string> entries(const std::string& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

using cpc_test::FileSizeLimit;

// A unit sphere's uvs in two charts, front (z >= 0, by triangle centroid) on
// the left half of the square and back on the right: the vertices where the
// charts meet get two uvs.
std::vector<double> two_chart_uvs(const cpc::MeshData& m) {
    std::vector<double> uvs(2 * m.triangles.size());
    for (std::size_t t = 0; t < m.triangles.size() / 3; ++t) {
        const uint32_t* tri = &m.triangles[3 * t];
        double z = 0;
        for (int k = 0; k < 3; ++k) z += m.positions[3 * tri[k] + 2];
        const double offset = z < 0 ? 0.5 : 0.0;
        for (int k = 0; k < 3; ++k) {
            uvs[6 * t + 2 * k] = offset + 0.25 * (m.positions[3 * tri[k]] + 1.0);
            uvs[6 * t + 2 * k + 1] = 0.5 * (m.positions[3 * tri[k] + 1] + 1.0);
        }
    }
    return uvs;
}

struct ExrImage {
    int width = 0, height = 0;
    Imf::Compression compression = Imf::NO_COMPRESSION;
    std::map<std::string, Imf::PixelType> types;
    std::map<std::string, std::vector<float>> values;
};

ExrImage read_exr(const std::string& path) {
    Imf::InputFile in(path.c_str());
    const Imf::Header& header = in.header();
    const Imath::Box2i window = header.dataWindow();
    ExrImage image;
    image.width = window.max.x - window.min.x + 1;
    image.height = window.max.y - window.min.y + 1;
    image.compression = header.compression();
    Imf::FrameBuffer frame;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        image.types[it.name()] = it.channel().type;
        auto& buffer = image.values[it.name()];
        buffer.assign(std::size_t(image.width) * std::size_t(image.height), -1.0f);
        frame.insert(it.name(), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(buffer.data()), sizeof(float),
                                           sizeof(float) * std::size_t(image.width)));
    }
    in.setFrameBuffer(frame);
    in.readPixels(window.min.y, window.max.y);
    return image;
}

// Five channels of distinct, awkward values (tiny, large, negative, zero).
std::map<std::string, std::vector<float>> test_channels(int width, int height) {
    std::map<std::string, std::vector<float>> channels;
    const char* names[] = {"Y", "lnq", "R", "G", "B"};
    for (int c = 0; c < 5; ++c) {
        auto& values = channels[names[c]];
        for (int i = 0; i < width * height; ++i)
            values.push_back(float((c + 1) * (i % 7 - 3)) * 0.37f + float(i) * 1.25e-3f * float(c - 2));
    }
    channels["Y"][0] = 1e-3f, channels["Y"][1] = 3000.5f, channels["Y"][2] = 0.0f, channels["Y"][3] = -7.125f;
    return channels;
}

std::vector<cpc::ExrChannel> views_of(const std::map<std::string, std::vector<float>>& channels) {
    std::vector<cpc::ExrChannel> views;
    for (const auto& [name, values] : channels) views.push_back({name, values.data()});
    return views;
}

// The channels written on 1, 2 and 5 threads as dir/tN{h,f}.exr: the same bytes each time
// (checked); those bytes returned.
std::string same_bytes_on_any_threads(const std::string& dir, int width, int height,
                                      const std::map<std::string, std::vector<float>>& channels, bool half,
                                      cpc::ExrCompression compression) {
    std::string first;
    for (int threads : {1, 2, 5}) {
        const std::string path = dir + "/t" + std::to_string(threads) + (half ? "h" : "f") + ".exr";
        cpc::write_exr(path, width, height, views_of(channels), half, threads, compression);
        const std::string bytes = read_text(path);
        if (first.empty()) first = bytes;
        CHECK(bytes == first);
    }
    return first;
}

// dir/t1{h,f}.exr read back: its compression as expected, every value as given (rounded to half).
void check_read_back(const std::string& dir, const std::map<std::string, std::vector<float>>& channels, bool half,
                     Imf::Compression compression) {
    const ExrImage image = read_exr(dir + "/t1" + (half ? "h" : "f") + ".exr");
    CHECK(image.compression == compression);
    for (const auto& [name, expected] : channels)
        for (std::size_t i = 0; i < expected.size(); ++i)
            REQUIRE(image.values.at(name)[i] == (half ? float(Imath::half(expected[i])) : expected[i]));
}

}  // namespace

TEST_CASE("EXR atlases read back with their channels, size and compression", "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr");
    const int width = 13, height = 7;
    const auto channels = test_channels(width, height);
    for (bool half : {false, true}) {
        const std::string path = dir + (half ? "/half.exr" : "/float.exr");
        cpc::write_exr(path, width, height, views_of(channels), half);
        const ExrImage image = read_exr(path);
        CHECK(image.width == width);
        CHECK(image.height == height);
        CHECK(image.compression == Imf::ZIP_COMPRESSION);
        REQUIRE(image.types.size() == 5);
        for (const auto& [name, expected] : channels) {
            INFO("channel " << name << (half ? " half" : " float"));
            REQUIRE(image.types.count(name) == 1);
            CHECK(image.types.at(name) == (half ? Imf::HALF : Imf::FLOAT));
            const auto& got = image.values.at(name);
            for (std::size_t i = 0; i < expected.size(); ++i) {
                if (half) {
                    REQUIRE(got[i] == float(Imath::half(expected[i])));
                    REQUIRE(std::abs(got[i] - expected[i]) <= std::abs(expected[i]) * (1.0f / 2048) + 1e-7f);
                } else {
                    REQUIRE(got[i] == expected[i]);
                }
            }
        }
    }
    CHECK(entries(dir) == std::set<std::string>{"float.exr", "half.exr"});
}

TEST_CASE("EXR rows are stored top to bottom as given", "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr-rows");
    std::vector<float> y(4 * 3);
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = float(i);
    cpc::write_exr(dir + "/rows.exr", 4, 3, {{"Y", y.data()}}, false);
    const ExrImage image = read_exr(dir + "/rows.exr");
    CHECK(image.values.at("Y") == y);
}

TEST_CASE("EXR channels of exp(data) hold the same bytes as channels given float(exp(data))", "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr-exp");
    const int width = 37, height = 19;  // two chunks, the second short
    std::vector<float> log_q, q;
    for (int i = 0; i < width * height; ++i) {
        // Runs of one value (as the background and gutters have), -0 beside 0, and varied values.
        const int x = i % width;
        const float v = x < 9 ? -0.75f : x == 9 ? -0.0f : x == 10 ? 0.0f : float((i * 37) % 101) * 0.05f - 2.5f;
        log_q.push_back(v);
        q.push_back(float(std::exp(double(v))));
    }
    for (bool half : {false, true}) {
        INFO((half ? "half" : "float"));
        const std::string given = dir + "/given.exr", made = dir + "/made.exr";
        cpc::write_exr(given, width, height, {{"Y", q.data()}, {"lnq", log_q.data()}}, half, 2);
        cpc::write_exr(made, width, height, {{"Y", log_q.data(), true}, {"lnq", log_q.data()}}, half, 3);
        CHECK(read_text(made) == read_text(given));
        const ExrImage image = read_exr(made);
        for (std::size_t i = 0; i < q.size(); ++i)
            REQUIRE(image.values.at("Y")[i] == (half ? float(Imath::half(q[i])) : q[i]));
    }
}

TEST_CASE("EXR ZIP chunks shrink smooth data, read back exactly and are the same bytes on any thread count",
          "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr-chunks");
    const int width = 301, height = 53;  // four chunks of 16 lines, the last one short
    std::map<std::string, std::vector<float>> channels;
    std::mt19937 random(11);
    std::uniform_real_distribution<float> noise(0.5f, 2.0f);
    for (int i = 0; i < width * height; ++i) {
        channels["Y"].push_back(1.0f + float(i % width) / 64.0f);  // smooth: deflates well
        channels["lnq"].push_back(std::log(noise(random)));      // noise: about as large as it was
    }
    for (bool half : {false, true}) {
        INFO((half ? "half" : "float"));
        const std::string first =
            same_bytes_on_any_threads(dir, width, height, channels, half, cpc::ExrCompression::kZip);
        const std::size_t raw = std::size_t(width) * height * 2 * (half ? 2 : 4);
        CHECK(first.size() < raw * 3 / 4);
        check_read_back(dir, channels, half, Imf::ZIP_COMPRESSION);
    }
}

TEST_CASE("EXR without compression stores its scanlines as they are, one a chunk, and reads back exactly",
          "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr-none");
    const int width = 29, height = 21;
    const auto channels = test_channels(width, height);
    for (bool half : {false, true}) {
        INFO((half ? "half" : "float"));
        const std::string first =
            same_bytes_on_any_threads(dir, width, height, channels, half, cpc::ExrCompression::kNone);
        // Every scanline's pixels in full, each behind its offset (8 bytes) and its chunk's
        // y and size (4 + 4), after the header.
        const std::size_t raw = std::size_t(width) * height * channels.size() * (half ? 2 : 4);
        CHECK(first.size() > raw + 16 * std::size_t(height));
        CHECK(first.size() < raw + 16 * std::size_t(height) + 1024);
        check_read_back(dir, channels, half, Imf::NO_COMPRESSION);
    }
}

TEST_CASE("results made on many threads are handed on in order, each once, and a refusal stops them",
          "[parallel]") {
    for (int threads : {1, 2, 5}) {
        for (std::size_t chunks : {std::size_t(0), std::size_t(1), std::size_t(7), std::size_t(300)}) {
            INFO(threads << " threads, " << chunks << " chunks");
            std::vector<std::pair<std::size_t, std::vector<std::size_t>>> seen;
            std::atomic<int> workers{0};
            std::atomic<std::size_t> made{0}, most_ahead{0};
            std::atomic<std::size_t> consumed{0};
            cpc::run_in_order<std::vector<std::size_t>>(
                chunks, threads,
                [&]() {
                    ++workers;
                    return [&](std::size_t k) {
                        ++made;
                        // How far ahead of the chunks consumed a chunk starts.
                        std::size_t ahead = k - std::min(k, consumed.load()), seen_most = most_ahead.load();
                        while (ahead > seen_most && !most_ahead.compare_exchange_weak(seen_most, ahead)) {
                        }
                        // Uneven work, so later chunks often finish first.
                        if (k % 3 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
                        return std::vector<std::size_t>(k % 4 + 1, k);
                    };
                },
                [&](std::size_t k, const std::vector<std::size_t>& result) {
                    seen.push_back({k, result});
                    ++consumed;
                    return true;
                });
            REQUIRE(seen.size() == chunks);
            for (std::size_t k = 0; k < chunks; ++k) {
                CHECK(seen[k].first == k);
                CHECK(seen[k].second == std::vector<std::size_t>(k % 4 + 1, k));
            }
            CHECK(made.load() == chunks);
            CHECK(workers.load() == threads);
            CHECK(most_ahead.load() < 2 * std::size_t(threads));
        }
        // consume's false after chunk 3: nothing after it is consumed, and few more are made.
        std::vector<std::size_t> seen;
        std::atomic<std::size_t> made{0};
        cpc::run_in_order<std::size_t>(
            1000, threads, [&]() { return [&](std::size_t k) { return ++made, k; }; },
            [&](std::size_t k, std::size_t) {
                seen.push_back(k);
                return k < 3;
            });
        CHECK(seen == std::vector<std::size_t>{0, 1, 2, 3});
        CHECK(made.load() <= 4 + 3 * std::size_t(threads));
    }
}

namespace {

// The pairs as the header defines them, the slow way: a pair per distinct (vertex, uv) in order
// of its vertex, then its first corner.
cpc::CornerPairs pairs_by_definition(const cpc::MeshData& mesh, const std::vector<double>& uv) {
    std::map<std::tuple<uint32_t, double, double>, uint32_t> first;  // (vertex, uv) -> first corner
    for (std::size_t c = 0; c < mesh.triangles.size(); ++c)
        first.emplace(std::make_tuple(mesh.triangles[c], uv[2 * c] + 0.0, uv[2 * c + 1] + 0.0), uint32_t(c));
    std::vector<std::pair<uint32_t, uint32_t>> order;  // (vertex, first corner)
    for (const auto& [key, c] : first) order.push_back({std::get<0>(key), c});
    std::sort(order.begin(), order.end());
    cpc::CornerPairs pairs;
    std::map<uint32_t, uint32_t> index_of_first;
    for (const auto& [v, c] : order) {
        index_of_first[c] = uint32_t(pairs.first.size());
        pairs.first.push_back(c);
    }
    for (std::size_t c = 0; c < mesh.triangles.size(); ++c)
        pairs.of_corner.push_back(
            index_of_first.at(first.at(std::make_tuple(mesh.triangles[c], uv[2 * c] + 0.0, uv[2 * c + 1] + 0.0))));
    return pairs;
}

}  // namespace

TEST_CASE("corners pair by vertex and uv in the documented order, at a cone's apex too", "[ply][obj]") {
    SECTION("a sphere cut in two charts, some uvs -0 beside 0") {
        const cpc::MeshData mesh = cpc::make_icosphere(1.0, 2);
        std::vector<double> uvs = two_chart_uvs(mesh);
        for (std::size_t c = 0; c < uvs.size() / 2; c += 5) uvs[2 * c] = c % 2 ? -0.0 : 0.0;
        const cpc::CornerPairs got = cpc::pair_corners(mesh, uvs), want = pairs_by_definition(mesh, uvs);
        CHECK(got.first == want.first);
        CHECK(got.of_corner == want.of_corner);
        CHECK(got.first.size() > mesh.vertex_count());
    }
    SECTION("apexes of 32 and 33 triangles (either side of the switch to sorting), a vertex in no triangle, "
            "degenerate triangles") {
        for (uint32_t n : {32u, 33u}) {
            INFO(n << " triangles at the apex");
            std::vector<double> positions{0, 0, 1};
            std::vector<uint32_t> triangles;
            for (uint32_t k = 0; k < n; ++k) {
                const double a = 2 * M_PI * k / n;
                positions.insert(positions.end(), {std::cos(a), std::sin(a), 0.0});
                triangles.insert(triangles.end(), {0, 1 + k, 1 + (k + 1) % n});
            }
            positions.insert(positions.end(), {5.0, 5.0, 5.0});  // in no triangle
            triangles.insert(triangles.end(), {1, 1, 2, 3, 0, 3});  // a vertex twice in each
            const cpc::MeshData mesh = cpc::build_mesh_data(positions, triangles, {});
            std::vector<double> uvs(2 * triangles.size());
            for (std::size_t c = 0; c < triangles.size(); ++c) {
                const std::size_t t = c / 3;
                uvs[2 * c] = triangles[c] == 0 ? double((t / 2 * 5) % 7) : double(t % 4) * 0.25;
                uvs[2 * c + 1] = double(triangles[c] % 3) * 0.5 + (c % 2 ? -0.0 : 0.0);
            }
            const cpc::CornerPairs got = cpc::pair_corners(mesh, uvs), want = pairs_by_definition(mesh, uvs);
            CHECK(got.first == want.first);
            CHECK(got.of_corner == want.of_corner);
        }
    }
    SECTION("an apex in 90 triangles (more than a vertex's usual few), its uvs in runs and repeats") {
        std::vector<double> positions{0, 0, 1};
        std::vector<uint32_t> triangles;
        const uint32_t n = 90;
        for (uint32_t k = 0; k < n; ++k) {
            const double a = 2 * M_PI * k / n;
            positions.insert(positions.end(), {std::cos(a), std::sin(a), 0.0});
            triangles.insert(triangles.end(), {0, 1 + k, 1 + (k + 1) % n});
        }
        const cpc::MeshData mesh = cpc::build_mesh_data(positions, triangles, {});
        std::vector<double> uvs(2 * triangles.size());
        for (std::size_t c = 0; c < triangles.size(); ++c) {
            const std::size_t t = c / 3;
            // The apex's uv repeats every 7 triangles and in runs of 3; the rim's follow the triangle.
            uvs[2 * c] = triangles[c] == 0 ? double((t / 3 * 5) % 7) : double(t) * 0.01;  // 0, 5, 3, 1, ...
            uvs[2 * c + 1] = triangles[c] == 0 ? (t % 2 ? -0.0 : 0.0) : double(c % 3);
        }
        const cpc::CornerPairs got = cpc::pair_corners(mesh, uvs), want = pairs_by_definition(mesh, uvs);
        CHECK(got.first == want.first);
        CHECK(got.of_corner == want.of_corner);
        CHECK(std::count_if(got.first.begin(), got.first.end(), [&](uint32_t c) { return triangles[c] == 0; }) == 7);
    }
}

TEST_CASE("EXR failures leave no file behind and never touch the target", "[exr]") {
    const std::string dir = cpc_test::temp_dir("exr-fail");
    const auto channels = test_channels(8, 8);

    const Outcome missing =
        outcome_of([&] { cpc::write_exr(dir + "/missing/a.exr", 8, 8, views_of(channels), false); });
    CHECK(missing.code == CPC_ERROR_FILE_WRITE);
    CHECK_THAT(missing.message, Catch::Contains("missing"));
    CHECK(entries(dir).empty());

    const std::string target = dir + "/keep.exr";
    cpc_test::write_text(target, "the old atlas");
    SECTION("a write that fails halfway") {
        // Noise does not compress: the file far exceeds the limit.
        const int side = 256;
        std::mt19937 random(7);
        std::uniform_real_distribution<float> noise(-1, 1);
        std::map<std::string, std::vector<float>> big;
        for (const char* name : {"Y", "R", "G", "B"})
            for (int i = 0; i < side * side; ++i) big[name].push_back(noise(random));
        Outcome failed;
        {
            FileSizeLimit limit(16 * 1024);
            failed = outcome_of([&] { cpc::write_exr(target, side, side, views_of(big), false); });
        }
        CHECK(failed.code == CPC_ERROR_FILE_WRITE);
        CHECK_THAT(failed.message, Catch::Contains("keep.exr"));
    }
    SECTION("invalid arguments") {
        CHECK(outcome_of([&] { cpc::write_exr(target, 0, 8, views_of(channels), false); }).code ==
              CPC_ERROR_INVALID_PARAMETER);
        CHECK(outcome_of([&] { cpc::write_exr(target, 8, 8, {}, false); }).code ==
              CPC_ERROR_INVALID_PARAMETER);
        const float* y = channels.at("Y").data();
        CHECK(outcome_of([&] { cpc::write_exr(target, 8, 8, {{"Y", y}, {"Y", y}}, true); }).code ==
              CPC_ERROR_INVALID_PARAMETER);
        CHECK(outcome_of([&] { cpc::write_exr(target, 8, 8, {{"", y}}, true); }).code ==
              CPC_ERROR_INVALID_PARAMETER);
        CHECK(outcome_of([&] { cpc::write_exr(target, 8, 8, {{"Y", nullptr}}, true); }).code ==
              CPC_ERROR_INVALID_PARAMETER);
    }
    SECTION("a directory in the way") {
        fs::create_directory(dir + "/folder.exr");
        CHECK(outcome_of([&] { cpc::write_exr(dir + "/folder.exr", 8, 8, views_of(channels), false); })
                  .code == CPC_ERROR_FILE_WRITE);
        fs::remove(dir + "/folder.exr");
    }
    CHECK(read_text(target) == "the old atlas");
    CHECK(entries(dir) == std::set<std::string>{"keep.exr"});
}

TEST_CASE("PNG failures leave no file behind and never touch the target", "[preview][png]") {
    const std::string dir = cpc_test::temp_dir("png-fail");
    const std::string target = dir + "/keep.png";
    cpc_test::write_text(target, "the old preview");
    const int side = 512;
    std::vector<uint8_t> noise(std::size_t(side) * side * 3);
    std::mt19937 random(11);
    for (auto& b : noise) b = uint8_t(random() >> 24);
    Outcome failed;
    {
        FileSizeLimit limit(16 * 1024);
        failed = outcome_of([&] { cpc::write_png(target, noise.data(), side, side); });
    }
    CHECK(failed.code == CPC_ERROR_FILE_WRITE);
    CHECK_THAT(failed.message, Catch::Contains("keep.png"));
    CHECK(outcome_of([&] { cpc::write_png(dir + "/missing/a.png", noise.data(), side, side); }).code ==
          CPC_ERROR_FILE_WRITE);
    CHECK(outcome_of([&] { cpc::write_png(target, noise.data(), 0, side); }).code == CPC_ERROR_INVALID_PARAMETER);
    CHECK(outcome_of([&] { cpc::write_png(target, nullptr, side, side); }).code == CPC_ERROR_NULL_ARGUMENT);
    CHECK(read_text(target) == "the old preview");
    CHECK(entries(dir) == std::set<std::string>{"keep.png"});
}

namespace {

// A PNG's samples as libpng reads them, 16-bit ones in the machine's order.
std::vector<uint8_t> decode_png(const std::vector<uint8_t>& file, int& width, int& height, int& channels, int& depth) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_memory(&png, file.data(), file.size()) != 0);
    width = int(png.width), height = int(png.height);
    channels = PNG_IMAGE_SAMPLE_CHANNELS(png.format);
    depth = (png.format & PNG_FORMAT_FLAG_LINEAR) ? 16 : 8;
    png_image_free(&png);
    // The simplified reader converts 16-bit grey to linear light: rows read through the plain API.
    png_structp read = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(read);
    REQUIRE(setjmp(png_jmpbuf(read)) == 0);
    struct Source {
        const std::vector<uint8_t>* bytes;
        std::size_t at = 0;
    } source{&file};
    png_set_read_fn(read, &source, [](png_structp p, png_bytep out, png_size_t n) {
        auto* s = static_cast<Source*>(png_get_io_ptr(p));
        std::memcpy(out, s->bytes->data() + s->at, n);
        s->at += n;
    });
    png_read_info(read, info);
    depth = png_get_bit_depth(read, info);
    if (depth == 16) png_set_swap(read);
    const std::size_t stride = png_get_rowbytes(read, info);
    std::vector<uint8_t> samples(stride * std::size_t(height));
    for (int y = 0; y < height; ++y) png_read_row(read, samples.data() + stride * std::size_t(y), nullptr);
    png_read_end(read, nullptr);
    png_destroy_read_struct(&read, &info, nullptr);
    return samples;
}

}  // namespace

TEST_CASE("PNGs deflated in bands of rows read back exactly, 8-bit RGB and 16-bit grey, at any height", "[png]") {
    std::mt19937 random(5);
    for (int height : {1, 63, 64, 65, 130}) {
        INFO(height << " rows");
        const int width = 37;
        // Noise and runs (what run-length matches and the up filter meet in textures).
        std::vector<uint8_t> rgb(std::size_t(width) * height * 3);
        for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = (i / 90) % 3 ? uint8_t(random() >> 24) : uint8_t(i / 90);
        std::vector<uint16_t> grey(std::size_t(width) * height);
        for (auto& g : grey) g = uint16_t(random() >> 16);
        int w = 0, h = 0, channels = 0, depth = 0;
        const std::vector<uint8_t> colour = decode_png(cpc::encode_png(rgb.data(), width, height, 3, 8, "rgb"), w, h,
                                                       channels, depth);
        CHECK((w == width && h == height && channels == 3 && depth == 8));
        CHECK(colour == rgb);
        const std::vector<uint8_t> back = decode_png(
            cpc::encode_png(reinterpret_cast<const uint8_t*>(grey.data()), width, height, 1, 16, "grey"), w, h, channels,
            depth);
        CHECK((w == width && h == height && channels == 1 && depth == 16));
        REQUIRE(back.size() == 2 * grey.size());
        CHECK(std::memcmp(back.data(), grey.data(), back.size()) == 0);
    }
}

TEST_CASE("PNGs whose rows are made as they are compressed are the same file as from the whole image", "[png]") {
    const std::string dir = cpc_test::temp_dir("png-rows");
    std::mt19937 random(9);
    for (int height : {1, 64, 65, 130}) {
        INFO(height << " rows");
        const int width = 29;
        std::vector<uint8_t> rgb(std::size_t(width) * height * 3);
        for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = (i / 70) % 2 ? uint8_t(random() >> 24) : uint8_t(i / 70);
        std::atomic<int> calls{0}, outside{0};  // counted on the compressing threads (Catch2 asserts on one)
        cpc::write_png(dir + "/whole.png", rgb.data(), width, height);
        cpc::write_png_rows(
            dir + "/rows.png",
            [&](int y, uint8_t* row) {
                if (y < 0 || y >= height) return void(++outside);
                std::memcpy(row, rgb.data() + std::size_t(y) * width * 3, std::size_t(width) * 3);
                ++calls;
            },
            width, height);
        CHECK(outside == 0);
        CHECK(read_text(dir + "/rows.png") == read_text(dir + "/whole.png"));
        CHECK(calls == height + (height - 1) / 64);  // each row once, the row above each later band again
    }
    CHECK(outcome_of([&] { cpc::write_png_rows(dir + "/none.png", [](int, uint8_t*) {}, 0, 4); }).code ==
          CPC_ERROR_INVALID_PARAMETER);
    CHECK(entries(dir) == std::set<std::string>{"whole.png", "rows.png"});
}

namespace {

struct Obj {
    std::vector<std::array<double, 3>> v, vn;
    std::vector<std::array<double, 2>> vt;
    std::vector<std::array<std::array<long, 3>, 3>> f;  // 1-based v, vt (0: none), vn per corner
    std::vector<std::string> mtllib, usemtl, s;
};

Obj read_obj(const std::string& path) {
    Obj obj;
    std::istringstream in(read_text(path));
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string word;
        s >> word;
        if (word == "v") {
            std::array<double, 3> p{};
            s >> p[0] >> p[1] >> p[2];
            obj.v.push_back(p);
        } else if (word == "vt") {
            std::array<double, 2> uv{};
            s >> uv[0] >> uv[1];
            obj.vt.push_back(uv);
        } else if (word == "vn") {
            std::array<double, 3> n{};
            s >> n[0] >> n[1] >> n[2];
            obj.vn.push_back(n);
        } else if (word == "s") {
            std::string group;
            s >> group;
            obj.s.push_back(group);
        } else if (word == "f") {
            std::array<std::array<long, 3>, 3> face{};
            for (auto& corner : face) {
                std::string text;
                s >> text;
                // v/vt/vn, or v//vn without uvs
                const std::size_t first = text.find('/'), second = text.find('/', first + 1);
                REQUIRE(second != std::string::npos);
                corner[0] = std::stol(text.substr(0, first));
                corner[1] = second == first + 1 ? 0 : std::stol(text.substr(first + 1, second - first - 1));
                corner[2] = std::stol(text.substr(second + 1));
            }
            std::string extra;
            CHECK_FALSE(s >> extra);
            obj.f.push_back(face);
        } else if (word == "mtllib" || word == "usemtl") {
            std::string name;
            s >> name;
            (word == "mtllib" ? obj.mtllib : obj.usemtl).push_back(name);
        }
    }
    return obj;
}

}  // namespace

TEST_CASE("OBJ output keeps vertices, splits uvs at seams and references its MTL", "[obj]") {
    const std::string dir = cpc_test::temp_dir("obj");
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 2);
    const std::vector<double> uvs = two_chart_uvs(mesh);
    const std::size_t triangles = mesh.triangles.size() / 3;
    cpc::write_obj(dir + "/sphere.obj", mesh, uvs, "sphere.png");
    REQUIRE(entries(dir) == std::set<std::string>{"sphere.obj", "sphere.mtl"});

    const Obj obj = read_obj(dir + "/sphere.obj");
    REQUIRE(obj.v.size() == mesh.vertex_count());
    for (std::size_t v = 0; v < obj.v.size(); ++v)
        for (int k = 0; k < 3; ++k) REQUIRE(obj.v[v][k] == mesh.positions[3 * v + k]);  // full precision
    std::set<std::pair<double, double>> distinct;
    for (std::size_t c = 0; c < uvs.size() / 2; ++c) distinct.insert({uvs[2 * c], uvs[2 * c + 1]});
    CHECK(obj.vt.size() == distinct.size());
    REQUIRE(obj.f.size() == triangles);
    std::map<long, std::set<long>> uvs_of_vertex;
    for (std::size_t t = 0; t < triangles; ++t) {
        for (int k = 0; k < 3; ++k) {
            const auto [v, vt, vn] = obj.f[t][k];
            REQUIRE(vn >= 1);
            REQUIRE(vn <= long(obj.vn.size()));
            REQUIRE(v == long(mesh.triangles[3 * t + k]) + 1);
            REQUIRE(vt >= 1);
            REQUIRE(vt <= long(obj.vt.size()));
            CHECK(obj.vt[std::size_t(vt - 1)][0] == uvs[6 * t + 2 * k]);
            CHECK(obj.vt[std::size_t(vt - 1)][1] == uvs[6 * t + 2 * k + 1]);
            uvs_of_vertex[v].insert(vt);
        }
    }
    std::size_t seam_vertices = 0;
    for (const auto& [v, set] : uvs_of_vertex) seam_vertices += set.size() > 1;
    CHECK(seam_vertices > 4);
    CHECK(obj.mtllib == std::vector<std::string>{"sphere.mtl"});
    CHECK(obj.usemtl == std::vector<std::string>{"cpc"});

    const std::string mtl = read_text(dir + "/sphere.mtl");
    CHECK_THAT(mtl, Catch::Contains("newmtl cpc\n"));
    CHECK_THAT(mtl, Catch::Contains("Kd 1 1 1\n"));
    CHECK_THAT(mtl, Catch::Contains("map_Kd sphere.png\n"));
}

// Unit normal of triangle t of the mesh.
std::array<double, 3> face_normal(const cpc::MeshData& m, std::size_t t) {
    const double* a = &m.positions[3 * m.triangles[3 * t]];
    const double* b = &m.positions[3 * m.triangles[3 * t + 1]];
    const double* c = &m.positions[3 * m.triangles[3 * t + 2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    std::array<double, 3> n = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& x : n) x /= l;
    return n;
}

double dot3(const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

TEST_CASE("OBJ normals are unit, agree with the faces, stay smooth across uv seams and split at creases", "[obj]") {
    const std::string dir = cpc_test::temp_dir("obj-normals");
    SECTION("a sphere with a uv seam shades smooth: one normal per vertex, near the radial direction") {
        const cpc::MeshData mesh = cpc::make_icosphere(1.0, 3);
        cpc::write_obj(dir + "/sphere.obj", mesh, two_chart_uvs(mesh), "sphere.png");
        const Obj obj = read_obj(dir + "/sphere.obj");
        CHECK(obj.s == std::vector<std::string>{"1"});
        REQUIRE(obj.vn.size() == mesh.vertex_count());
        for (std::size_t t = 0; t < obj.f.size(); ++t)
            for (int k = 0; k < 3; ++k) {
                const auto& n = obj.vn[std::size_t(obj.f[t][k][2] - 1)];
                CHECK(dot3(n, n) == Approx(1.0).margin(1e-12));
                CHECK(dot3(n, face_normal(mesh, t)) > 0.99);  // within 8 degrees: a level-3 sphere bends less
                const auto& v = obj.v[std::size_t(obj.f[t][k][0] - 1)];
                CHECK(dot3(n, v) == Approx(1.0).margin(2e-3));  // the unit sphere's normal is its position
            }
    }
    SECTION("a smooth vertex's normal weighs its faces by area") {
        // Two faces meeting at 30 degrees along the edge from vertex 0 to 2, each with a right angle at
        // vertex 0 (so angle weights are equal) and the second three times the first's area.
        const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
        const cpc::MeshData mesh = cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 0, 1, 0, -3 * c, 0, 3 * s}, {0, 1, 2, 0, 2, 3}, {});
        cpc::write_obj(dir + "/fan.obj", mesh, {}, "");
        const Obj obj = read_obj(dir + "/fan.obj");
        REQUIRE(obj.vn.size() == 4u);  // one per vertex: the faces share theirs at 0 and 2
        const double area[2] = {0.5, 1.5};
        std::array<double, 3> want{};
        for (int t = 0; t < 2; ++t)
            for (int k = 0; k < 3; ++k) want[std::size_t(k)] += area[t] * face_normal(mesh, std::size_t(t))[std::size_t(k)];
        const double len = std::sqrt(dot3(want, want));
        for (double& x : want) x /= len;
        for (std::size_t t = 0; t < 2; ++t)
            for (int k = 0; k < 3; ++k) {
                const long v = obj.f[t][k][0] - 1;
                const auto& n = obj.vn[std::size_t(obj.f[t][k][2] - 1)];
                INFO("face " << t << " vertex " << v);
                CHECK(dot3(n, v == 0 || v == 2 ? want : face_normal(mesh, t)) == Approx(1.0).margin(1e-12));
            }
    }
    SECTION("a cube keeps its edges: every corner takes its side's normal") {
        const cpc_test::BoxMesh box = cpc_test::box_mesh(1, 1, 1);
        const cpc::MeshData mesh = cpc::build_mesh_data(box.positions, box.triangles, {});
        cpc::write_obj(dir + "/cube.obj", mesh, {}, "");
        const Obj obj = read_obj(dir + "/cube.obj");
        CHECK(obj.vn.size() == 24u);  // 8 vertices, each on 3 sides
        REQUIRE(obj.f.size() == 12u);
        for (std::size_t t = 0; t < 12; ++t)
            for (int k = 0; k < 3; ++k) {
                CHECK(obj.f[t][k][1] == 0);  // no uvs: v//vn
                const auto& n = obj.vn[std::size_t(obj.f[t][k][2] - 1)];
                CHECK(dot3(n, face_normal(mesh, t)) == Approx(1.0).margin(1e-12));
            }
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("OBJ output without a texture has no MTL, and bad input is refused", "[obj]") {
    const std::string dir = cpc_test::temp_dir("obj-plain");
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 1);
    const std::vector<double> uvs = two_chart_uvs(mesh);
    cpc::write_obj(dir + "/plain.obj", mesh, uvs, "");
    CHECK(entries(dir) == std::set<std::string>{"plain.obj"});
    const Obj obj = read_obj(dir + "/plain.obj");
    CHECK(obj.mtllib.empty());
    CHECK(obj.usemtl.empty());
    CHECK(obj.f.size() == mesh.triangles.size() / 3);

    const std::vector<double> short_uvs(uvs.begin(), uvs.end() - 2);
    CHECK(outcome_of([&] { cpc::write_obj(dir + "/bad.obj", mesh, short_uvs, "t.png"); }).code ==
          CPC_ERROR_INVALID_PARAMETER);
    std::vector<double> nan_uvs = uvs;
    nan_uvs[3] = NAN;
    CHECK(outcome_of([&] { cpc::write_obj(dir + "/bad.obj", mesh, nan_uvs, "t.png"); }).code ==
          CPC_ERROR_NONFINITE_VALUE);
    const Outcome missing = outcome_of([&] { cpc::write_obj(dir + "/missing/a.obj", mesh, uvs, "t.png"); });
    CHECK(missing.code == CPC_ERROR_FILE_WRITE);
    CHECK(entries(dir) == std::set<std::string>{"plain.obj"});
}

TEST_CASE("PLY with uvs splits vertices at seams and gives every corner its uv", "[ply]") {
    const std::string dir = cpc_test::temp_dir("ply-uv");
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 2);
    const std::vector<double> uvs = two_chart_uvs(mesh);
    std::vector<double> lnq(mesh.vertex_count());
    for (std::size_t v = 0; v < lnq.size(); ++v) lnq[v] = 0.01 * double(v) - 1.0;
    std::vector<std::array<uint8_t, 3>> colors(mesh.vertex_count());
    for (std::size_t v = 0; v < colors.size(); ++v) colors[v] = {uint8_t(v), uint8_t(v / 3), uint8_t(255 - v)};
    std::set<std::pair<uint32_t, std::pair<double, double>>> pairs;
    for (std::size_t c = 0; c < mesh.triangles.size(); ++c)
        pairs.insert({mesh.triangles[c], {uvs[2 * c], uvs[2 * c + 1]}});

    for (bool ascii : {false, true}) {
        INFO((ascii ? "ascii" : "binary"));
        const std::string path = dir + (ascii ? "/a.ply" : "/b.ply");
        cpc::PlyVertexData data;
        data.log_q = &lnq;
        data.colors = &colors;
        data.corner_uvs = &uvs;
        cpc::write_ply(path, mesh, data, ascii);
        const cpc_test::Ply ply = cpc_test::read_ply(path);
        REQUIRE(ply.vertex_properties ==
                std::vector<std::string>{"x", "y", "z", "q", "lnq", "red", "green", "blue", "s", "t"});
        CHECK(ply.vertices == pairs.size());
        CHECK(ply.vertices > mesh.vertex_count());
        REQUIRE(ply.faces == mesh.triangles.size() / 3);
        std::vector<long> origin(ply.vertices, -1);
        for (std::size_t t = 0; t < ply.faces; ++t) {
            REQUIRE(ply.face_indices[t].size() == 3);
            for (int k = 0; k < 3; ++k) {
                const auto p = std::size_t(ply.face_indices[t][k]);
                REQUIRE(p < ply.vertices);
                const uint32_t v = mesh.triangles[3 * t + k];
                const auto& row = ply.vertex_values[p];  // ascii floats read back as doubles
                CHECK(float(row[8]) == float(uvs[6 * t + 2 * k]));
                CHECK(float(row[9]) == float(uvs[6 * t + 2 * k + 1]));
                CHECK(float(row[0]) == float(mesh.positions[3 * v]));
                CHECK(float(row[2]) == float(mesh.positions[3 * v + 2]));
                CHECK(float(row[4]) == float(lnq[v]));
                CHECK(row[5] == colors[v][0]);
                CHECK(row[7] == colors[v][2]);
                REQUIRE((origin[p] == -1 || origin[p] == long(v)));
                origin[p] = v;
            }
        }
        // Every PLY vertex is used, and they come ordered by original vertex.
        for (std::size_t p = 0; p < origin.size(); ++p) {
            REQUIRE(origin[p] >= 0);
            if (p > 0) REQUIRE(origin[p - 1] <= origin[p]);
        }
    }
    // The same order whatever the format: ascii and binary agree value for value.
    const auto a = cpc_test::read_ply(dir + "/a.ply"), b = cpc_test::read_ply(dir + "/b.ply");
    REQUIRE(a.vertices == b.vertices);
    for (std::size_t p = 0; p < a.vertices; ++p)
        for (std::size_t k = 0; k < a.vertex_properties.size(); ++k)
            REQUIRE(float(a.vertex_values[p][k]) == float(b.vertex_values[p][k]));
    CHECK(a.face_indices == b.face_indices);
}

TEST_CASE("PLY of a mesh far from the origin writes its points as double, and they read back apart", "[ply]") {
    // A georeferenced scan: float's 0.0625 steps at 1e6 merged these points 0.05 apart.
    const std::string dir = cpc_test::temp_dir("ply-far");
    const cpc::MeshData mesh = cpc::build_mesh_data(
        {1e6, 5e6, 250, 1e6 + 0.05, 5e6, 250, 1e6 + 0.05, 5e6 + 0.05, 250.01, 1e6, 5e6 + 0.05, 250.02},
        {0, 1, 2, 0, 2, 3}, {});
    const std::vector<double> lnq{0.0, -0.5, 1.0, 0.25};
    cpc::PlyVertexData data;
    data.log_q = &lnq;
    for (bool ascii : {false, true}) {
        INFO((ascii ? "ascii" : "binary"));
        const std::string path = dir + (ascii ? "/a.ply" : "/b.ply");
        cpc::write_ply(path, mesh, data, ascii);
        CHECK_THAT(read_text(path), Catch::Contains("property double x\nproperty double y\nproperty double z\n"));
        const auto ply = cpc_test::read_ply(path);
        REQUIRE(ply.vertices == 4);
        REQUIRE(ply.vertex_properties.size() >= 5);
        for (std::size_t v = 0; v < 4; ++v) {
            for (int k = 0; k < 3; ++k) CHECK(ply.vertex_values[v][k] == mesh.positions[3 * v + k]);
            CHECK(ply.vertex_values[v][4] == Approx(lnq[v]));
        }
    }
}

TEST_CASE("PLY without uvs keeps its exact format", "[ply]") {
    const std::string dir = cpc_test::temp_dir("ply-plain");
    const cpc::MeshData mesh =
        cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0.5}, {0, 1, 2, 0, 2, 3}, {});
    const std::vector<double> lnq{0.0, -0.5, 1.0, 0.25};
    const std::vector<std::array<uint8_t, 3>> colors{{{1, 2, 3}}, {{4, 5, 6}}, {{7, 8, 9}}, {{255, 0, 128}}};
    cpc::PlyVertexData data;
    data.log_q = &lnq;
    data.colors = &colors;
    cpc::write_ply(dir + "/a.ply", mesh, data, true);
    CHECK(read_text(dir + "/a.ply") ==
          "ply\nformat ascii 1.0\ncomment libcpc compound Poisson cascade texture\nelement vertex 4\n"
          "property float x\nproperty float y\nproperty float z\nproperty float q\nproperty float lnq\n"
          "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\n"
          "property list uchar int vertex_indices\nend_header\n"
          "0 0 0 1 0 1 2 3\n1 0 0 0.606530666 -0.5 4 5 6\n1 1 0 2.71828175 1 7 8 9\n"
          "0 1 0.5 1.28402543 0.25 255 0 128\n3 0 1 2\n3 0 2 3\n");
    std::vector<double> wrong(10);
    data.corner_uvs = &wrong;
    CHECK(outcome_of([&] { cpc::write_ply(dir + "/b.ply", mesh, data, true); }).code ==
          CPC_ERROR_INVALID_PARAMETER);
    std::vector<double> infinite(12, 0.5);
    infinite[7] = INFINITY;
    data.corner_uvs = &infinite;
    CHECK(outcome_of([&] { cpc::write_ply(dir + "/b.ply", mesh, data, true); }).code ==
          CPC_ERROR_NONFINITE_VALUE);
    const std::vector<double> short_lnq(3, 0.0);
    data.corner_uvs = nullptr;
    data.log_q = &short_lnq;
    CHECK(outcome_of([&] { cpc::write_ply(dir + "/b.ply", mesh, data, true); }).code ==
          CPC_ERROR_INVALID_PARAMETER);
    CHECK(entries(dir) == std::set<std::string>{"a.ply"});
}
