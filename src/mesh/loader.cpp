// OpenMesh's readers feed a minimal importer that collects the raw polygon
// soup.  A half-edge mesh would refuse non-manifold faces ("complex edge")
// and change what the user gave us; the soup keeps every face and vertex.
#include "mesh/loader.hpp"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include "util/error.hpp"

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

// OpenMesh's readers trust their headers: a malformed PLY header makes its
// parser loop forever, and huge declared counts make it allocate for them.
// These checks refuse such files before OpenMesh sees them.
void check_declared_count(unsigned long long count, std::uintmax_t bytes, unsigned long long min_bytes,
                          const std::string& what, const std::string& path) {
    if (count > bytes / min_bytes)
        fail(CPC_ERROR_FILE_FORMAT, "header declares " + std::to_string(count) + " " + what + " but the file holds " +
                                        std::to_string(bytes) + " bytes: " + path);
}

bool identifier(const std::string& name) {
    return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char ch) {
        return std::isalnum(ch) || ch == '_' || ch == '-' || ch == '.';
    });
}

// A header line as a message may quote it: printable ASCII, at most 60 characters.
std::string printable(const std::string& line) {
    std::string out;
    for (unsigned char ch : line.substr(0, 60)) out += (ch >= 32 && ch < 127) ? char(ch) : '?';
    return out;
}

void check_ply_header(const std::string& path, std::uintmax_t bytes) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    if (!std::getline(in, line) || line.rfind("ply", 0) != 0 || line.find_first_not_of(" \r", 3) != std::string::npos)
        fail(CPC_ERROR_FILE_FORMAT, "not a PLY file (no 'ply' magic line): " + path);
    bool binary = false, format_seen = false, in_element = false;
    std::size_t header_bytes = line.size() + 1;
    for (int lines = 0;; ++lines) {
        if (!std::getline(in, line) || lines > 100000 || header_bytes > (1u << 24))
            fail(CPC_ERROR_FILE_FORMAT, "PLY header has no end_header line: " + path);
        header_bytes += line.size() + 1;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        if (keyword == "end_header") break;
        if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
        if (keyword == "format") {
            std::string format, version, extra;
            words >> format >> version;
            if ((format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") ||
                version != "1.0" || (words >> extra))
                fail(CPC_ERROR_FILE_FORMAT, "PLY format line '" + printable(line) + "' is not understood: " + path);
            if (format_seen || in_element) fail(CPC_ERROR_FILE_FORMAT, "misplaced PLY format line: " + path);
            binary = format != "ascii";
            format_seen = true;
        } else if (keyword == "element") {
            std::string name, extra;
            long long count = -1;
            if (!format_seen || !(words >> name >> count) || count < 0 || !identifier(name) || (words >> extra))
                fail(CPC_ERROR_FILE_FORMAT, "malformed PLY element line '" + printable(line) + "': " + path);
            check_declared_count((unsigned long long)count, bytes, binary ? 1 : 2, name + " elements", path);
            in_element = true;
        } else if (keyword == "property") {
            static const std::set<std::string> types = {"char",  "uchar", "short",  "ushort", "int",    "uint",
                                                        "float", "double", "int8",  "uint8",  "int16",  "uint16",
                                                        "int32", "uint32", "float32", "float64"};
            std::string type, a, b, c, extra;
            const bool ok = (words >> type >> a) &&
                            (type == "list" ? (words >> b >> c) && types.count(a) && types.count(b) && identifier(c)
                                            : types.count(type) > 0 && identifier(a)) &&
                            !(words >> extra);
            if (!ok || !in_element)
                fail(CPC_ERROR_FILE_FORMAT, "malformed PLY property line '" + printable(line) + "': " + path);
        } else {
            fail(CPC_ERROR_FILE_FORMAT, "unknown PLY header keyword '" + printable(keyword) + "': " + path);
        }
    }
    if (!format_seen) fail(CPC_ERROR_FILE_FORMAT, "PLY header has no format line: " + path);
}

void check_off_header(const std::string& path, std::uintmax_t bytes) {
    std::ifstream in(path, std::ios::binary);
    // The magic alone on the first line, the three counts alone on the next one that is not a
    // comment: as OpenMesh reads them, so both see the same header.
    std::string magic, line;
    std::getline(in, magic);
    while (!magic.empty() && (magic.back() == '\r' || magic.back() == ' ' || magic.back() == '\t')) magic.pop_back();
    auto variant = [](std::string m) {  // [ST][C][N][4][n]OFF
        for (const char* prefix : {"ST", "C", "N", "4", "n"})
            if (m.rfind(prefix, 0) == 0) m = m.substr(std::strlen(prefix));
        return m == "OFF";
    };
    if (!variant(magic))
        fail(CPC_ERROR_FILE_FORMAT, "not an OFF file (first line '" + printable(magic) + "'): " + path);
    long long counts[3] = {-1, -1, -1};
    while (std::getline(in, line)) {
        const std::size_t i = line.find_first_not_of(" \t\r");
        if (i == std::string::npos || line[i] == '#') continue;
        std::istringstream words(line);
        std::string extra;
        if (!(words >> counts[0] >> counts[1] >> counts[2]) || (words >> extra) || counts[0] < 0 || counts[1] < 0 ||
            counts[2] < 0)
            fail(CPC_ERROR_FILE_FORMAT, "OFF counts line '" + printable(line) + "' is not three counts: " + path);
        break;
    }
    if (counts[0] < 0) fail(CPC_ERROR_FILE_FORMAT, "OFF file has no counts line: " + path);
    // (Binary OFF, "OFF BINARY", is refused above: its counts line is not numbers.)
    check_declared_count((unsigned long long)counts[0], bytes, 6, "vertices", path);
    check_declared_count((unsigned long long)counts[1], bytes, 2, "faces", path);
    if (magic != "OFF") return;
    // Plain ascii OFF: OpenMesh reads tokens, each face's corner count and then that many
    // indices, trusting both; a bad count makes it read (and allocate) without end.  Lines
    // holding exactly what it will read keep its reading and this check in step.
    long long vertices = 0, faces = 0;
    while (faces < counts[1] && std::getline(in, line)) {
        const std::size_t i = line.find_first_not_of(" \t\r");
        if (i == std::string::npos || line[i] == '#') continue;
        std::istringstream words(line);
        auto whole = [&](auto parse) {  // the next token parses whole, nothing glued to it
            std::string token;
            if (!(words >> token)) return false;
            std::size_t used = 0;
            try {
                parse(token, used);
            } catch (...) {
                return false;
            }
            return used == token.size();
        };
        if (vertices < counts[0]) {
            for (int k = 0; k < 3; ++k)
                if (!whole([](const std::string& t, std::size_t& used) { std::stod(t, &used); }))
                    fail(CPC_ERROR_FILE_FORMAT, "OFF vertex " + std::to_string(vertices) + " is not three numbers: " + path);
            std::string extra;
            if (words >> extra)
                fail(CPC_ERROR_FILE_FORMAT, "OFF vertex " + std::to_string(vertices) + " has extra values: " + path);
            ++vertices;
            continue;
        }
        auto integer = [&](long long& value) {
            return whole([&](const std::string& t, std::size_t& used) { value = std::stoll(t, &used); });
        };
        long long n = -1;
        if (!integer(n) || n < 3 || n > counts[0])
            fail(CPC_ERROR_FILE_FORMAT, "OFF face " + std::to_string(faces) + " has a bad corner count: " + path);
        for (long long k = 0; k < n; ++k) {
            long long index = -1;
            if (!integer(index) || index < 0 || index >= counts[0])
                fail(CPC_ERROR_FILE_FORMAT, "OFF face " + std::to_string(faces) + " names a vertex that does not exist: " +
                                                path);
        }
        std::string extra;
        if (words >> extra)
            fail(CPC_ERROR_FILE_FORMAT, "OFF face " + std::to_string(faces) + " has extra values (face colours are "
                                                                               "not supported): " + path);
        ++faces;
    }
}

// OpenMesh's OBJ reader asserts (aborting the process) on a face line without
// usable vertex references, and indexes its vertex list with what the file
// says: every face reference must name a vertex read before it.
void check_obj_faces(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    long long vertices = 0, number = 0;
    while (std::getline(in, line)) {
        ++number;
        // Keywords as OpenMesh reads them: the first whitespace-separated token of the line.
        std::istringstream words(line);
        std::string keyword, ref;
        if (!(words >> keyword)) continue;
        if (keyword == "v") {
            ++vertices;
            continue;
        }
        if (keyword != "f") continue;
        int corners = 0;
        while (words >> ref) {
            std::size_t used = 0;
            long long index = 0;
            try {
                index = std::stoll(ref, &used);
            } catch (...) {
                used = 0;
            }
            if (used == 0 || (used < ref.size() && ref[used] != '/'))
                fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(number) + ": malformed face reference '" + ref +
                                                "': " + path);
            if (index == 0 || index > vertices || index < -vertices)
                fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(number) + ": face names vertex " +
                                                std::to_string(index) + " but " + std::to_string(vertices) +
                                                " vertices precede it: " + path);
            ++corners;
        }
        if (corners < 3)
            fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(number) + ": a face needs three corners: " + path);
    }
}

std::mutex& openmesh_mutex() {
    static std::mutex m;  // OpenMesh's IOManager is a process-wide singleton
    return m;
}

}  // namespace

MeshData load_mesh_file(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) fail(CPC_ERROR_FILE_NOT_FOUND, "empty mesh path");
    if (!fs::exists(path, ec)) fail(CPC_ERROR_FILE_NOT_FOUND, "mesh file not found: " + path);
    if (fs::is_directory(path, ec)) fail(CPC_ERROR_FILE_READ, "mesh path is a directory: " + path);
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
    if (ext == ".ply") check_ply_header(path, bytes);
    if (ext == ".off") check_off_header(path, bytes);
    if (ext == ".obj") check_obj_faces(path);

    SoupImporter soup;
    {
        std::lock_guard<std::mutex> lock(openmesh_mutex());
        // The library never prints: silence OpenMesh's own streams.
        omerr().disable();
        omout().disable();
        omlog().disable();
        OMIO::Options options = OMIO::Options::VertexTexCoord | OMIO::Options::FaceTexCoord;
        if (!OMIO::IOManager().read(path, soup, options))
            fail(CPC_ERROR_FILE_FORMAT, "malformed or unreadable mesh file: " + path);
    }
    if (soup.bad_faces > 0)
        fail(CPC_ERROR_FILE_FORMAT, std::to_string(soup.bad_faces) +
                                        " faces have fewer than three corners or name vertices the file does not "
                                        "define (a malformed vertex line?): " + path);
    if (soup.n_vertices() == 0)
        fail(CPC_ERROR_FILE_FORMAT, "no vertices could be read (malformed, or not a mesh): " + path);
    if (soup.triangles.empty()) fail(CPC_ERROR_EMPTY_MESH, "mesh file has no faces: " + path);
    const bool any_uv = std::find(soup.has_uv.begin(), soup.has_uv.end(), 1) != soup.has_uv.end();
    std::vector<double> corner_uvs = any_uv ? soup.corner_uv_table() : std::vector<double>();
    return build_mesh_data(std::move(soup.positions), std::move(soup.triangles),
                           any_uv ? std::move(soup.uvs) : std::vector<double>(), std::move(corner_uvs));
}

}  // namespace cpc
