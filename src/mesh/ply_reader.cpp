// SPDX-License-Identifier: Apache-2.0
#include "mesh/ply_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "mesh/file_checks.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

bool identifier(const std::string& name) {
    return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char ch) {
        return std::isalnum(ch) || ch == '_' || ch == '-' || ch == '.';
    });
}

struct PlyType {
    int size = 0;
    bool is_float = false, is_signed = false;
};

bool ply_type(const std::string& name, PlyType& t) {
    static const struct { const char* name; PlyType type; } types[] = {
        {"char", {1, false, true}},    {"int8", {1, false, true}},    {"uchar", {1, false, false}},
        {"uint8", {1, false, false}},  {"short", {2, false, true}},   {"int16", {2, false, true}},
        {"ushort", {2, false, false}}, {"uint16", {2, false, false}}, {"int", {4, false, true}},
        {"int32", {4, false, true}},   {"uint", {4, false, false}},   {"uint32", {4, false, false}},
        {"float", {4, true, true}},    {"float32", {4, true, true}},  {"double", {8, true, true}},
        {"float64", {8, true, true}}};
    for (const auto& entry : types)
        if (name == entry.name) {
            t = entry.type;
            return true;
        }
    return false;
}

struct PlyProperty {
    std::string name;
    bool list = false;
    PlyType count, item;  // count: lists only
};

struct PlyElement {
    std::string name;
    unsigned long long count = 0;
    std::vector<PlyProperty> properties;
    int find(const std::string& property, bool list) const {
        for (std::size_t k = 0; k < properties.size(); ++k)
            if (properties[k].name == property && properties[k].list == list) return int(k);
        return -1;
    }
};

struct PlyLayout {
    bool binary = false, big_endian = false;
    std::uintmax_t header_bytes = 0;
    std::vector<PlyElement> elements;
};

void read_header_line(const std::string& line, PlyLayout& layout, bool& format_seen, std::uintmax_t bytes,
                      const std::string& path) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "comment" || keyword.empty()) return;
    if (keyword == "obj_info") {
        // Other readers (OpenMesh's among them) read an obj_info line word by word, each word as a
        // keyword: a header word there is taken as an entry ("end_header" swallowed as a property's
        // name left OpenMesh reading the body as keywords without end).  Refused, so no reader differs.
        std::string word;
        while (words >> word)
            if (word == "comment" || word == "element" || word == "property" || word == "end_header")
                fail(CPC_ERROR_FILE_FORMAT,
                     "PLY obj_info line '" + printable(line) + "' holds the header keyword '" + word + "': " + path);
        return;
    }
    if (keyword == "format") {
        std::string format, version, extra;
        words >> format >> version;
        if ((format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") ||
            version != "1.0" || (words >> extra))
            fail(CPC_ERROR_FILE_FORMAT, "PLY format line '" + printable(line) + "' is not understood: " + path);
        if (format_seen || !layout.elements.empty()) fail(CPC_ERROR_FILE_FORMAT, "misplaced PLY format line: " + path);
        layout.binary = format != "ascii";
        layout.big_endian = format == "binary_big_endian";
        format_seen = true;
    } else if (keyword == "element") {
        std::string name, extra;
        long long count = -1;
        if (!format_seen || !(words >> name >> count) || count < 0 || !identifier(name) || (words >> extra))
            fail(CPC_ERROR_FILE_FORMAT, "malformed PLY element line '" + printable(line) + "': " + path);
        check_declared_count((unsigned long long)count, bytes, layout.binary ? 1 : 2, name + " elements", path);
        layout.elements.push_back({name, (unsigned long long)count, {}});
    } else if (keyword == "property") {
        std::string type, a, b, c, extra;
        PlyProperty p;
        bool ok = bool(words >> type >> a);
        if (ok && type == "list") {
            p.list = true;
            ok = (words >> b >> c) && ply_type(a, p.count) && !p.count.is_float && ply_type(b, p.item) && identifier(c);
            p.name = c;
        } else if (ok) {
            ok = ply_type(type, p.item) && identifier(a);
            p.name = a;
        }
        if (!ok || (words >> extra) || layout.elements.empty())
            fail(CPC_ERROR_FILE_FORMAT, "malformed PLY property line '" + printable(line) + "': " + path);
        layout.elements.back().properties.push_back(p);
    } else {
        fail(CPC_ERROR_FILE_FORMAT, "unknown PLY header keyword '" + printable(keyword) + "': " + path);
    }
}

PlyLayout read_ply_header(const std::string& path, std::uintmax_t bytes) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    const bool first = bool(std::getline(in, line));
    const std::size_t bom = first ? byte_order_mark(line) : 0;
    if (!first || line.compare(bom, 3, "ply") != 0 || line.find_first_not_of(" \r", bom + 3) != std::string::npos)
        fail(CPC_ERROR_FILE_FORMAT, "not a PLY file (no 'ply' magic line): " + path);
    PlyLayout layout;
    bool format_seen = false;
    layout.header_bytes = line.size() + 1;
    for (int lines = 0;; ++lines) {
        if (!std::getline(in, line) || lines > 100000 || layout.header_bytes > (1u << 24))
            fail(CPC_ERROR_FILE_FORMAT, "PLY header has no end_header line: " + path);
        layout.header_bytes += line.size() + 1;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        if (keyword == "end_header") break;
        read_header_line(line, layout, format_seen, bytes, path);
    }
    if (!format_seen) fail(CPC_ERROR_FILE_FORMAT, "PLY header has no format line: " + path);
    return layout;
}

// The body of a PLY read through a buffer, as tokens (ascii) or bytes (binary).
class PlyBody {
public:
    PlyBody(const std::string& path, std::uintmax_t offset, std::uintmax_t size)
        : in_(path, std::ios::binary), buffer_(1 << 16), size_(size) {
        in_.seekg(std::streamoff(offset));
    }

    bool token(std::string& out) {
        out.clear();
        int c;
        while ((c = peek()) != EOF && std::isspace(c)) advance();
        while ((c = peek()) != EOF && !std::isspace(c)) {
            if (out.size() > 64) return false;  // no number is this long
            out += char(c);
            advance();
        }
        return !out.empty();
    }

    bool read(unsigned char* dst, std::size_t n) {
        while (n > 0) {
            if (peek() == EOF) return false;
            const std::size_t run = std::size_t(std::min<std::uintmax_t>({n, len_ - pos_, size_ - consumed_}));
            std::memcpy(dst, buffer_.data() + pos_, run);
            dst += run, n -= run, pos_ += run, consumed_ += run;
        }
        return true;
    }

    bool skip(unsigned long long n) {
        if (n > size_ - consumed_) return false;
        const std::size_t buffered = std::size_t(std::min<unsigned long long>(n, len_ - pos_));
        pos_ += buffered;
        consumed_ += n;
        if (n > buffered) {
            in_.seekg(std::streamoff(n - buffered), std::ios::cur);
            pos_ = len_ = 0;
        }
        return bool(in_);
    }

    std::uintmax_t size() const { return size_; }

private:
    int peek() {
        if (consumed_ >= size_) return EOF;
        if (pos_ == len_) {
            in_.read(buffer_.data(), std::streamsize(buffer_.size()));
            len_ = std::size_t(in_.gcount());
            pos_ = 0;
            in_.clear();
            if (len_ == 0) return EOF;
        }
        return static_cast<unsigned char>(buffer_[pos_]);
    }
    void advance() {
        ++pos_;
        ++consumed_;
    }

    std::ifstream in_;
    std::vector<char> buffer_;
    std::size_t pos_ = 0, len_ = 0;
    std::uintmax_t size_, consumed_ = 0;
};

double binary_value(const unsigned char* p, const PlyType& t, bool big_endian) {
    unsigned char b[8];
    for (int i = 0; i < t.size; ++i) b[i] = big_endian ? p[t.size - 1 - i] : p[i];  // to little endian
    uint64_t u = 0;
    for (int i = t.size - 1; i >= 0; --i) u = (u << 8) | b[i];
    if (t.is_float) {
        if (t.size == 4) {
            uint32_t w = uint32_t(u);
            float f;
            std::memcpy(&f, &w, 4);
            return f;
        }
        double d;
        std::memcpy(&d, &u, 8);
        return d;
    }
    if (t.is_signed && t.size < 8 && (u >> (8 * t.size - 1)) != 0)
        return double(int64_t(u) - (int64_t(1) << (8 * t.size)));
    return double(u);
}

// Values of the body one at a time, with what a message needs to name them.
class PlyValues {
public:
    PlyValues(const std::string& path, const PlyLayout& layout, std::uintmax_t body_bytes)
        : body_(path, layout.header_bytes, body_bytes), path_(path), binary_(layout.binary), big_(layout.big_endian) {}

    // The next value of record i of element e; text() is how the file spells it (ascii).
    double scalar(const PlyType& t, const PlyElement& e, unsigned long long i) {
        double value = 0;
        range_ = false;
        if (binary_) {
            unsigned char raw[8];
            if (!body_.read(raw, std::size_t(t.size))) truncated(e, i);
            return binary_value(raw, t, big_);
        }
        if (!body_.token(token_) || !parse_real(token_, value, range_)) truncated(e, i);
        return value;
    }
    // A list's length, within what the rest of the file can hold.
    unsigned long long length(const PlyProperty& p, const PlyElement& e, unsigned long long i) {
        const double n = scalar(p.count, e, i);
        const unsigned long long per_item = binary_ ? unsigned(p.item.size) : 2;
        if (!(n >= 0 && n == std::floor(n) && n <= double(body_.size() / per_item)))
            fail(CPC_ERROR_FILE_FORMAT, "PLY " + e.name + " " + std::to_string(i) + " declares a list of " +
                                            spelled(n) + " values, more than the file holds: " + path_);
        return (unsigned long long)n;
    }
    void skip_list(const PlyProperty& p, const PlyElement& e, unsigned long long i) {
        const unsigned long long n = length(p, e, i);
        if (binary_) {
            if (!body_.skip(n * unsigned(p.item.size))) truncated(e, i);
        } else {
            for (unsigned long long j = 0; j < n; ++j) scalar(p.item, e, i);
        }
    }
    void skip_element(const PlyElement& e) {
        const bool fixed =
            std::none_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& p) { return p.list; });
        if (binary_ && fixed) {  // whole records at once
            unsigned long long record = 0;
            for (const PlyProperty& p : e.properties) record += unsigned(p.item.size);
            if ((record != 0 && e.count > body_.size() / record) || !body_.skip(record * e.count)) truncated(e, 0);
            return;
        }
        for (unsigned long long i = 0; i < e.count; ++i)
            for (const PlyProperty& p : e.properties) p.list ? skip_list(p, e, i) : void(scalar(p.item, e, i));
    }
    bool out_of_range() const { return range_; }
    std::string text() const { return binary_ ? std::string() : token_; }
    // The last value as the file spells it (ascii) or as read (binary).
    std::string spelled(double value) const {
        if (!binary_) return token_;
        char text[40];
        std::snprintf(text, sizeof text, "%.17g", value);
        return text;
    }
    [[noreturn]] void truncated(const PlyElement& e, unsigned long long i) const {
        fail(CPC_ERROR_FILE_FORMAT, "PLY body ends or breaks off in " + e.name + " " + std::to_string(i) + " of " +
                                        std::to_string(e.count) + ": " + path_);
    }

private:
    PlyBody body_;
    std::string path_, token_;
    bool binary_, big_, range_ = false;
};

// Where the vertex element keeps what is read of it.
struct VertexColumns {
    int xyz[3] = {-1, -1, -1}, uv[2] = {-1, -1};
    std::vector<std::vector<double>*> kept;  // the other scalars, for maps
};

VertexColumns vertex_columns(const PlyElement& e, PlySoup& soup, const std::string& path) {
    VertexColumns c;
    for (int k = 0; k < 3; ++k) c.xyz[k] = e.find(std::string(1, char('x' + k)), false);
    if (c.xyz[0] < 0 || c.xyz[1] < 0 || c.xyz[2] < 0)
        fail(CPC_ERROR_FILE_FORMAT, "PLY vertex element has no x, y and z properties: " + path);
    // The names texture coordinates go by, in the order they are preferred.
    static const char* pairs[][2] = {{"texture_u", "texture_v"}, {"texture_s", "texture_t"}, {"s", "t"}, {"u", "v"}};
    for (const auto& pair : pairs)
        if (c.uv[0] < 0 && e.find(pair[0], false) >= 0 && e.find(pair[1], false) >= 0)
            c.uv[0] = e.find(pair[0], false), c.uv[1] = e.find(pair[1], false);
    // Positions, normals, uvs and colours are no map; every other vertex scalar may be one ("quality").
    static const std::set<std::string> known = {"x",    "y",     "z",         "nx",        "ny",        "nz",
                                                "s",    "t",     "u",         "v",         "red",       "green",
                                                "blue", "alpha", "texture_u", "texture_v", "texture_s", "texture_t"};
    c.kept.assign(e.properties.size(), nullptr);
    for (std::size_t k = 0; k < e.properties.size(); ++k)
        if (!e.properties[k].list && !known.count(e.properties[k].name)) {
            c.kept[k] = &soup.vertex_properties[e.properties[k].name];
            c.kept[k]->assign(e.count, 0.0);
        }
    return c;
}

void read_vertices(const PlyElement& e, PlyValues& values, PlySoup& soup, std::vector<uint8_t>& has_uv,
                   const std::string& path) {
    const VertexColumns c = vertex_columns(e, soup, path);
    soup.positions.assign(3 * e.count, 0.0);
    if (c.uv[0] >= 0) soup.uvs.assign(2 * e.count, 0.0), has_uv.assign(e.count, 1);
    for (unsigned long long i = 0; i < e.count; ++i)
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
            const PlyProperty& p = e.properties[k];
            if (p.list) {
                values.skip_list(p, e, i);
                continue;
            }
            const double value = values.scalar(p.item, e, i);
            for (int axis = 0; axis < 3; ++axis)
                if (int(k) == c.xyz[axis]) {
                    check_vertex_value(value, values.out_of_range(), values.text(), "coordinate", i, path);
                    soup.positions[3 * i + axis] = value;
                }
            for (int j = 0; j < 2; ++j)
                if (int(k) == c.uv[j]) soup.uvs[2 * i + j] = value;
            if (c.kept[k]) (*c.kept[k])[i] = value;
        }
}

// One face's corners and texcoords, as the file lists them.
struct FaceRecord {
    std::vector<uint32_t> corners;
    std::vector<double> texcoords;
};

void read_face(const PlyElement& e, unsigned long long i, int indices, int texcoords, unsigned long long vertices,
               PlyValues& values, FaceRecord& face, const std::string& path) {
    face.corners.clear();
    face.texcoords.clear();
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (!p.list || (int(k) != indices && int(k) != texcoords)) {
            p.list ? values.skip_list(p, e, i) : void(values.scalar(p.item, e, i));
            continue;
        }
        const unsigned long long n = values.length(p, e, i);
        for (unsigned long long j = 0; j < n; ++j) {
            const double value = values.scalar(p.item, e, i);
            if (int(k) == texcoords) {
                face.texcoords.push_back(value);
                continue;
            }
            if (!(value >= 0 && value == std::floor(value) && value < double(vertices)))
                fail(CPC_ERROR_FILE_FORMAT, "PLY face " + std::to_string(i) + " names vertex " + values.spelled(value) +
                                                " but the file has " + std::to_string(vertices) + " vertices: " + path);
            face.corners.push_back(uint32_t(value));
        }
    }
    if (face.corners.size() < 3)
        fail(CPC_ERROR_FILE_FORMAT, "PLY face " + std::to_string(i) + " has " + std::to_string(face.corners.size()) +
                                        " corners; a face needs three: " + path);
    if (!face.texcoords.empty() && face.texcoords.size() != 2 * face.corners.size())
        fail(CPC_ERROR_FILE_FORMAT, "PLY face " + std::to_string(i) + " has " + std::to_string(face.texcoords.size()) +
                                        " texcoord values for its " + std::to_string(face.corners.size()) +
                                        " corners (two each): " + path);
}

// Faces, fan-triangulated from their first corner; corner uvs kept where the face lists texcoords.
void read_faces(const PlyElement& e, unsigned long long vertices, PlyValues& values, PlySoup& soup,
                std::vector<uint8_t>& triangle_has_uv, const std::string& path) {
    int indices = e.find("vertex_indices", true);
    if (indices < 0) indices = e.find("vertex_index", true);
    if (indices < 0) fail(CPC_ERROR_FILE_FORMAT, "PLY face element has no vertex_indices list: " + path);
    const int texcoords = e.find("texcoord", true);
    FaceRecord face;
    for (unsigned long long i = 0; i < e.count; ++i) {
        read_face(e, i, indices, texcoords, vertices, values, face, path);
        const bool uv = !face.texcoords.empty();
        for (std::size_t c = 1; c + 1 < face.corners.size(); ++c) {
            const std::size_t fan[3] = {0, c, c + 1};
            for (std::size_t k : fan) soup.triangles.push_back(face.corners[k]);
            if (texcoords < 0) continue;  // no corner uvs to keep
            for (std::size_t k : fan)
                soup.corner_uvs.insert(soup.corner_uvs.end(),
                                       {uv ? face.texcoords[2 * k] : 0.0, uv ? face.texcoords[2 * k + 1] : 0.0});
            triangle_has_uv.push_back(uv);
        }
    }
}

// Corner and vertex uvs completed from each other: a vertex without its own takes its first
// corner's, a triangle without texcoords its vertices'.
void complete_uvs(PlySoup& soup, std::vector<uint8_t>& has_uv, const std::vector<uint8_t>& triangle_has_uv) {
    const bool corners = std::find(triangle_has_uv.begin(), triangle_has_uv.end(), 1) != triangle_has_uv.end();
    const std::size_t n = soup.positions.size() / 3;
    if (!corners) {
        soup.corner_uvs.clear();
        return;
    }
    if (soup.uvs.empty()) soup.uvs.assign(2 * n, 0.0), has_uv.assign(n, 0);
    for (std::size_t c = 0; c < soup.triangles.size(); ++c) {
        const uint32_t v = soup.triangles[c];
        if (!triangle_has_uv[c / 3] || has_uv[v]) continue;
        soup.uvs[2 * v] = soup.corner_uvs[2 * c];
        soup.uvs[2 * v + 1] = soup.corner_uvs[2 * c + 1];
        has_uv[v] = 1;
    }
    for (std::size_t c = 0; c < soup.triangles.size(); ++c) {
        if (triangle_has_uv[c / 3]) continue;
        soup.corner_uvs[2 * c] = soup.uvs[2 * soup.triangles[c]];
        soup.corner_uvs[2 * c + 1] = soup.uvs[2 * soup.triangles[c] + 1];
    }
}

// The file's first vertex element: a PLY mesh must have one.
const PlyElement* vertex_element(const PlyLayout& layout, const std::string& path) {
    const auto vertex = std::find_if(layout.elements.begin(), layout.elements.end(),
                                     [](const PlyElement& e) { return e.name == "vertex"; });
    if (vertex == layout.elements.end()) fail(CPC_ERROR_FILE_FORMAT, "PLY file has no vertex element: " + path);
    return &*vertex;
}

}  // namespace

PlySoup read_ply(const std::string& path, std::uintmax_t bytes) {
    const PlyLayout layout = read_ply_header(path, bytes);
    const PlyElement* const vertex = vertex_element(layout, path);
    PlyValues values(path, layout, bytes > layout.header_bytes ? bytes - layout.header_bytes : 0);
    PlySoup soup;
    std::vector<uint8_t> has_uv, triangle_has_uv;
    bool vertices_read = false, faces_read = false;
    for (const PlyElement& e : layout.elements) {
        // The first element of each name is the mesh's; any other is skipped, values checked.
        if (e.name == "vertex" && !vertices_read) {
            read_vertices(e, values, soup, has_uv, path);
            vertices_read = true;
        } else if (e.name == "face" && !faces_read) {
            read_faces(e, vertex->count, values, soup, triangle_has_uv, path);
            faces_read = true;
        } else {
            values.skip_element(e);
        }
    }
    complete_uvs(soup, has_uv, triangle_has_uv);
    return soup;
}

PlyTable read_ply_table(const std::string& path, std::uintmax_t bytes) {
    const PlyLayout layout = read_ply_header(path, bytes);
    const PlyElement* const vertex = vertex_element(layout, path);
    PlyValues values(path, layout, bytes > layout.header_bytes ? bytes - layout.header_bytes : 0);
    PlyTable table;
    table.binary = layout.binary;
    bool vertices_read = false, faces_read = false;
    for (const PlyElement& e : layout.elements) {
        if (e.name == "vertex" && !vertices_read) {
            for (const PlyProperty& p : e.properties)
                if (!p.list) table.vertex_properties.push_back(p.name);
            table.vertex_values.resize(e.count);
            for (unsigned long long i = 0; i < e.count; ++i)
                for (const PlyProperty& p : e.properties)
                    p.list ? values.skip_list(p, e, i) : table.vertex_values[i].push_back(values.scalar(p.item, e, i));
            vertices_read = true;
        } else if (e.name == "face" && !faces_read) {
            int indices = e.find("vertex_indices", true);
            if (indices < 0) indices = e.find("vertex_index", true);
            if (indices < 0) fail(CPC_ERROR_FILE_FORMAT, "PLY face element has no vertex_indices list: " + path);
            FaceRecord face;
            for (unsigned long long i = 0; i < e.count; ++i) {
                read_face(e, i, indices, e.find("texcoord", true), vertex->count, values, face, path);
                table.faces.push_back(face.corners);
            }
            faces_read = true;
        } else {
            values.skip_element(e);
        }
    }
    return table;
}

}  // namespace cpc
