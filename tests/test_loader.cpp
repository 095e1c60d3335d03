// SPDX-License-Identifier: Apache-2.0
// Mesh files read right or refused by name: PLY variants the loader reads
// itself, values single precision cannot hold, references beyond what a file
// defines, byte order marks, non-regular files; and packed meshes whose bytes
// were changed.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <utility>

#include "mesh/loader.hpp"
#include "mesh/pack.hpp"
#include "mesh/ply_reader.hpp"
#include "support.hpp"
#include "white_box.hpp"

using cpc::MeshData;

namespace {

// A temporary folder of mesh files, removed afterwards.
struct Files {
    std::string dir;
    explicit Files(const std::string& tag) : dir(cpc_test::temp_dir(tag)) {}
    ~Files() { std::filesystem::remove_all(dir); }
    std::string put(const std::string& name, const std::string& bytes) const {
        cpc_test::write_text(dir + "/" + name, bytes);
        return dir + "/" + name;
    }
};

// The code and message loading gives (CPC_SUCCESS and "" when it loads).
std::pair<cpc_result, std::string> attempt(const std::string& path) {
    try {
        cpc::load_mesh_file(path);
    } catch (const cpc::Error& e) {
        return {e.code(), e.what()};
    }
    return {CPC_SUCCESS, ""};
}

// Loading refuses with this code and a message that says `reason`.
void check_refused(const std::string& path, cpc_result code, const std::string& reason,
                   const std::string& also = "") {
    const auto [got, why] = attempt(path);
    CHECK(got == code);
    CHECK_THAT(why, Catch::Contains(reason) && Catch::Contains(also));
}

// A PLY body in one of the three encodings, from typed values row by row.
struct PlyBody {
    std::string format;  // ascii, binary_little_endian or binary_big_endian
    std::string bytes;
    void row(std::initializer_list<std::pair<const char*, double>> values) {
        for (const auto& [type, value] : values) put(type, value);
        if (format == "ascii") bytes.back() = '\n';
    }
    void put(const std::string& type, double value) {
        if (format == "ascii") {
            char text[40];
            std::snprintf(text, sizeof text, "%.17g ", value);
            bytes += text;
            return;
        }
        unsigned char raw[8];
        std::size_t size = 0;
        auto store = [&](auto typed) {
            size = sizeof typed;
            std::memcpy(raw, &typed, size);
        };
        if (type == "uchar") store(uint8_t(value));
        if (type == "ushort") store(uint16_t(value));
        if (type == "int") store(int32_t(value));
        if (type == "uint") store(uint32_t(value));
        if (type == "float") store(float(value));
        if (type == "double") store(value);
        REQUIRE(size > 0);
        for (std::size_t i = 0; i < size; ++i)
            bytes += char(raw[format == "binary_big_endian" ? size - 1 - i : i]);
    }
};

const char* const kFormats[] = {"ascii", "binary_little_endian", "binary_big_endian"};

std::string xyz_header(const std::string& format, int vertices) {
    return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) +
           "\nproperty float x\nproperty float y\nproperty float z\n";
}

// The unit square as four vertices, in the given format.
void square_vertices(PlyBody& body) {
    static const double corners[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    for (const auto& v : corners) body.row({{"float", v[0]}, {"float", v[1]}, {"float", v[2]}});
}

}  // namespace

// Four vertices with colours, a quality and a vertex list; two faces with a scalar; an edge element.
std::string extras_ply(const char* format) {
    PlyBody body{format, ""};
    const std::string header = "ply\nformat " + std::string(format) + " 1.0\ncomment made by a scanner\n"
                               "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                               "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                               "property float quality\nproperty list uchar int neighbours\n"
                               "element face 2\nproperty list uchar int vertex_indices\nproperty int flags\n"
                               "element edge 2\nproperty int vertex1\nproperty int vertex2\nend_header\n";
    body.row({{"float", 0}, {"float", 0}, {"float", 0}, {"uchar", 255}, {"uchar", 0}, {"uchar", 0},
              {"float", 0.5}, {"uchar", 2}, {"int", 1}, {"int", 3}});
    body.row({{"float", 1}, {"float", 0}, {"float", 0}, {"uchar", 0}, {"uchar", 255}, {"uchar", 0},
              {"float", 1.5}, {"uchar", 0}});
    body.row({{"float", 1}, {"float", 1}, {"float", 0}, {"uchar", 0}, {"uchar", 0}, {"uchar", 255},
              {"float", 2.5}, {"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 3}});
    body.row({{"float", 0}, {"float", 1}, {"float", 0}, {"uchar", 9}, {"uchar", 9}, {"uchar", 9},
              {"float", 3.5}, {"uchar", 1}, {"int", 2}});
    body.row({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}, {"int", 7}});
    body.row({{"uchar", 3}, {"int", 0}, {"int", 2}, {"int", 3}, {"int", 8}});
    body.row({{"int", 0}, {"int", 1}});
    body.row({{"int", 2}, {"int", 3}});
    return header + body.bytes;
}

TEST_CASE("a PLY with colours, a quality, vertex lists, face scalars and an edge element reads its own vertices "
          "and faces", "[mesh][loader]") {
    Files files("ply-extras");
    for (const char* format : kFormats) {
        INFO(format);
        const MeshData m = cpc::load_mesh_file(files.put("extras.ply", extras_ply(format)));
        CHECK(m.positions == std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
        CHECK(m.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
        CHECK(m.report.area == Approx(1.0));
        REQUIRE(m.vertex_properties.count("quality") == 1);
        CHECK(m.vertex_properties.at("quality") == std::vector<double>{0.5, 1.5, 2.5, 3.5});
        CHECK(m.vertex_properties.count("red") == 0);  // colours are no map
        CHECK(m.uvs.empty());
    }
}

TEST_CASE("a PLY read as laid out keeps its format, its vertex scalars in order and each face as listed",
          "[mesh][loader]") {
    Files files("ply-table");
    for (const char* format : kFormats) {
        INFO(format);
        const std::string path = files.put("extras.ply", extras_ply(format));
        const cpc::PlyTable t = cpc::read_ply_table(path, std::filesystem::file_size(path));
        CHECK(t.binary == (std::string(format) != "ascii"));
        CHECK(t.vertex_properties == std::vector<std::string>{"x", "y", "z", "red", "green", "blue", "quality"});
        REQUIRE(t.vertex_values.size() == 4);
        CHECK(t.vertex_values[0] == std::vector<double>{0, 0, 0, 255, 0, 0, 0.5});
        CHECK(t.vertex_values[3] == std::vector<double>{0, 1, 0, 9, 9, 9, 3.5});
        CHECK(t.faces == std::vector<std::vector<uint32_t>>{{0, 1, 2}, {0, 2, 3}});
    }
    // A quad stays one face of four corners (the loader fans it into two triangles).
    const std::string quad = files.put("quad.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                                                   "property float y\nproperty float z\nelement face 1\n"
                                                   "property list uchar int vertex_indices\nend_header\n"
                                                   "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
    CHECK(cpc::read_ply_table(quad, std::filesystem::file_size(quad)).faces ==
          std::vector<std::vector<uint32_t>>{{0, 1, 2, 3}});
    // Its checks are the loader's: a face naming a vertex the file lacks is refused by name.
    const std::string bad = files.put("bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                                 "property float y\nproperty float z\nelement face 1\n"
                                                 "property list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 2\n");
    CHECK_THROWS_WITH(cpc::read_ply_table(bad, std::filesystem::file_size(bad)), Catch::Contains("names vertex 1"));
}

TEST_CASE("MeshLab's per-face texcoords and uint or ushort list lengths read as written", "[mesh][loader]") {
    Files files("ply-variants");
    for (const char* format : kFormats) {
        INFO(format);
        SECTION(std::string("per-face texcoord lists keep each corner's uv, seams included: ") + format) {
            PlyBody body{format, ""};
            square_vertices(body);
            body.row({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}, {"uchar", 6}, {"float", 0}, {"float", 0},
                      {"float", 0.5}, {"float", 0}, {"float", 0.5}, {"float", 0.5}, {"int", 0}});
            body.row({{"uchar", 3}, {"int", 0}, {"int", 2}, {"int", 3}, {"uchar", 6}, {"float", 0.75}, {"float", 0},
                      {"float", 1}, {"float", 1}, {"float", 0.75}, {"float", 1}, {"int", 0}});
            const std::string header = xyz_header(format, 4) +
                                       "element face 2\nproperty list uchar int vertex_indices\n"
                                       "property list uchar float texcoord\nproperty int texnumber\nend_header\n";
            const MeshData m = cpc::load_mesh_file(files.put("meshlab.ply", header + body.bytes));
            CHECK(m.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
            const std::vector<double> corners = {0, 0, 0.5, 0, 0.5, 0.5, 0.75, 0, 1, 1, 0.75, 1};
            REQUIRE(m.corner_uvs.size() == corners.size());
            for (std::size_t i = 0; i < corners.size(); ++i) CHECK(m.corner_uvs[i] == Approx(corners[i]));
            // A vertex's own uv is its first corner's: vertex 0 sits on a seam.
            REQUIRE(m.uvs.size() == 8);
            CHECK(m.uvs[0] == 0.0);
            CHECK(m.uvs[6] == Approx(0.75));
            CHECK(m.uvs[7] == Approx(1.0));
        }
        SECTION(std::string("list lengths of any integer type, quads fan-triangulated: ") + format) {
            for (const char* length : {"uint", "ushort", "uchar", "int"}) {
                INFO(length);
                PlyBody body{format, ""};
                square_vertices(body);
                body.row({{length, 4}, {"uint", 0}, {"uint", 1}, {"uint", 2}, {"uint", 3}});
                const std::string header = xyz_header(format, 4) + "element face 1\nproperty list " + length +
                                           " uint vertex_indices\nend_header\n";
                const MeshData m = cpc::load_mesh_file(files.put("lengths.ply", header + body.bytes));
                CHECK(m.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
            }
        }
    }
    SECTION("a texcoord list that does not give two values per corner is refused by name") {
        check_refused(files.put(
            "badtex.ply", xyz_header("ascii", 3) + "element face 1\nproperty list uchar int vertex_indices\n"
                                                   "property list uchar float texcoord\nend_header\n"
                                                   "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 4 0 0 1 0\n"),
                      CPC_ERROR_FILE_FORMAT, "4 texcoord values for its 3 corners");
    }
    SECTION("a binary list length of 0xFFFFFFFF is named in the refusal") {
        PlyBody body{"binary_little_endian", ""};
        square_vertices(body);
        body.row({{"uint", 4294967295.0}, {"uint", 0}});
        check_refused(files.put("hugelist.ply", xyz_header("binary_little_endian", 4) +
                                                                       "element face 1\nproperty list uint uint "
                                                                       "vertex_indices\nend_header\n" + body.bytes),
                      CPC_ERROR_FILE_FORMAT, "declares a list of 4294967295 values");
    }
}

TEST_CASE("a non-finite coordinate is refused by name in every format", "[mesh][loader]") {
    Files files("nonfinite");
    const std::string face = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (const char* token : {"nan", "NaN", "inf", "-inf", "Infinity", "-nan"}) {
        INFO(token);
        const std::string t = token;
        const std::pair<std::string, std::string> cases[] = {
            {"a.ply", xyz_header("ascii", 3) + face + "0 0 0\n1 " + t + " 0\n0 1 0\n3 0 1 2\n"},
            {"a.obj", "v 0 0 0\nv 1 " + t + " 0\nv 0 1 0\nf 1 2 3\n"},
            {"a.off", "OFF\n3 1 0\n0 0 0\n1 " + t + " 0\n0 1 0\n3 0 1 2\n"},
            {"a.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 " + t +
                          " 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n"}};
        for (const auto& [name, text] : cases) {
            INFO(name);
            check_refused(files.put(name, text), CPC_ERROR_NONFINITE_VALUE, "vertex 1 has a non-finite coordinate");
        }
    }
    SECTION("binary PLY and binary STL") {
        PlyBody body{"binary_little_endian", ""};
        body.row({{"float", 0}, {"float", 0}, {"float", 0}});
        body.row({{"float", 1}, {"float", 0}, {"float", 0}});
        body.row({{"float", 0}, {"float", 1}, {"float", NAN}});
        body.row({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}});
        check_refused(files.put("b.ply", xyz_header("binary_little_endian", 3) + face + body.bytes),
                      CPC_ERROR_NONFINITE_VALUE, "vertex 2 has a non-finite coordinate");
        std::string stl(80, ' ');
        PlyBody facet{"binary_little_endian", ""};
        facet.row({{"uint", 1}});
        for (double v : {0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, double(INFINITY), 0.0})
            facet.put("float", v);
        facet.bytes += std::string(2, '\0');
        check_refused(files.put("b.stl", stl + facet.bytes), CPC_ERROR_NONFINITE_VALUE,
                      "vertex 2 has a non-finite coordinate");
    }
}

TEST_CASE("coordinates single precision cannot hold are refused with the reason, and so are meshes of zero extent",
          "[mesh][loader]") {
    Files files("narrowing");
    const std::string face = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    auto in_each_format = [&](const std::string& t) {
        std::vector<std::pair<std::string, std::string>> cases = {
            {"a.ply", xyz_header("ascii", 3) + face + "0 0 0\n1 0 0\n" + t + " 1 0\n3 0 1 2\n"},
            {"a.obj", "v 0 0 0\nv 1 0 0\nv " + t + " 1 0\nf 1 2 3\n"},
            {"a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n" + t + " 1 0\n3 0 1 2\n"},
            {"a.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex " + t +
                          " 1 0\nendloop\nendfacet\nendsolid s\n"}};
        return cases;
    };
    for (const auto& [token, reason] : {std::pair<const char*, const char*>{"1e-300", "nonzero but rounding to zero"},
                                        {"-1e-400", "nonzero but rounding to zero"},
                                        {"1e39", "beyond its range"},
                                        {"-1e400", "beyond its range"}}) {
        for (const auto& [name, text] : in_each_format(token)) {
            INFO(name << " " << token);
            check_refused(files.put(name, text), CPC_ERROR_FILE_FORMAT,
                          "vertex 2 has a coordinate (" + std::string(token) + ") that single precision cannot hold",
                          reason);
        }
    }
    SECTION("a binary double that float would round to zero") {
        PlyBody body{"binary_big_endian", ""};
        body.row({{"double", 0}, {"double", 0}, {"double", 0}});
        body.row({{"double", 1}, {"double", 1e-300}, {"double", 0}});
        body.row({{"double", 0}, {"double", 1}, {"double", 0}});
        body.row({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}});
        const std::string header = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
                                   "property double y\nproperty double z\n" + face;
        check_refused(files.put("d.ply", header + body.bytes), CPC_ERROR_FILE_FORMAT, "vertex 1 has a coordinate",
                      "rounding to zero");
    }
    SECTION("float's subnormal values are held, and read") {
        for (const auto& [name, text] : in_each_format("1e-40")) {
            INFO(name);
            CHECK(attempt(files.put(name, text)).first == CPC_SUCCESS);
        }
        CHECK(cpc::load_mesh_file(files.dir + "/a.obj").positions[6] == Approx(1e-40).epsilon(1e-3));
    }
    SECTION("all vertices at one point, or an extent beyond float's range") {
        const std::pair<const char*, std::string> same[] = {
            {"same.obj", "v 2 2 2\nv 2 2 2\nv 2 2 2\nf 1 2 3\n"},
            {"same.off", "OFF\n3 1 0\n2 2 2\n2 2 2\n2 2 2\n3 0 1 2\n"},
            {"same.ply", xyz_header("ascii", 3) + face + "2 2 2\n2 2 2\n2 2 2\n3 0 1 2\n"},
            {"same.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 2 2 2\nvertex 2 2 2\nvertex 2 2 2\n"
                         "endloop\nendfacet\nendsolid s\n"}};
        for (const auto& [name, text] : same) {
            INFO(name);
            check_refused(files.put(name, text), CPC_ERROR_EMPTY_MESH, "zero extent");
        }
        check_refused(files.put("wide.obj", "v -3e38 0 0\nv 3e38 0 0\nv 0 3e38 0\nf 1 2 3\n"),
                      CPC_ERROR_FILE_FORMAT, "extent", "beyond single precision");
    }
}

TEST_CASE("OBJ texture and normal references beyond those defined are refused, those within read",
          "[mesh][loader]") {
    Files files("obj-refs");
    const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n";
    const std::pair<const char*, const char*> refused[] = {
        {"f 1/1 2/2 3/4\n", "face names texture coordinate 4 but 3 texture coordinates precede it"},
        {"f 1/1 2/2 3/-4\n", "face names texture coordinate -4"},
        {"f 1/1/1 2/2/1 3/3/2\n", "face names normal 2 but 1 normals precede it"},
        {"f 1//1 2//1 3//9\n", "face names normal 9"},
        {"f 1/x 2/2 3/3\n", "malformed face reference '1/x'"}};
    for (const auto& [faces, reason] : refused) {
        INFO(faces);
        check_refused(files.put("bad.obj", head + faces), CPC_ERROR_FILE_FORMAT, reason);
    }
    for (const char* faces : {"f 1/1 2/2 3/3\n", "f 1/-3/1 2/-2/1 3/-1/1\n", "f -3/1 -2/2 -1/3\n"}) {
        INFO(faces);
        const MeshData m = cpc::load_mesh_file(files.put("fine.obj", head + faces));
        CHECK(m.corner_uvs == std::vector<double>{0, 0, 1, 0, 0, 1});
    }
    // A texture coordinate its reader cannot take whole would shift every later index.
    check_refused(files.put("short.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0\nvt 1 0\nf 1/1 2/2 3/2\n"),
                  CPC_ERROR_FILE_FORMAT, "line 4: a texture coordinate needs 2 numbers");
}

TEST_CASE("OFF comment lines are read past, before the counts and between the vertices", "[mesh][loader]") {
    // OpenMesh's reader took a comment for the counts and then read counts it never set
    // (uninitialised: no mesh, or billions of faces; found by fuzzing).
    Files files("off-comments");
    std::ifstream f(std::string(CPC_SOURCE_DIR) + "/tests/fuzz/corpus/load/found-off-comment-uninitialised-counts",
                    std::ios::binary);
    const std::string found((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    REQUIRE(found.size() == 54);
    for (const std::string& text : {found.substr(1), std::string("OFF\n# made by hand\n\n4 1 0\n# the square\n0 0 0\n"
                                                                 "1 0 0\n  # a comment\n1 1 0\n0 1 0\n4 0 1 2 3\n")}) {
        for (int again = 0; again < 2; ++again) {  // the reader kept state from one file to the next
            const MeshData m = cpc::load_mesh_file(files.put("square.off", text));
            CHECK(m.positions == std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
            CHECK(m.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
        }
    }
}

TEST_CASE("OFF with more faces than its header declares is refused, never cut short", "[mesh][loader]") {
    Files files("off-extra");
    const std::string body = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n";
    check_refused(files.put("extra.off", "OFF\n4 1 0\n" + body + "3 0 2 3\n"), CPC_ERROR_FILE_FORMAT,
                  "goes on after the 1 faces its header declares");
    // Blank lines and comments after the last face are no faces.
    CHECK(cpc::load_mesh_file(files.put("fine.off", "OFF\n4 1 0\n" + body + "\n# end\n  \n")).report.triangles == 1);
    check_refused(files.put("b.off", "OFF BINARY\n"), CPC_ERROR_FILE_FORMAT, "binary OFF");
}

TEST_CASE("a UTF-8 byte order mark at the start of an OBJ, OFF or ascii PLY is skipped", "[mesh][loader]") {
    Files files("bom");
    const std::string bom = "\xEF\xBB\xBF";
    const std::pair<const char*, std::string> cases[] = {
        {"m.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"},
        {"m.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"},
        {"m.ply", xyz_header("ascii", 4) + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                           "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"}};
    for (const auto& [name, text] : cases) {
        INFO(name);
        const MeshData plain = cpc::load_mesh_file(files.put(name, text));
        const MeshData marked = cpc::load_mesh_file(files.put(std::string("bom-") + name, bom + text));
        CHECK(marked.positions == plain.positions);
        CHECK(marked.triangles == plain.triangles);
        CHECK(marked.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
    }
}

TEST_CASE("a FIFO, a device or a socket as mesh is refused before opening could block", "[mesh][loader]") {
    Files files("fifo");
    const std::string fifo = files.dir + "/pipe.obj";
    REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
    check_refused(fifo, CPC_ERROR_FILE_READ, "not a regular file");  // opening it would wait for a writer forever
    check_refused("/dev/null", CPC_ERROR_FILE_READ, "not a regular file");
    // A link to a regular file is that file.
    const std::string target = files.put("real.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::filesystem::create_symlink(target, files.dir + "/link.obj");
    CHECK(cpc::load_mesh_file(files.dir + "/link.obj").report.triangles == 1);
}

TEST_CASE("the fuzz corpus's packed meshes are of this format: seeds unpack, flipped ones are refused",
          "[mesh][pack]") {
    const std::filesystem::path corpus = std::filesystem::path(CPC_SOURCE_DIR) / "tests/fuzz/corpus/unpack";
    int seeds = 0, flipped = 0;
    for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
        std::ifstream f(entry.path(), std::ios::binary);
        const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        const std::string name = entry.path().filename().string();
        INFO(name);
        if (name.rfind("flipped-", 0) == 0) {
            ++flipped;
            CHECK(cpc_test::code_of([&] { cpc::unpack_mesh(bytes.data(), bytes.size()); }) == CPC_ERROR_FILE_FORMAT);
            continue;
        }
        if (name.rfind("found-", 0) == 0) continue;
        ++seeds;
        const MeshData m = cpc::unpack_mesh(bytes.data(), bytes.size());
        CHECK(cpc::pack_mesh(m) == bytes);
    }
    CHECK(seeds >= 2);
    CHECK(flipped >= 2);
}

TEST_CASE("an STL too short to hold a facet is refused before its reader reads past the end", "[mesh][loader]") {
    Files files("stl-short");
    for (const std::string& bytes :
         {std::string("solid s\nendsolid s\n"), std::string(83, '\0'), std::string("\x7f")}) {
        check_refused(files.put("short.stl", bytes), CPC_ERROR_FILE_FORMAT, "bytes holds no facet");
    }
}

TEST_CASE("an ascii STL facet without three whole vertex lines after its 'outer' is refused", "[mesh][loader]") {
    // OpenMesh reads the three lines after any line holding "outer" as a word and three floats,
    // keeping what a failed read leaves: uninitialised values (valgrind; found by fuzzing).
    Files files("stl-outer");
    for (const char* found : {"found-stl-outer-without-vertices", "found-stl-outer-bad-vertex"}) {
        INFO(found);
        std::ifstream f(std::string(CPC_SOURCE_DIR) + "/tests/fuzz/corpus/load/" + found, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        REQUIRE(bytes.size() > 84);
        CHECK(attempt(files.put("found.stl", bytes.substr(1))).first == CPC_ERROR_FILE_FORMAT);
    }
    const std::string head = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n";
    check_refused(files.put("two.stl", head + "endloop\nendfacet\nendsolid s\n"), CPC_ERROR_FILE_FORMAT,
                  "line 6: a coordinate needs 3 numbers");
    check_refused(files.put("short.stl", head + "vertex 0 1\nendloop\nendfacet\nendsolid s\n"), CPC_ERROR_FILE_FORMAT,
                  "line 6: a coordinate needs 3 numbers");
    // A normal is not used: one that is no number does not refuse the file.
    const MeshData m = cpc::load_mesh_file(files.put(
        "normal.stl", "solid s\nfacet normal x y z\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                      "endloop\nendfacet\nendsolid s\n"));
    CHECK(m.triangles.size() == 3);
}
