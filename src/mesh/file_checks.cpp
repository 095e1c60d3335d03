// SPDX-License-Identifier: Apache-2.0
#include "mesh/file_checks.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "util/error.hpp"

namespace cpc {
namespace {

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
};

struct PlyLayout {
    bool binary = false, big_endian = false;
    std::uintmax_t header_bytes = 0;
    std::vector<PlyElement> elements;
};

PlyLayout read_ply_header(const std::string& path, std::uintmax_t bytes) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    if (!std::getline(in, line) || line.rfind("ply", 0) != 0 || line.find_first_not_of(" \r", 3) != std::string::npos)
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
        if (keyword == "comment" || keyword.empty()) continue;
        if (keyword == "obj_info") {
            // OpenMesh reads an obj_info line word by word, each word as a keyword: a header
            // word there would be taken as an entry (an "end_header" swallowed as a property's
            // name leaves it reading the body as keywords without end).
            std::string word;
            while (words >> word)
                if (word == "comment" || word == "element" || word == "property" || word == "end_header")
                    fail(CPC_ERROR_FILE_FORMAT, "PLY obj_info line '" + printable(line) + "' holds the header keyword '" +
                                                    word + "': " + path);
            continue;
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
        for (std::size_t i = 0; i < n; ++i) {
            const int c = peek();
            if (c == EOF) return false;
            dst[i] = static_cast<unsigned char>(c);
            advance();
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

bool number(const std::string& token, double& value) {
    char* end = nullptr;
    value = std::strtod(token.c_str(), &end);
    return !token.empty() && end == token.c_str() + token.size();
}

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
    if (t.is_signed && t.size < 8 && (u >> (8 * t.size - 1)) != 0) return double(int64_t(u) - (int64_t(1) << (8 * t.size)));
    return double(u);
}

}  // namespace

PlyExtras check_ply(const std::string& path, std::uintmax_t bytes) {
    const PlyLayout layout = read_ply_header(path, bytes);
    PlyExtras extras;
    const std::uintmax_t body_bytes = bytes > layout.header_bytes ? bytes - layout.header_bytes : 0;
    PlyBody body(path, layout.header_bytes, body_bytes);
    auto truncated = [&](const PlyElement& e, unsigned long long i) {
        fail(CPC_ERROR_FILE_FORMAT, "PLY body ends or breaks off in " + e.name + " " + std::to_string(i) + " of " +
                                        std::to_string(e.count) + ": " + path);
    };
    std::string token;
    unsigned char raw[8];
    for (const PlyElement& e : layout.elements) {
        int u_index = -1, v_index = -1;
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
            if (e.properties[k].list) continue;
            if (e.properties[k].name == "texture_u") u_index = int(k);
            if (e.properties[k].name == "texture_v") v_index = int(k);
        }
        const bool texture = e.name == "vertex" && u_index >= 0 && v_index >= 0;
        if (texture) extras.texture_uvs.assign(2 * e.count, 0.0);
        // The vertices' other scalars, for maps (e.g. "quality"); positions, normals, uvs and colours are read elsewhere.
        static const std::set<std::string> known = {"x",     "y",   "z",    "nx",    "ny",        "nz",       "s",
                                                    "t",     "u",   "v",    "red",   "green",     "blue",     "alpha",
                                                    "texture_u", "texture_v"};
        std::vector<std::vector<double>*> kept(e.properties.size(), nullptr);
        if (e.name == "vertex")
            for (std::size_t k = 0; k < e.properties.size(); ++k)
                if (!e.properties[k].list && !known.count(e.properties[k].name)) {
                    kept[k] = &extras.vertex_properties[e.properties[k].name];
                    kept[k]->assign(e.count, 0.0);
                }
        const bool reads = texture || std::any_of(kept.begin(), kept.end(), [](auto* p) { return p != nullptr; });
        const bool fixed = std::none_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& p) { return p.list; });
        if (layout.binary && fixed && !reads) {  // whole records at once
            unsigned long long record = 0;
            for (const PlyProperty& p : e.properties) record += unsigned(p.item.size);
            if (record != 0 && e.count > body_bytes / record) truncated(e, 0);
            if (!body.skip(record * e.count)) truncated(e, 0);
            continue;
        }
        for (unsigned long long i = 0; i < e.count; ++i) {
            for (std::size_t k = 0; k < e.properties.size(); ++k) {
                const PlyProperty& p = e.properties[k];
                double value = 0;
                if (p.list) {
                    if (layout.binary) {
                        if (!body.read(raw, std::size_t(p.count.size))) truncated(e, i);
                        value = binary_value(raw, p.count, layout.big_endian);
                    } else if (!body.token(token) || !number(token, value)) {
                        truncated(e, i);
                    }
                    const unsigned long long per_item = layout.binary ? unsigned(p.item.size) : 2;
                    if (!(value >= 0 && value == std::floor(value) && value <= double(body_bytes / per_item)))
                        fail(CPC_ERROR_FILE_FORMAT, "PLY " + e.name + " " + std::to_string(i) + " declares a list of " +
                                                        token + " values, more than the file holds: " + path);
                    const auto n = (unsigned long long)value;
                    if (layout.binary) {
                        if (!body.skip(n * unsigned(p.item.size))) truncated(e, i);
                    } else {
                        for (unsigned long long j = 0; j < n; ++j)
                            if (!body.token(token) || !number(token, value)) truncated(e, i);
                    }
                    continue;
                }
                if (layout.binary) {
                    if (!body.read(raw, std::size_t(p.item.size))) truncated(e, i);
                    value = binary_value(raw, p.item, layout.big_endian);
                } else if (!body.token(token) || !number(token, value)) {
                    truncated(e, i);
                }
                if (texture && int(k) == u_index) extras.texture_uvs[2 * i] = value;
                if (texture && int(k) == v_index) extras.texture_uvs[2 * i + 1] = value;
                if (kept[k]) (*kept[k])[i] = value;
            }
        }
    }
    return extras;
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
    // OpenMesh reads tokens, each face's corner count and then that many indices, trusting
    // both; a bad count makes it read (and allocate) without end.  Lines holding exactly what
    // it will read keep its reading and this check in step: xyz, then normals (N), a fourth
    // coordinate (4) and texture coordinates (ST) as the magic says.  Colours (C), whose
    // width varies, are not supported.
    std::string rest = magic.substr(0, magic.size() - 3);
    auto take = [&](const char* prefix) {
        if (rest.rfind(prefix, 0) != 0) return false;
        rest = rest.substr(std::strlen(prefix));
        return true;
    };
    const bool texture = take("ST"), colour = take("C"), normals = take("N"), homogeneous = take("4");
    if (colour || !rest.empty())
        fail(CPC_ERROR_FILE_FORMAT, "OFF variant '" + printable(magic) + "' is not supported (plain, N, 4 and ST are): " +
                                        path);
    const int per_vertex = 3 + (normals ? 3 : 0) + (homogeneous ? 1 : 0) + (texture ? 2 : 0);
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
            for (int k = 0; k < per_vertex; ++k)
                if (!whole([](const std::string& t, std::size_t& used) { std::stod(t, &used); }))
                    fail(CPC_ERROR_FILE_FORMAT, "OFF vertex " + std::to_string(vertices) + " is not " +
                                                    std::to_string(per_vertex) + " numbers: " + path);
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
    // A body that stops short would leave OpenMesh reading what is not there.
    if (vertices < counts[0] || faces < counts[1])
        fail(CPC_ERROR_FILE_FORMAT, "OFF body ends after " + std::to_string(vertices) + " of " +
                                        std::to_string(counts[0]) + " vertices and " + std::to_string(faces) + " of " +
                                        std::to_string(counts[1]) + " faces: " + path);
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


}  // namespace cpc
