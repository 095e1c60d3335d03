// SPDX-License-Identifier: Apache-2.0
// OpenMesh's readers (OFF, STL) and tinyobjloader's faces (OBJ) feed a minimal
// importer that collects the raw polygon soup.  A half-edge mesh would refuse
// non-manifold faces ("complex edge") and change what the user gave us; the
// soup keeps every face and vertex.
#include "mesh/loader.hpp"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <tiny_obj_loader.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cfloat>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include "mesh/file_checks.hpp"
#include "mesh/ply_reader.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

namespace OMIO = OpenMesh::IO;
using OpenMesh::EdgeHandle;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;
using OpenMesh::Vec2f;
using OpenMesh::Vec3d;
using OpenMesh::Vec3f;
using OpenMesh::Vec3uc;
using OpenMesh::Vec4f;
using OpenMesh::Vec4uc;
using Status = OpenMesh::Attributes::StatusInfo;

class SoupImporter : public OMIO::BaseImporter {
public:
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
    std::vector<double> uvs;    // per vertex, as given or from face corners
    std::vector<uint8_t> has_uv;
    std::vector<double> triangle_uvs;     // per triangle corner, where the file gives face corner uvs
    std::vector<uint8_t> triangle_has_uv;
    std::size_t faces = 0;
    std::size_t bad_faces = 0;  // fewer than three corners

    VertexHandle add_vertex(const Vec3f& p) override { return push(p[0], p[1], p[2]); }
    VertexHandle add_vertex(const Vec3d& p) override { return push(p[0], p[1], p[2]); }
    VertexHandle add_vertex() override { return push(0, 0, 0); }
    void set_point(VertexHandle v, const Vec3f& p) override {
        if (!valid(v)) return;
        for (int k = 0; k < 3; ++k) positions[3 * v.idx() + k] = p[k];
    }
    FaceHandle add_face(const VHandles& corners) override {
        if (corners.size() < 3) {
            ++bad_faces;
            return FaceHandle();
        }
        for (const VertexHandle& v : corners)
            if (!valid(v)) {
                ++bad_faces;
                return FaceHandle();
            }
        for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
            triangles.insert(triangles.end(), {uint32_t(corners[0].idx()), uint32_t(corners[i].idx()),
                                               uint32_t(corners[i + 1].idx())});
            triangle_uvs.insert(triangle_uvs.end(), 6, 0.0);
            triangle_has_uv.push_back(0);
        }
        return FaceHandle(int(faces++));
    }
    void set_texcoord(VertexHandle v, const Vec2f& t) override { set_uv(v, t[0], t[1], true); }
    void set_texcoord(VertexHandle v, const Vec3f& t) override { set_uv(v, t[0], t[1], true); }
    void add_face_texcoords(FaceHandle, VertexHandle first, const std::vector<Vec2f>& t) override {
        corner_uvs(first, t);
    }
    void add_face_texcoords(FaceHandle, VertexHandle first, const std::vector<Vec3f>& t) override {
        corner_uvs(first, t);
    }

    // Everything below carries data libcpc does not use.
    HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
    FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
    void set_face_texindex(FaceHandle, int) override {}
    void set_halfedge(VertexHandle, HalfedgeHandle) override {}
    void set_normal(VertexHandle, const Vec3f&) override {}
    void set_normal(VertexHandle, const Vec3d&) override {}
    void set_color(VertexHandle, const Vec3uc&) override {}
    void set_color(VertexHandle, const Vec4uc&) override {}
    void set_color(VertexHandle, const Vec3f&) override {}
    void set_color(VertexHandle, const Vec4f&) override {}
    void set_status(VertexHandle, const Status&) override {}
    void set_next(HalfedgeHandle, HalfedgeHandle) override {}
    void set_face(HalfedgeHandle, FaceHandle) override {}
    void request_face_texcoords2D() override {}
    void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
    void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
    void set_status(HalfedgeHandle, const Status&) override {}
    void set_color(EdgeHandle, const Vec3uc&) override {}
    void set_color(EdgeHandle, const Vec4uc&) override {}
    void set_color(EdgeHandle, const Vec3f&) override {}
    void set_color(EdgeHandle, const Vec4f&) override {}
    void set_status(EdgeHandle, const Status&) override {}
    void set_normal(FaceHandle, const Vec3f&) override {}
    void set_normal(FaceHandle, const Vec3d&) override {}
    void set_color(FaceHandle, const Vec3uc&) override {}
    void set_color(FaceHandle, const Vec4uc&) override {}
    void set_color(FaceHandle, const Vec3f&) override {}
    void set_color(FaceHandle, const Vec4f&) override {}
    void set_status(FaceHandle, const Status&) override {}
    void add_texture_information(int, std::string) override {}
    bool is_triangle_mesh() const override { return false; }
    size_t n_vertices() const override { return positions.size() / 3; }
    size_t n_faces() const override { return faces; }
    size_t n_edges() const override { return 0; }

private:
    bool valid(VertexHandle v) const { return v.is_valid() && std::size_t(v.idx()) < n_vertices(); }
    VertexHandle push(double x, double y, double z) {
        positions.insert(positions.end(), {x, y, z});
        uvs.insert(uvs.end(), {0.0, 0.0});
        has_uv.push_back(0);
        return VertexHandle(int(n_vertices() - 1));
    }
    void set_uv(VertexHandle v, double u, double w, bool overwrite) {
        if (!valid(v) || (!overwrite && has_uv[v.idx()])) return;
        uvs[2 * v.idx()] = u;
        uvs[2 * v.idx() + 1] = w;
        has_uv[v.idx()] = 1;
    }
    // OpenMesh passes a face's corner uvs starting at its first vertex; the
    // face's corners are the last triangles pushed.  Each triangle keeps its
    // corners' uvs (seams intact); the per-vertex uv is the first one seen.
    template <class V>
    void corner_uvs(VertexHandle first, const std::vector<V>& t) {
        if (t.empty() || triangles.size() < 3) return;
        const std::size_t corners = t.size();
        const std::size_t tris = corners >= 3 ? corners - 2 : 0;
        if (tris == 0 || triangles.size() < 3 * tris) return;
        const std::size_t base = triangles.size() - 3 * tris;
        if (first.is_valid() && triangles[base] != uint32_t(first.idx())) return;
        std::vector<uint32_t> ring = {triangles[base]};
        for (std::size_t i = 0; i < tris; ++i) ring.push_back(triangles[base + 3 * i + 1]);
        ring.push_back(triangles[base + 3 * (tris - 1) + 2]);
        for (std::size_t i = 0; i < corners && i < ring.size(); ++i)
            set_uv(VertexHandle(int(ring[i])), t[i][0], t[i][1], false);
        if (corners != tris + 2) return;
        for (std::size_t i = 0; i < tris; ++i) {
            const std::size_t fan[3] = {0, i + 1, i + 2};  // add_face's fan triangulation
            double* uv = &triangle_uvs[2 * base + 6 * i];
            for (int k = 0; k < 3; ++k) {
                uv[2 * k] = t[fan[k]][0];
                uv[2 * k + 1] = t[fan[k]][1];
            }
            triangle_has_uv[base / 3 + i] = 1;
        }
    }

public:
    // Per-corner uvs of every triangle: the face's own where given, else its vertices'.
    std::vector<double> corner_uv_table() const {
        std::vector<double> out(triangle_uvs);
        for (std::size_t i = 0; i < triangle_has_uv.size(); ++i) {
            if (triangle_has_uv[i]) continue;
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = triangles[3 * i + k];
                out[6 * i + 2 * k] = uvs[2 * v];
                out[6 * i + 2 * k + 1] = uvs[2 * v + 1];
            }
        }
        return out;
    }
};

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

std::mutex& openmesh_mutex() {
    static std::mutex m;  // OpenMesh's IOManager is a process-wide singleton
    return m;
}

// The file OpenMesh reads: the input itself, or a copy without what its readers misread,
// removed when done: a UTF-8 byte order mark (taken as part of the first keyword) and, in OFF,
// comment lines (its reader takes them for the counts and vertices, and then reads counts it
// never set: uninitialised memory, at times billions of faces).
class OpenMeshInput {
public:
    OpenMeshInput(const std::string& path, const std::string& ext, bool drop_comments) : path_(path) {
        std::ifstream in(path, std::ios::binary);
        char head[3] = {};
        const bool bom = in.read(head, 3) && std::string(head, 3) == "\xEF\xBB\xBF";
        if (!bom && !drop_comments) return;
        in.clear();
        in.seekg(bom ? 3 : 0);
        std::string name = (std::filesystem::temp_directory_path() / ("cpc-mesh-XXXXXX" + ext)).string();
        const int fd = mkstemps(name.data(), int(ext.size()));
        if (fd < 0) fail(CPC_ERROR_FILE_READ, "cannot make a temporary copy of " + path + " for its reader");
        close(fd);
        copy_ = path_ = name;
        std::ofstream out(name, std::ios::binary | std::ios::trunc);
        std::string line;
        while (std::getline(in, line)) {
            const std::size_t first = line.find_first_not_of(" \t\r");
            if (!drop_comments || first == std::string::npos || line[first] != '#') out << line << '\n';
        }
        if (!out.flush()) {
            std::remove(copy_.c_str());
            fail(CPC_ERROR_FILE_READ, "cannot make a temporary copy of " + path + " for its reader");
        }
    }
    ~OpenMeshInput() {
        if (!copy_.empty()) std::remove(copy_.c_str());
    }
    OpenMeshInput(const OpenMeshInput&) = delete;
    OpenMeshInput& operator=(const OpenMeshInput&) = delete;
    const std::string& path() const { return path_; }

private:
    std::string path_, copy_;
};

// The mesh of a soup a reader filled, or the reason there is none.
MeshData mesh_from_soup(SoupImporter& soup, const std::string& path, uint64_t facets) {
    if (soup.bad_faces > 0)
        fail(CPC_ERROR_FILE_FORMAT, std::to_string(soup.bad_faces) +
                                        " faces have fewer than three corners or name vertices the file does not "
                                        "define (a malformed vertex line?): " + path);
    if (soup.n_vertices() == 0)
        fail(CPC_ERROR_FILE_FORMAT, "no vertices could be read (malformed, or not a mesh): " + path);
    // OpenMesh merges an STL's equal corners and drops the facets left with fewer than three.
    if (soup.triangles.empty() && facets > 0)
        fail(CPC_ERROR_EMPTY_MESH, "all " + std::to_string(facets) + " STL facets have coinciding corners "
                                   "(zero extent, or only degenerate facets): " + path);
    if (soup.triangles.empty()) fail(CPC_ERROR_EMPTY_MESH, "mesh file has no faces: " + path);
    const bool any_uv = std::find(soup.has_uv.begin(), soup.has_uv.end(), 1) != soup.has_uv.end();
    std::vector<double> corner_uvs = any_uv ? soup.corner_uv_table() : std::vector<double>();
    return build_mesh_data(std::move(soup.positions), std::move(soup.triangles),
                           any_uv ? std::move(soup.uvs) : std::vector<double>(), std::move(corner_uvs));
}

// OpenMesh reads OFF, OBJ and ASCII STL numbers as float, whose steps are 2^-24 of a point's
// distance from the origin: a scan far out (0.06 units at 1e6) would be read with its points moved
// by more than a hundredth of its edges, up to merging them.  Such a file is refused by name.
void check_float_reading(const MeshData& mesh, const char* format, const std::string& path) {
    const MeshReport& r = mesh.report;
    const double far = r.farthest_coordinate();
    const double moved = far * std::ldexp(1.0, -24);
    if (!(r.bbox_diagonal > 0) || !(moved > 1e-2 * r.mean_edge_length)) return;  // zero extent: the caller's
    char numbers[160];
    std::snprintf(numbers, sizeof numbers, "points %.3g from the origin move by up to %.3g, against edges of %.3g",
                  far, moved, r.mean_edge_length);
    fail(CPC_ERROR_FILE_FORMAT, std::string(format) + " is read in single precision, and its " + numbers +
                                    ": move the mesh near the origin, or write it as PLY: " + path);
}

// OFF, STL (and the OBJ files tinyobjloader would read otherwise) through OpenMesh's readers,
// after the checks that keep them reading right (an OBJ's are its caller's).
MeshData read_through_openmesh(const std::string& path, const std::string& ext, std::uintmax_t bytes) {
    const bool off_comments = ext == ".off" && check_off_file(path, bytes);
    const StlLayout stl = ext == ".stl" || ext == ".stla" || ext == ".stlb" ? check_stl_file(path, bytes) : StlLayout();
    SoupImporter soup;
    {
        const OpenMeshInput input(path, ext, off_comments);
        std::lock_guard<std::mutex> lock(openmesh_mutex());
        // The library never prints: silence OpenMesh's own streams.
        omerr().disable();
        omout().disable();
        omlog().disable();
        OMIO::Options options = OMIO::Options::VertexTexCoord | OMIO::Options::FaceTexCoord;
        if (!OMIO::IOManager().read(input.path(), soup, options))
            fail(CPC_ERROR_FILE_FORMAT, "malformed or unreadable mesh file: " + path);
    }
    MeshData mesh = mesh_from_soup(soup, path, stl.facets);
    // (a binary STL holds float itself: its reader moves no point)
    if (ext == ".off" || ext == ".obj" || stl.ascii)
        check_float_reading(mesh, ext == ".off" ? "OFF" : ext == ".obj" ? "this OBJ" : "ASCII STL", path);
    return mesh;
}

// OBJ through tinyobjloader (OpenMesh's reader took about three times as long on the bunny), after
// check_obj_file has checked every line, so both read the same numbers.  Its faces go to
// the soup as OpenMesh's OBJ reader gave them, so the mesh is the same but for points kept in
// double precision (OpenMesh's are float): a corner's repeats of an earlier corner of its face
// dropped (fewer than three left: no face), each vertex's uv the last one a face gave it, the
// face's corner uvs.
// What tinyobjloader read of an OBJ file; `read` false when it failed.
struct ObjParse {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    bool read = false;
};

ObjParse parse_obj(const std::string& path) {
    ObjParse parse;
    std::ifstream in(path, std::ios::binary);
    char head[3] = {};
    if (!(in.read(head, 3) && std::string(head, 3) == "\xEF\xBB\xBF")) {  // a UTF-8 byte order mark is skipped
        in.clear();
        in.seekg(0);
    }
    std::vector<tinyobj::material_t> materials;
    std::string warnings, errors;
    parse.read = in && tinyobj::LoadObj(&parse.attrib, &parse.shapes, &materials, &warnings, &errors, &in, nullptr,
                                        false, false);
    return parse;
}

// Files from this size are parsed on a second thread while this one checks them: the two
// passes take about as long, and the check's verdict only decides whether the parse is used.
constexpr std::uintmax_t kConcurrentParseBytes = std::uintmax_t(1) << 20;

// The file checked (check_obj_file) and parsed by tinyobjloader, both passes at once on two
// threads where `threads` allows and the file is large: the parse is used only once the check
// has passed, so a file the check refuses fails as it did with the passes in turn.
std::optional<ObjParse> checked_obj_parse(const std::string& path, std::uintmax_t bytes, int threads) {
    std::future<ObjParse> parsing;
    if (threads >= 2 && bytes >= kConcurrentParseBytes) {
        try {
            parsing = std::async(std::launch::async, parse_obj, path);
        } catch (const std::system_error&) {  // no thread to be had: parsed after the check
        }
    }
    // tinyobjloader counts a face's corners in a byte, and ends a line at a lone carriage return
    // and a number at a NUL byte (where the checks and OpenMesh read on): such files go to
    // OpenMesh's reader.
    const ObjLayout layout = check_obj_file(path);  // a refusal waits for the parse (the future's end)
    if (layout.most_corners > 255 || layout.inner_carriage_return || layout.nul_byte) return std::nullopt;
    return parsing.valid() ? parsing.get() : parse_obj(path);
}

MeshData read_obj_file(const std::string& path, std::uintmax_t bytes, int threads) {
    std::optional<ObjParse> parse = checked_obj_parse(path, bytes, threads);
    if (!parse) return read_through_openmesh(path, ".obj", bytes);
    if (!parse->read) fail(CPC_ERROR_FILE_FORMAT, "malformed or unreadable mesh file: " + path);
    const tinyobj::attrib_t& attrib = parse->attrib;
    const std::vector<tinyobj::shape_t>& shapes = parse->shapes;
    SoupImporter soup;
    const std::vector<tinyobj::real_t>& v = attrib.vertices;
    // Points keep tinyobjloader's double precision: rounded to float, a scan 1e6 units from the
    // origin (georeferenced) had its vertices 0.06 apart merged onto a 0.0625 grid.
    for (std::size_t i = 0; i + 2 < v.size(); i += 3) soup.add_vertex(Vec3d(v[i], v[i + 1], v[i + 2]));
    OMIO::BaseImporter::VHandles corners, face;
    std::vector<Vec2f> uvs;
    for (const tinyobj::shape_t& shape : shapes) {
        std::size_t at = 0;
        for (const auto count : shape.mesh.num_face_vertices) {
            corners.clear();
            uvs.clear();
            for (std::size_t k = at; k < at + count; ++k) {
                const tinyobj::index_t& c = shape.mesh.indices[k];
                corners.push_back(VertexHandle(c.vertex_index));
                // A corner naming a uv line the file lacks keeps no uv, as in OpenMesh's reader.
                if (c.texcoord_index < 0) continue;
                const std::size_t t = 2 * std::size_t(c.texcoord_index);
                if (t + 1 >= attrib.texcoords.size()) continue;
                uvs.emplace_back(float(attrib.texcoords[t]), float(attrib.texcoords[t + 1]));
                soup.set_texcoord(corners.back(), uvs.back());
            }
            at += count;
            face.clear();
            for (const VertexHandle& c : corners)
                if (std::find(face.begin(), face.end(), c) == face.end()) face.push_back(c);
            const FaceHandle added = face.size() > 2 ? soup.add_face(face) : FaceHandle();
            if (added.is_valid()) soup.add_face_texcoords(added, corners[0], uvs);
        }
    }
    return mesh_from_soup(soup, path, 0);
}

MeshData read_ply_file(const std::string& path, std::uintmax_t bytes) {
    PlySoup soup = read_ply(path, bytes);
    if (soup.positions.empty()) fail(CPC_ERROR_EMPTY_MESH, "mesh file has no vertices: " + path);
    if (soup.triangles.empty()) fail(CPC_ERROR_EMPTY_MESH, "mesh file has no faces: " + path);
    MeshData mesh = build_mesh_data(std::move(soup.positions), std::move(soup.triangles), std::move(soup.uvs),
                                    std::move(soup.corner_uvs));
    mesh.vertex_properties = std::move(soup.vertex_properties);
    return mesh;
}

}  // namespace

MeshData load_mesh_file(const std::string& path, int threads) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) fail(CPC_ERROR_FILE_NOT_FOUND, "empty mesh path");
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) fail(CPC_ERROR_FILE_NOT_FOUND, "mesh file not found: " + path);
    if (fs::is_directory(status)) fail(CPC_ERROR_FILE_READ, "mesh path is a directory: " + path);
    // Opening a FIFO blocks until a writer comes, and a device or socket has no size to check
    // declared counts against: only regular files (or links to them) are read.
    if (!fs::is_regular_file(status))
        fail(CPC_ERROR_FILE_READ, "mesh path is not a regular file (a FIFO, device or socket): " + path);
    {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) fail(CPC_ERROR_FILE_READ, "cannot open mesh file for reading: " + path);
    }
    const std::string ext = lower_extension(path);
    static const char* known[] = {".obj", ".ply", ".off", ".stl", ".stla", ".stlb", ".om"};
    if (std::find(std::begin(known), std::end(known), ext) == std::end(known))
        fail(CPC_ERROR_FILE_FORMAT, "unsupported mesh format '" + ext + "' (use OBJ, PLY, OFF or STL): " + path);

    const std::uintmax_t bytes = fs::file_size(path, ec);
    if (ec) fail(CPC_ERROR_FILE_READ, "cannot read the size of " + path);
    if (bytes == 0) fail(CPC_ERROR_FILE_FORMAT, "mesh file is empty: " + path);
    MeshData mesh = ext == ".ply"   ? read_ply_file(path, bytes)
                    : ext == ".obj" ? read_obj_file(path, bytes, resolve_threads(threads))
                                    : read_through_openmesh(path, ext, bytes);
    // Scales resolve against the extent and edge lengths are single precision: a mesh of one
    // point, or one wider than float's range, would give zero or infinite scales without a word.
    const MeshReport& r = mesh.report;
    if (!(r.bbox_diagonal > 0))
        fail(CPC_ERROR_EMPTY_MESH, "mesh has zero extent: every vertex of its faces is at the same point: " + path);
    if (r.bbox_diagonal > double(FLT_MAX))
        fail(CPC_ERROR_FILE_FORMAT, "mesh extent (bounding-box diagonal " + std::to_string(r.bbox_diagonal) +
                                        ") is beyond single precision's range: " + path);
    return mesh;
}

}  // namespace cpc
