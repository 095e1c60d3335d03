// SPDX-License-Identifier: Apache-2.0
// Mesh flattening: CSR adjacency, edge lengths, effective areas and the
// defect report, on hand-computed meshes, a suite of generated meshes and the
// real scans; and the file loader.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <set>
#include <tuple>

#include "io/ply_writer.hpp"
#include "mesh/corner_angles.hpp"
#include "mesh/curve.hpp"
#include "mesh/generators.hpp"
#include "mesh/loader.hpp"
#include "mesh/mesh_data.hpp"
#include "support.hpp"
#include "white_box.hpp"
#include "util/error.hpp"

using cpc::MeshData;

namespace {

MeshData soup(std::vector<double> p, std::vector<uint32_t> t) { return cpc::build_mesh_data(std::move(p), std::move(t), {}); }

std::vector<uint32_t> row(const MeshData& m, uint32_t v) {
    return {m.neighbours.begin() + m.row_offsets[v], m.neighbours.begin() + m.row_offsets[v + 1]};
}

using cpc_test::code_of;

// Loading `path` fails as a far-from-origin file read in float must: by name, with the file's.
void check_refused_as_float(const std::string& path, const std::string& what) {
    try {
        cpc::load_mesh_file(path);
        FAIL("read a mesh its reader moved by more than a hundredth of its edges");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_FILE_FORMAT);
        CHECK_THAT(e.what(), Catch::Contains(what + " is read in single precision") && Catch::Contains(path));
    }
}

// Invariants every flattened mesh must satisfy.
void check_invariants(const MeshData& m) {
    const std::size_t n = m.vertex_count();
    REQUIRE(m.row_offsets.size() == n + 1);
    REQUIRE(m.neighbours.size() == 2 * m.report.edges);
    REQUIRE(m.edge_lengths.size() == m.neighbours.size());
    double area = 0;
    for (std::size_t v = 0; v < n; ++v) {
        REQUIRE(std::isfinite(m.vertex_areas[v]));
        REQUIRE(m.vertex_areas[v] >= 0);
        area += m.vertex_areas[v];
        for (uint32_t e = m.row_offsets[v]; e < m.row_offsets[v + 1]; ++e) {
            const uint32_t w = m.neighbours[e];
            REQUIRE(w != v);
            if (e > m.row_offsets[v]) REQUIRE(m.neighbours[e - 1] < w);
            const auto back = row(m, w);
            REQUIRE(std::binary_search(back.begin(), back.end(), uint32_t(v)));
            double d2 = 0;
            for (int k = 0; k < 3; ++k) d2 += std::pow(m.positions[3 * v + k] - m.positions[3 * w + k], 2);
            REQUIRE(m.edge_lengths[e] == float(std::sqrt(d2)));
        }
        if (!m.used[v]) REQUIRE(m.row_offsets[v] == m.row_offsets[v + 1]);
    }
    REQUIRE(area == Approx(m.report.area).epsilon(1e-12));
    // Corner lists: each vertex's triangles of three distinct corners in input order, with the
    // other two corners in the triangle's order after it (what the fmm fronts unfold across).
    std::vector<std::vector<uint32_t>> pairs(n);
    for (std::size_t i = 0; i + 2 < m.triangles.size(); i += 3) {
        const uint32_t* t = &m.triangles[i];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        for (int k = 0; k < 3; ++k) pairs[t[k]].insert(pairs[t[k]].end(), {t[(k + 1) % 3], t[(k + 2) % 3]});
    }
    REQUIRE(m.corner_offsets.size() == n + 1);
    REQUIRE(m.corner_pairs.size() == 2 * std::size_t(m.corner_offsets[n]));
    for (std::size_t v = 0; v < n; ++v)
        REQUIRE(std::vector<uint32_t>(m.corner_pairs.begin() + 2 * m.corner_offsets[v],
                                      m.corner_pairs.begin() + 2 * m.corner_offsets[v + 1]) == pairs[v]);
}

}  // namespace

TEST_CASE("a single triangle flattens to three edges and thirds of its area", "[mesh]") {
    const MeshData m = soup({0, 0, 0, 3, 0, 0, 0, 4, 0}, {0, 1, 2});
    check_invariants(m);
    CHECK(m.report.edges == 3);
    CHECK(m.report.boundary_edges == 3);
    CHECK(m.report.components == 1);
    CHECK(m.report.area == Approx(6.0));
    for (double a : m.vertex_areas) CHECK(a == Approx(2.0));
    CHECK(row(m, 0) == std::vector<uint32_t>{1, 2});
    CHECK(m.edge_lengths[m.row_offsets[1] + 1] == 5.0f);  // 1 -> 2 is the hypotenuse
    CHECK(m.report.mean_edge_length == Approx(4.0));
    CHECK(m.report.bbox_diagonal == Approx(5.0));
}

TEST_CASE("a mesh's farthest coordinate is the largest |x|, |y|, |z| of its bounding box", "[mesh]") {
    CHECK(soup({0, 0, 0, 3, 0, 0, 0, 4, 0}, {0, 1, 2}).report.farthest_coordinate() == 4.0);
    CHECK(soup({-7, 1, 2, 3, 1, 2, 0, 4, 2}, {0, 1, 2}).report.farthest_coordinate() == 7.0);
    CHECK(soup({1, 1, -2, 1, 2, -9.5, 2, 1, 3}, {0, 1, 2}).report.farthest_coordinate() == 9.5);
}

TEST_CASE("a unit square of two triangles shares its diagonal", "[mesh]") {
    const MeshData m = soup({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3});
    check_invariants(m);
    CHECK(m.report.edges == 5);
    CHECK(m.report.boundary_edges == 4);
    CHECK(m.vertex_areas[0] == Approx(1.0 / 3));
    CHECK(m.vertex_areas[1] == Approx(1.0 / 6));
    CHECK(m.vertex_areas[2] == Approx(1.0 / 3));
    CHECK(m.vertex_areas[3] == Approx(1.0 / 6));
    CHECK(row(m, 0) == std::vector<uint32_t>{1, 2, 3});
    CHECK(row(m, 1) == std::vector<uint32_t>{0, 2});
}

TEST_CASE("a tetrahedron is closed", "[mesh]") {
    const MeshData m = soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
    check_invariants(m);
    CHECK(m.report.edges == 6);
    CHECK(m.report.boundary_edges == 0);
    CHECK(m.report.nonmanifold_edges == 0);
    const double big = std::sqrt(3.0) / 2.0;  // the slanted face
    CHECK(m.report.area == Approx(1.5 + big));
    CHECK(m.vertex_areas[0] == Approx(1.5 / 3));
    CHECK(m.vertex_areas[1] == Approx((1.0 + big) / 3));
}

TEST_CASE("defects are counted, never turned into NaN", "[mesh]") {
    SECTION("three triangles on one edge make it non-manifold") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0, 1}, {0, 1, 2, 1, 0, 3, 0, 1, 4});
        check_invariants(m);
        CHECK(m.report.nonmanifold_edges == 1);
        CHECK(m.report.boundary_edges == 6);
        CHECK(m.report.edges == 7);
    }
    SECTION("an isolated vertex has no area and no neighbours") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5}, {0, 1, 2});
        check_invariants(m);
        CHECK(m.report.isolated_vertices == 1);
        CHECK(m.vertex_areas[3] == 0.0);
        CHECK(m.report.bbox_diagonal == Approx(std::sqrt(2.0)));  // unused vertices do not stretch the box
    }
    SECTION("collinear and repeated-index triangles are degenerate") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0}, {0, 1, 2, 0, 0, 3, 0, 1, 3});
        check_invariants(m);
        CHECK(m.report.degenerate_triangles == 2);
        CHECK(m.report.area == Approx(0.5));
    }
    SECTION("two separate triangles are two components") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0}, {0, 1, 2, 3, 4, 5});
        check_invariants(m);
        CHECK(m.report.components == 2);
    }
    SECTION("coincident vertices give a zero-length edge, not a NaN") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0}, {0, 1, 2, 3, 1, 2});
        check_invariants(m);
        CHECK(m.report.components == 1);
    }
}

TEST_CASE("invalid input is refused with the code naming the problem", "[mesh]") {
    CHECK(code_of([] { soup({}, {}); }) == CPC_ERROR_EMPTY_MESH);
    CHECK(code_of([] { soup({0, 0, 0, 1, 0, 0, 0, 1, 0}, {}); }) == CPC_ERROR_EMPTY_MESH);
    CHECK(code_of([] { soup({0, 0, NAN, 1, 0, 0, 0, 1, 0}, {0, 1, 2}); }) == CPC_ERROR_NONFINITE_VALUE);
    CHECK(code_of([] { soup({0, 0, 0, 1, 0, 0, 0, 1, INFINITY}, {0, 1, 2}); }) == CPC_ERROR_NONFINITE_VALUE);
    CHECK(code_of([] { soup({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 3}); }) == CPC_ERROR_INDEX_OUT_OF_RANGE);
}

TEST_CASE("generated meshes have the topology they promise", "[mesh]") {
    SECTION("icosphere: closed, Euler characteristic 2, area near 4 pi r^2") {
        for (uint32_t s : {0u, 1u, 3u}) {
            const MeshData m = cpc::make_icosphere(2.0, s);
            check_invariants(m);
            CHECK(m.report.vertices == 10 * (std::size_t(1) << (2 * s)) + 2);
            CHECK(m.report.boundary_edges == 0);
            CHECK(long(m.report.vertices) - long(m.report.edges) + long(m.report.triangles) == 2);
            for (std::size_t v = 0; v < m.vertex_count(); ++v)
                CHECK(std::hypot(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]) ==
                      Approx(2.0));
        }
        CHECK(cpc::make_icosphere(1.0, 5).report.area == Approx(4 * M_PI).epsilon(0.01));
    }
    SECTION("torus: closed, Euler characteristic 0") {
        const MeshData m = cpc::make_torus(1.0, 0.3, 40, 17);
        check_invariants(m);
        CHECK(m.report.boundary_edges == 0);
        CHECK(long(m.report.vertices) - long(m.report.edges) + long(m.report.triangles) == 0);
        CHECK(m.report.area == Approx(4 * M_PI * M_PI * 0.3).epsilon(0.02));
    }
    SECTION("grid: exact area, one boundary loop, uvs in the unit square") {
        const MeshData m = cpc::make_grid(2.0, 1.0, 30, 20, 0.3, true, 5);
        check_invariants(m);
        CHECK(m.report.area == Approx(2.0));
        CHECK(m.report.boundary_edges == 2 * (30 + 20));
        CHECK(m.uvs.size() == 2 * m.vertex_count());
        CHECK(m.report.degenerate_triangles == 0);
    }
    SECTION("generators refuse absurd parameters") {
        CHECK(code_of([] { cpc::make_icosphere(-1, 2); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([] { cpc::make_icosphere(1, 12); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([] { cpc::make_torus(0.2, 0.3, 10, 10); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([] { cpc::make_grid(1, NAN, 4, 4, 0, false, 1); }) == CPC_ERROR_INVALID_PARAMETER);
        CHECK(code_of([] { cpc::make_grid(1, 1, 4, 4, 0.9, false, 1); }) == CPC_ERROR_INVALID_PARAMETER);
    }
}

TEST_CASE("the real scans load with the counts their sources give", "[mesh][shared]") {
    struct Expect {
        const char* name;
        std::size_t vertices, triangles, boundary_edges, isolated;
        bool uvs;
    };
    for (const Expect& e : {Expect{"bunny.obj", 35947, 69451, 223, 1113, false},
                            Expect{"camelhead.obj", 11381, 22704, 56, 0, false},
                            Expect{"spot.obj", 2930, 5856, 0, 0, true}}) {
        const std::string path = cpc_test::shared_mesh(e.name);
        if (path.empty()) {
            cpc_test::cannot_run(std::string("shared mesh ") + e.name + " not found");
            continue;
        }
        INFO(e.name);
        const MeshData m = cpc::load_mesh_file(path);
        check_invariants(m);
        CHECK(m.report.vertices == e.vertices);
        CHECK(m.report.triangles == e.triangles);
        CHECK(m.report.boundary_edges == e.boundary_edges);
        CHECK(m.report.isolated_vertices == e.isolated);
        CHECK(m.report.components == 1);
        CHECK(!m.uvs.empty() == e.uvs);
    }
}

TEST_CASE("the loader reads each format and triangulates polygons", "[mesh][io]") {
    const std::string dir = cpc_test::temp_dir("loader");
    SECTION("OBJ with a quad and a pentagon, vertex order kept") {
        const std::string p = dir + "/poly.obj";
        cpc_test::write_text(p, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 9 9 9\n"
                                "f 1 2 3 4\nf 2 5 6 3\n");
        const MeshData m = cpc::load_mesh_file(p);
        CHECK(m.report.vertices == 7);
        CHECK(m.report.triangles == 4);
        CHECK(m.report.isolated_vertices == 1);
        CHECK(m.positions[3 * 4] == 2.0);
        CHECK(m.report.area == Approx(2.0));
    }
    SECTION("OBJ faces: repeated corners dropped, each vertex's uv the last a face gives it, groups and "
            "negative references") {
        const std::string p = dir + "/faces.obj";
        cpc_test::write_text(p, "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\ng b\n  v 0 1 0\nv 0.5 .5 -1.25e-1\n"
                                "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvt 0.25 0.75\n"
                                "f 1/1 2/2 3/3 4/4\r\nf -5/1 -4/2 -1/5\nf 2 2 3 5\nf 1 1 2\no c\nf 3/3\t4 5/6\n");
        const MeshData m = cpc::load_mesh_file(p);
        REQUIRE(m.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4, 1, 2, 4, 2, 3, 4});
        CHECK(m.positions[3 * 4 + 1] == 0.5);
        CHECK(m.positions[3 * 4 + 2] == -0.125);
        // Face corner uvs where the face gives one per corner, else the vertex's: vertex 4's
        // last is vt 6 (the face with a corner without one).
        const std::vector<double> expected = {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1, 0, 0, 1, 0, 0.5, 0.5,
                                              1, 0, 1, 1, 0.25, 0.75, 1, 1, 0, 1, 0.25, 0.75};
        REQUIRE(m.corner_uvs.size() == expected.size());
        for (std::size_t i = 0; i < expected.size(); ++i) CHECK(m.corner_uvs[i] == Approx(expected[i]));
    }
    SECTION("OBJ far from the origin (a georeferenced scan) keeps its points apart") {
        // Rounded to float, points 1e6 units out fall on a 0.0625 grid: these 0.05 apart merged.
        const std::string p = dir + "/geo.obj";
        std::string text;
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i)
                text += "v " + std::to_string(1000000 + 0.05 * i) + " " + std::to_string(5000000 + 0.05 * j) + " 250\n";
        cpc_test::write_text(p, text + "f 1 2 5 4\nf 2 3 6 5\nf 4 5 8 7\nf 5 6 9 8\n");
        const MeshData m = cpc::load_mesh_file(p);
        REQUIRE(m.report.vertices == 9);
        CHECK(m.positions[3 * 1] == Approx(1000000.05).epsilon(0).margin(1e-6));
        CHECK(m.positions[3 * 3 + 1] == Approx(5000000.05).epsilon(0).margin(1e-6));
        CHECK(m.report.area == Approx(0.01).epsilon(1e-6));
    }
    SECTION("OFF far from the origin, which its float reader would merge, is refused by name") {
        const std::string p = dir + "/geo.off";
        std::string text = "OFF\n9 4 0\n";
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i)
                text += std::to_string(1000000 + 0.05 * i) + " " + std::to_string(5000000 + 0.05 * j) + " 250\n";
        const std::string faces = "4 0 1 4 3\n4 1 2 5 4\n4 3 4 7 6\n4 4 5 8 7\n";
        cpc_test::write_text(p, text + faces);
        check_refused_as_float(p, "OFF");
        // The same mesh 1e3 out (float's steps a thousandth of its edges) reads.
        std::string near = "OFF\n9 4 0\n";
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i)
                near += std::to_string(1000 + 0.05 * i) + " " + std::to_string(0.05 * j) + " 0\n";
        cpc_test::write_text(p, near + faces);
        CHECK(cpc::load_mesh_file(p).report.area == Approx(0.01).epsilon(1e-3));
    }
    SECTION("OBJ whose lines a lone carriage return separates is one line, as the checks read it") {
        const std::string p = dir + "/cr.obj";
        cpc_test::write_text(p, "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r");
        CHECK(code_of([&] { cpc::load_mesh_file(p); }) == CPC_ERROR_EMPTY_MESH);
        cpc_test::write_text(p, "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n");  // CR LF ends lines
        CHECK(cpc::load_mesh_file(p).report.triangles == 1);
    }
    SECTION("OBJ with a NUL byte inside its uv lines (found by fuzzing) reads every uv from the file") {
        // tinyobjloader ends a number at a NUL where the checks read on, and read uvs the file does
        // not hold.  Such files go to OpenMesh's reader, as lone carriage returns do.
        std::ifstream f(std::string(CPC_SOURCE_DIR) + "/tests/fuzz/corpus/load/found-obj-nul-in-uv-line",
                        std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        REQUIRE(bytes.size() > 100);
        const std::string p = dir + "/nul.obj";
        cpc_test::write_text(p, bytes.substr(1));  // the fuzz target's first byte picks the format
        const MeshData m = cpc::load_mesh_file(p);
        CHECK(m.report.triangles == 6);  // its six face lines of three corners
        CHECK(m.corner_uvs.empty());      // none of them names a uv
        for (const double uv : m.uvs) CHECK(std::isfinite(uv));
    }
    SECTION("OBJ with a face of 300 corners") {
        const std::string p = dir + "/disk.obj";
        std::string text, face = "f";
        for (int i = 0; i < 300; ++i) {
            const double a = 2 * M_PI * i / 300;
            text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
            face += " " + std::to_string(i + 1);
        }
        cpc_test::write_text(p, text + face + "\n");
        const MeshData m = cpc::load_mesh_file(p);
        CHECK(m.report.vertices == 300);
        CHECK(m.report.triangles == 298);
        CHECK(m.report.isolated_vertices == 0);
        CHECK(m.report.area == Approx(M_PI).epsilon(1e-3));
    }
    SECTION("OFF") {
        const std::string p = dir + "/tet.off";
        cpc_test::write_text(p, "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
        const MeshData m = cpc::load_mesh_file(p);
        CHECK(m.report.triangles == 4);
        CHECK(m.report.boundary_edges == 0);
    }
    SECTION("ascii STL merges repeated corners") {
        const std::string p = dir + "/two.stl";
        cpc_test::write_text(p,
                             "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
                             "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\n"
                             "vertex 0 1 0\nendloop\nendfacet\nendsolid s\n");
        const MeshData m = cpc::load_mesh_file(p);
        CHECK(m.report.triangles == 2);
        CHECK(m.report.vertices == 4);
        CHECK(m.report.edges == 5);
    }
    SECTION("binary and ascii PLY written by libcpc read back") {
        const MeshData g = cpc::make_grid(1.0, 1.0, 7, 5, 0.2, true, 3);
        std::vector<double> lnq(g.vertex_count(), 0.25);
        for (bool ascii : {false, true}) {
            const std::string p = dir + (ascii ? "/a.ply" : "/b.ply");
            cpc::write_ply(p, g, {&lnq, nullptr}, ascii);
            const MeshData m = cpc::load_mesh_file(p);
            CHECK(m.report.vertices == g.report.vertices);
            CHECK(m.report.triangles == g.report.triangles);
            CHECK(m.triangles == g.triangles);
            CHECK(m.report.area == Approx(1.0).epsilon(1e-6));
        }
    }
    SECTION("missing, unknown and malformed files") {
        CHECK(code_of([&] { cpc::load_mesh_file(dir + "/nope.obj"); }) == CPC_ERROR_FILE_NOT_FOUND);
        cpc_test::write_text(dir + "/mesh.xyz", "1 2 3\n");
        CHECK(code_of([&] { cpc::load_mesh_file(dir + "/mesh.xyz"); }) == CPC_ERROR_FILE_FORMAT);
        CHECK(code_of([&] { cpc::load_mesh_file(dir); }) == CPC_ERROR_FILE_READ);
        cpc_test::write_text(dir + "/bad.off", "this is not an OFF file\n");
        CHECK(code_of([&] { cpc::load_mesh_file(dir + "/bad.off"); }) == CPC_ERROR_FILE_FORMAT);
        cpc_test::write_text(dir + "/points.obj", "v 0 0 0\nv 1 0 0\n");
        CHECK(code_of([&] { cpc::load_mesh_file(dir + "/points.obj"); }) == CPC_ERROR_EMPTY_MESH);
        cpc_test::write_text(dir + "/nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        const cpc_result r = code_of([&] { cpc::load_mesh_file(dir + "/nan.obj"); });
        CHECK((r == CPC_ERROR_NONFINITE_VALUE || r == CPC_ERROR_FILE_FORMAT));
    }
    SECTION("hostile files are refused up front, never hang or allocate for their claims") {
        auto refused = [&](const std::string& name, const std::string& text) {
            cpc_test::write_text(dir + "/" + name, text);
            return code_of([&] { cpc::load_mesh_file(dir + "/" + name); });
        };
        CHECK(refused("empty.obj", "") == CPC_ERROR_FILE_FORMAT);
        // A PLY header that never ends made OpenMesh's parser loop forever (found by fuzzing).
        CHECK(refused("loop.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty list uchar \nv 0 0 0\n") ==
              CPC_ERROR_FILE_FORMAT);
        // OpenMesh reads an obj_info line word by word as keywords: a "property" there swallowed
        // "end_header" as its name and left the reader looping at the end of the file (found by fuzzing).
        for (const char* word : {"property", "element", "end_header", "comment"})
            CHECK(refused("objinfo.ply", std::string("ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
                                                     "obj_info made with ") + word + " x\nend_header\n") ==
                  CPC_ERROR_FILE_FORMAT);
        CHECK(refused("objinfo_fine.ply", "ply\nformat ascii 1.0\nobj_info scanned 2024\n" + std::string(
                                              "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                              "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                              "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")) == CPC_SUCCESS);
        {  // The input the fuzzer found, as committed in its corpus (its first byte picks the format).
            std::ifstream f(std::string(CPC_SOURCE_DIR) + "/tests/fuzz/corpus/load/found-ply-obj-info-hang",
                            std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
            REQUIRE(bytes.size() == 230);
            CHECK(refused("obj_info_hang.ply", bytes.substr(1)) == CPC_ERROR_FILE_FORMAT);
        }
        // A property before any element crashed OpenMesh's PLY reader (found by fuzzing).
        CHECK(refused("orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nelement face 0\nend_header\n") ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("noformat.ply", "ply\nelement vertex 0\nend_header\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
                                  "property float x\nend_header\n") == CPC_ERROR_FILE_FORMAT);
        // A bad corner count sent OpenMesh's OFF reader allocating without end (found by fuzzing).
        CHECK(refused("corners.off", "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2-3 1 ;3 v c\n") ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("sameline.off", "OFF\r3 0 2\n 13 -1 3 1 13 3 3\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("junkname.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float z\xff\xff face 1\n"
                                      "end_header\n0\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("huge.off", "OFF\n900000000 900000000 0\n0 0 0\n") == CPC_ERROR_FILE_FORMAT);
        // A body shorter than its counts left OpenMesh reading past the end (a texture from nothing, at times).
        CHECK(refused("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("nofaces.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n") == CPC_ERROR_FILE_FORMAT);
        // The variants too: a huge corner count in an STOFF sent OpenMesh allocating (found by fuzzing).
        CHECK(refused("huge.stoff.off", "STOFF\n4 2 0\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n"
                                        "4444444444444444444 0 1 2\n3 0 2 3\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("short.stoff.off", "STOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("fine.stoff.off", "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n") == CPC_SUCCESS);
        CHECK(refused("fine.noff.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n") == CPC_SUCCESS);
        CHECK(refused("colour.coff.off", "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n3 0 1 2\n") ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("garbage.stl", std::string("\x7f\x45\x4c\x46\x02\x01\x01\x00\xff\xfe", 10)) ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("truncated.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                       "property float y\nproperty float z\nelement face 1\n"
                                       "property list uchar int vertex_indices\nend_header\n\x01\x02") ==
              CPC_ERROR_FILE_FORMAT);
        // OpenMesh's OBJ reader aborted the process on an empty face line (found by fuzzing).
        CHECK(refused("emptyface.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf \nf /2 3\n") == CPC_ERROR_FILE_FORMAT);
        static const char crface[] = " 0\nv 3\n f\r/3 10 0\0\0 03\0";  // embedded NULs: sized by the array
        CHECK(refused("crface.obj", std::string(crface, sizeof crface - 1)) == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("ahead.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n") == CPC_ERROR_FILE_FORMAT);
        CHECK(refused("repeated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 1 2 3\n") == CPC_SUCCESS);
        // An ascii face list claiming billions of corners sent OpenMesh allocating until memory ran out
        // (found by fuzzing); so does a binary one.
        const std::string tri_header = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        CHECK(refused("hugelist.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                      "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
                                      "end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n") == CPC_ERROR_FILE_FORMAT);
        std::string binary = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
        binary += std::string(36, '\0') + std::string("\xff\xff\xff\x7f", 4) + std::string(12, '\0');
        CHECK(refused("hugelist_bin.ply", binary) == CPC_ERROR_FILE_FORMAT);
        // A body that stops short, or holds words where numbers belong.
        CHECK(refused("short.ply", "ply\nformat ascii 1.0\n" + tri_header + "0 0 0\n1 0 0\n0 1\n") ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("words.ply", "ply\nformat ascii 1.0\n" + tri_header + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n") ==
              CPC_ERROR_FILE_FORMAT);
        CHECK(refused("fine.ply", "ply\nformat ascii 1.0\n" + tri_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n") ==
              CPC_SUCCESS);
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("an ASCII STL far from the origin, which its float reader would move, is refused by name",
          "[mesh][io]") {
    const std::string dir = cpc_test::temp_dir("loader-stl");
    // Two facets per cell of a 3 x 3 grid of step h at (x0, y0).
    const auto facets = [](double x0, double y0, double h) {
        const auto corner = [&](int i, int j) { return std::array<double, 3>{x0 + h * i, y0 + h * j, 250}; };
        std::vector<std::array<double, 3>> out;
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
                for (const auto& c : {corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j),
                                      corner(i + 1, j + 1), corner(i, j + 1)})
                    out.push_back(c);
        return out;
    };
    const auto ascii = [](const std::vector<std::array<double, 3>>& corners) {
        std::string text = "solid geo\n";
        for (std::size_t c = 0; c < corners.size(); c += 3) {
            text += "facet normal 0 0 1\nouter loop\n";
            for (std::size_t k = c; k < c + 3; ++k)
                text += "vertex " + std::to_string(corners[k][0]) + " " + std::to_string(corners[k][1]) + " " +
                        std::to_string(corners[k][2]) + "\n";
            text += "endloop\nendfacet\n";
        }
        return text + "endsolid geo\n";
    };
    const std::string p = dir + "/geo.stl";
    cpc_test::write_text(p, ascii(facets(1000000, 0, 0.05)));
    check_refused_as_float(p, "ASCII STL");
    cpc_test::write_text(p, ascii(facets(1000, 0, 0.05)));  // float's steps a thousandth of its edges
    CHECK(cpc::load_mesh_file(p).report.area == Approx(0.01).epsilon(1e-3));
    // A binary STL holds float itself: its reader moves nothing, and a grid 1e6 out whose
    // points float holds exactly (the ascii check would refuse its 0.25 edges) is read.
    std::string binary(80, ' ');
    const auto far = facets(1000000, 1000000, 0.25);
    const uint32_t count = uint32_t(far.size() / 3);
    binary.append(reinterpret_cast<const char*>(&count), 4);
    for (std::size_t c = 0; c < far.size(); c += 3) {
        float facet[12] = {0, 0, 1};
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) facet[3 + 3 * k + d] = float(far[c + k][d]);
        binary.append(reinterpret_cast<const char*>(facet), sizeof facet);
        binary.append(2, '\0');
    }
    cpc_test::write_text(p, binary);
    const MeshData m = cpc::load_mesh_file(p);
    CHECK(m.report.vertices == 9);
    CHECK(m.report.area == Approx(0.25));
    std::filesystem::remove_all(dir);
}

TEST_CASE("awkward but valid geometry is accepted and counted", "[mesh]") {
    SECTION("thousands of components") {
        std::vector<double> p;
        std::vector<uint32_t> t;
        for (uint32_t i = 0; i < 3000; ++i) {
            const double x = 2.0 * i;
            p.insert(p.end(), {x, 0, 0, x + 1, 0, 0, x, 1, 0});
            t.insert(t.end(), {3 * i, 3 * i + 1, 3 * i + 2});
        }
        const MeshData m = soup(p, t);
        check_invariants(m);
        CHECK(m.report.components == 3000);
        CHECK(m.report.boundary_edges == 9000);
    }
    SECTION("a Moebius strip (non-orientable)") {
        const int n = 24;
        std::vector<double> p;
        std::vector<uint32_t> t;
        for (int i = 0; i < n; ++i) {
            const double u = 2 * M_PI * i / n;
            for (double w : {-0.3, 0.3}) {
                const double r = 1 + w * std::cos(u / 2);
                p.insert(p.end(), {r * std::cos(u), r * std::sin(u), w * std::sin(u / 2)});
            }
        }
        for (int i = 0; i < n; ++i) {
            uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % n), d = c + 1;
            if (i == n - 1) std::swap(c, d);  // the half twist
            t.insert(t.end(), {a, c, b, b, c, d});
        }
        const MeshData m = soup(p, t);
        check_invariants(m);
        CHECK(m.report.components == 1);
        CHECK(m.report.boundary_edges == 2 * n);  // one boundary loop of 2n edges
        CHECK(m.report.nonmanifold_edges == 0);
    }
    SECTION("duplicate vertices and a non-manifold vertex (two fans touching at a point)") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0, 1, 0, 0},
                                {0, 1, 2, 0, 3, 4, 0, 5, 2});  // vertex 5 duplicates vertex 1
        check_invariants(m);
        CHECK(m.report.components == 1);  // joined at vertex 0
        CHECK(m.report.vertices == 6);
        CHECK(m.report.degenerate_triangles == 0);
    }
    SECTION("only degenerate triangles: no area, no multipliers, no NaN") {
        const MeshData m = soup({0, 0, 0, 1, 0, 0, 2, 0, 0}, {0, 1, 2, 0, 0, 1});
        check_invariants(m);
        CHECK(m.report.degenerate_triangles == 2);
        CHECK(m.report.area == 0.0);
    }
}

TEST_CASE("per-corner uvs survive loading, seams included", "[mesh][shared]") {
    const std::string path = cpc_test::shared_mesh("spot.obj");
    if (path.empty()) {
        cpc_test::cannot_run("shared mesh spot.obj not found");
        return;
    }
    const cpc::MeshData m = cpc::load_mesh_file(path);
    REQUIRE(m.corner_uvs.size() == 6 * m.triangles.size() / 3);
    // spot has 3,225 distinct (vertex, uv) corners over 2,930 vertices.
    std::set<std::tuple<uint32_t, double, double>> distinct;
    for (std::size_t c = 0; c < m.triangles.size(); ++c)
        distinct.insert({m.triangles[c], m.corner_uvs[2 * c], m.corner_uvs[2 * c + 1]});
    CHECK(distinct.size() == 3225);
    // Without face corners (a PLY's per-vertex uvs), corners take their vertex's uv.
    const std::string dir = cpc_test::temp_dir("corner-uv");
    // One triangle with per-vertex uvs named u_name, v_name.
    auto uv_triangle = [&](const std::string& u_name, const std::string& v_name) {
        const std::string path = dir + "/" + u_name + ".ply";
        cpc_test::write_text(path, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                   "property float z\nproperty float " + u_name + "\nproperty float " + v_name +
                                   "\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                   "0 0 0 0.1 0.2\n1 0 0 0.3 0.4\n0 1 0 0.5 0.6\n3 0 1 2\n");
        return cpc::load_mesh_file(path);
    };
    const cpc::MeshData p = uv_triangle("s", "t");
    REQUIRE(p.corner_uvs.size() == 6);
    CHECK(p.corner_uvs[2] == Approx(0.3));
    CHECK(p.corner_uvs[5] == Approx(0.6));
    // texture_u, texture_v, which OpenMesh's reader does not know, ascii and binary big endian.
    const cpc::MeshData tex = uv_triangle("texture_u", "texture_v");
    REQUIRE(tex.uvs.size() == 6);
    CHECK(tex.uvs[3] == Approx(0.4));
    CHECK(tex.corner_uvs[4] == Approx(0.5));
    std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nproperty double texture_u\nproperty double texture_v\nelement face 1\n"
                     "property list uchar int vertex_indices\nend_header\n";
    auto put_float = [&](float f) {
        uint32_t u;
        std::memcpy(&u, &f, 4);
        for (int b = 3; b >= 0; --b) be += char((u >> (8 * b)) & 0xff);
    };
    auto put_double = [&](double d) {
        uint64_t u;
        std::memcpy(&u, &d, 8);
        for (int b = 7; b >= 0; --b) be += char((u >> (8 * b)) & 0xff);
    };
    const double xyz[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, st[3][2] = {{0.1, 0.2}, {0.3, 0.4}, {0.5, 0.6}};
    for (int v = 0; v < 3; ++v) {
        for (double c : xyz[v]) put_float(float(c));
        for (double c : st[v]) put_double(c);
    }
    be += char(3);
    for (int i : {0, 1, 2}) be += std::string("\0\0\0", 3) + char(i);
    cpc_test::write_text(dir + "/tex_be.ply", be);
    const cpc::MeshData tex_be = cpc::load_mesh_file(dir + "/tex_be.ply");
    REQUIRE(tex_be.uvs.size() == 6);
    CHECK(tex_be.uvs[2] == 0.3);
    CHECK(tex_be.uvs[5] == 0.6);
    CHECK(tex_be.vertex_count() == 3);
}

TEST_CASE("a built mesh keeps its curves: made beside it as they are made alone", "[mesh]") {
    // Subdivision 3 (642 vertices) makes them inline, 6 (40,962) on a thread of its own.
    for (const unsigned subdivisions : {3u, 6u}) {
        const cpc::MeshData mesh = cpc::make_icosphere(1.0, subdivisions);
        INFO("icosphere " << subdivisions << ", " << mesh.vertex_count() << " vertices");
        CHECK(cpc::curves_made(mesh));
        cpc::MeshData alone = mesh;
        alone.cache = nullptr;  // no cache: each curve made here, now
        CHECK_FALSE(cpc::curves_made(alone));
        const auto kept = cpc::vertex_curve(mesh), made = cpc::vertex_curve(alone);
        REQUIRE(made != kept);
        CHECK(made->vertices == kept->vertices);
        CHECK(made->place == kept->place);
        CHECK(*cpc::triangle_curve(alone) == *cpc::triangle_curve(mesh));
        CHECK(kept->vertices.size() == mesh.vertex_count());
    }
}

TEST_CASE("a built mesh keeps its corners: made beside it as they are made alone", "[mesh]") {
    // Subdivision 3 (642 vertices) makes them inline, 6 (40,962) on a thread of its own.
    for (const unsigned subdivisions : {3u, 6u}) {
        const cpc::MeshData mesh = cpc::make_icosphere(1.0, subdivisions);
        INFO("icosphere " << subdivisions << ", " << mesh.vertex_count() << " vertices");
        REQUIRE(mesh.corner_offsets.size() == mesh.vertex_count() + 1);
        CHECK(mesh.corner_offsets.back() == mesh.triangles.size());  // every corner of every triangle
        CHECK(mesh.corner_angles == cpc::corner_angles(mesh.positions, mesh.corner_offsets, mesh.corner_pairs));
        // A sphere's every fan is closed and turns through less than a full circle.
        const std::size_t corners = mesh.corner_offsets.back();
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
            const float fan = mesh.corner_angles[4 * corners + v];
            REQUIRE(fan > 0.9f * float(2 * M_PI));
            REQUIRE(fan < float(2 * M_PI));
        }
    }
}

TEST_CASE("a large OBJ checked and parsed at once on two threads reads as on one", "[mesh][io]") {
    // Past a mebibyte the check and the parse run side by side where two threads are allowed.
    const std::string dir = cpc_test::temp_dir("loader-threads");
    std::string text;
    const int side = 200;  // 40,000 vertices: the corners made on their own thread too
    for (int j = 0; j < side; ++j)
        for (int i = 0; i < side; ++i)
            text += "v " + std::to_string(i * 0.01) + " " + std::to_string(j * 0.01) + " " +
                    std::to_string(0.05 * std::sin(0.1 * i) * std::cos(0.13 * j)) + "\n";
    for (int j = 0; j + 1 < side; ++j)
        for (int i = 0; i + 1 < side; ++i) {
            const int a = j * side + i + 1, b = a + 1, c = a + side, d = c + 1;
            text += "f " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(d) + " " +
                    std::to_string(c) + "\n";
        }
    REQUIRE(text.size() > (std::size_t(1) << 20));
    SECTION("a valid file: the same mesh on any thread count") {
        const std::string p = dir + "/grid.obj";
        cpc_test::write_text(p, text);
        const MeshData one = cpc::load_mesh_file(p, 1);
        CHECK(one.report.vertices == std::size_t(side) * side);
        CHECK(one.report.triangles == 2 * std::size_t(side - 1) * (side - 1));
        for (const int threads : {2, 0}) {
            INFO(threads << " threads");
            const MeshData many = cpc::load_mesh_file(p, threads);
            CHECK(many.positions == one.positions);
            CHECK(many.triangles == one.triangles);
            CHECK(many.corner_angles == one.corner_angles);
        }
    }
    SECTION("a file the check refuses at its last line fails alike, the parse's work dropped") {
        const std::string p = dir + "/bad.obj";
        cpc_test::write_text(p, text + "f 1 2 " + std::to_string(side * side + 1) + "\n");
        std::string messages[2];
        for (const int threads : {1, 2}) {
            try {
                cpc::load_mesh_file(p, threads);
                FAIL("read a face naming a vertex the file does not define");
            } catch (const cpc::Error& e) {
                CHECK(e.code() == CPC_ERROR_FILE_FORMAT);
                messages[threads - 1] = e.what();
            }
        }
        CHECK_THAT(messages[0], Catch::Contains(p));
        CHECK(messages[1] == messages[0]);
    }
    SECTION("a file with a lone carriage return goes to the other reader on any thread count") {
        const std::string p = dir + "/cr.obj";
        cpc_test::write_text(p, "v 0 0 0\rv 1 0 0\n" + text);
        const MeshData one = cpc::load_mesh_file(p, 1), two = cpc::load_mesh_file(p, 2);
        CHECK(one.report.vertices >= std::size_t(side) * side);
        CHECK(two.positions == one.positions);
        CHECK(two.triangles == one.triangles);
    }
}
