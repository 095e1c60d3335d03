// SPDX-License-Identifier: Apache-2.0
#include "mesh/file_checks.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "util/error.hpp"

namespace cpc {

std::size_t byte_order_mark(const std::string& first_line) {
    return first_line.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
}

bool parse_real(const std::string& token, double& value, bool& out_of_range) {
    // Hexadecimal floats are no mesh format's numbers (and stream reading stops at their 'x').
    // (A plain scan: find_first_of with a set cost more than strtod on the bunny's lines.)
    if (token.empty() || std::any_of(token.begin(), token.end(), [](char c) { return c == 'x' || c == 'X'; }))
        return false;
    char* end = nullptr;
    errno = 0;
    value = std::strtod(token.c_str(), &end);
    out_of_range = errno == ERANGE;
    return end == token.c_str() + token.size();
}

void check_vertex_value(double value, bool out_of_range, const std::string& text, const char* what,
                        unsigned long long vertex, const std::string& path) {
    const bool finite = out_of_range || std::isfinite(value);
    const bool over = out_of_range ? std::fabs(value) > 1 : std::fabs(value) > double(FLT_MAX);
    const bool under = out_of_range ? std::fabs(value) <= 1 : value != 0 && float(value) == 0.0f;
    if (finite && !over && !under) return;  // every value of a good file: no message made
    const std::string where = "vertex " + std::to_string(vertex);
    if (!finite) fail(CPC_ERROR_NONFINITE_VALUE, where + " has a non-finite " + what + ": " + path);
    char spelled[40];
    std::snprintf(spelled, sizeof spelled, "%.17g", value);
    fail(CPC_ERROR_FILE_FORMAT,
         where + " has a " + what + " (" + (text.empty() ? std::string(spelled) : printable(text)) +
             ") that single precision cannot hold: " +
             (over ? "beyond its range of 3.4e38" : "nonzero but rounding to zero") + ": " + path);
}

void check_declared_count(unsigned long long count, std::uintmax_t bytes, unsigned long long min_bytes,
                          const std::string& what, const std::string& path) {
    if (count > bytes / min_bytes)
        fail(CPC_ERROR_FILE_FORMAT, "header declares " + std::to_string(count) + " " + what + " but the file holds " +
                                        std::to_string(bytes) + " bytes: " + path);
}

std::string printable(const std::string& line) {
    std::string out;
    for (unsigned char ch : line.substr(0, 60)) out += (ch >= 32 && ch < 127) ? char(ch) : '?';
    return out;
}

namespace {

// OFF's magic alone on the first line, the three counts alone on the next one that is not a
// comment: as OpenMesh reads them, so both see the same header.
struct OffHeader {
    std::string magic;
    long long counts[3] = {-1, -1, -1};
    int per_vertex = 3;  // values on each vertex line
    bool comments = false;
};

// A line holding no value: blank, or a comment (noted in `comments`).
bool off_blank(const std::string& line, bool& comments) {
    const std::size_t i = line.find_first_not_of(" \t\r");
    if (i != std::string::npos && line[i] == '#') comments = true;
    return i == std::string::npos || line[i] == '#';
}

OffHeader read_off_header(std::istream& in, std::uintmax_t bytes, const std::string& path) {
    OffHeader h;
    std::string line;
    std::getline(in, h.magic);
    h.magic.erase(0, byte_order_mark(h.magic));
    while (!h.magic.empty() && (h.magic.back() == '\r' || h.magic.back() == ' ' || h.magic.back() == '\t'))
        h.magic.pop_back();
    auto variant = [](std::string m) {  // [ST][C][N][4][n]OFF
        for (const char* prefix : {"ST", "C", "N", "4", "n"})
            if (m.rfind(prefix, 0) == 0) m = m.substr(std::strlen(prefix));
        return m == "OFF";
    };
    const std::size_t binary = h.magic.size() > 7 ? h.magic.size() - 7 : 0;
    if (binary > 0 && h.magic.compare(binary, 7, " BINARY") == 0 && variant(h.magic.substr(0, binary)))
        fail(CPC_ERROR_FILE_FORMAT,
             "binary OFF ('" + printable(h.magic) + "') is not supported; write it as text: " + path);
    if (!variant(h.magic))
        fail(CPC_ERROR_FILE_FORMAT, "not an OFF file (first line '" + printable(h.magic) + "'): " + path);
    while (std::getline(in, line)) {
        if (off_blank(line, h.comments)) continue;
        std::istringstream words(line);
        std::string extra;
        long long* c = h.counts;
        if (!(words >> c[0] >> c[1] >> c[2]) || (words >> extra) || c[0] < 0 || c[1] < 0 || c[2] < 0)
            fail(CPC_ERROR_FILE_FORMAT, "OFF counts line '" + printable(line) + "' is not three counts: " + path);
        break;
    }
    if (h.counts[0] < 0) fail(CPC_ERROR_FILE_FORMAT, "OFF file has no counts line: " + path);
    check_declared_count((unsigned long long)h.counts[0], bytes, 6, "vertices", path);
    check_declared_count((unsigned long long)h.counts[1], bytes, 2, "faces", path);
    // OpenMesh reads tokens, each face's corner count and then that many indices, trusting
    // both; a bad count makes it read (and allocate) without end.  Lines holding exactly what
    // it will read keep its reading and this check in step: xyz, then normals (N), a fourth
    // coordinate (4) and texture coordinates (ST) as the magic says.  Colours (C), whose
    // width varies, are not supported.
    std::string rest = h.magic.substr(0, h.magic.size() - 3);
    auto take = [&](const char* prefix) {
        if (rest.rfind(prefix, 0) != 0) return false;
        rest = rest.substr(std::strlen(prefix));
        return true;
    };
    const bool texture = take("ST"), colour = take("C"), normals = take("N"), homogeneous = take("4");
    if (colour || !rest.empty())
        fail(CPC_ERROR_FILE_FORMAT,
             "OFF variant '" + printable(h.magic) + "' is not supported (plain, N, 4 and ST are): " + path);
    h.per_vertex = 3 + (normals ? 3 : 0) + (homogeneous ? 1 : 0) + (texture ? 2 : 0);
    return h;
}

// The next token of a line parses whole as an integer, nothing glued to it.
bool next_integer(std::istringstream& words, long long& value) {
    std::string token;
    if (!(words >> token)) return false;
    std::size_t used = 0;
    try {
        value = std::stoll(token, &used);
    } catch (...) {
        return false;
    }
    return used == token.size();
}

void check_off_vertex(std::istringstream& words, long long vertex, int per_vertex, const std::string& path) {
    for (int k = 0; k < per_vertex; ++k) {
        std::string token;
        double value = 0;
        bool range = false;
        if (!(words >> token) || !parse_real(token, value, range))
            fail(CPC_ERROR_FILE_FORMAT, "OFF vertex " + std::to_string(vertex) + " is not " +
                                            std::to_string(per_vertex) + " numbers: " + path);
        check_vertex_value(value, range, token, k < 3 ? "coordinate" : "normal or texture value", vertex, path);
    }
    std::string extra;
    if (words >> extra)
        fail(CPC_ERROR_FILE_FORMAT, "OFF vertex " + std::to_string(vertex) + " has extra values: " + path);
}

void check_off_face(std::istringstream& words, long long face, long long vertices, const std::string& path) {
    long long n = -1;
    if (!next_integer(words, n) || n < 3 || n > vertices)
        fail(CPC_ERROR_FILE_FORMAT, "OFF face " + std::to_string(face) + " has a bad corner count: " + path);
    for (long long k = 0; k < n; ++k) {
        long long index = -1;
        if (!next_integer(words, index) || index < 0 || index >= vertices)
            fail(CPC_ERROR_FILE_FORMAT,
                 "OFF face " + std::to_string(face) + " names a vertex that does not exist: " + path);
    }
    std::string extra;
    if (words >> extra)
        fail(CPC_ERROR_FILE_FORMAT,
             "OFF face " + std::to_string(face) + " has extra values (face colours are not supported): " + path);
}

}  // namespace

bool check_off_file(const std::string& path, std::uintmax_t bytes) {
    std::ifstream in(path, std::ios::binary);
    OffHeader h = read_off_header(in, bytes, path);
    std::string line;
    long long vertices = 0, faces = 0;
    while (faces < h.counts[1] && std::getline(in, line)) {
        if (off_blank(line, h.comments)) continue;
        std::istringstream words(line);
        if (vertices < h.counts[0])
            check_off_vertex(words, vertices++, h.per_vertex, path);
        else
            check_off_face(words, faces++, h.counts[0], path);
    }
    // A body that stops short would leave OpenMesh reading what is not there; one that goes on
    // would have its last faces dropped without a word.
    if (vertices < h.counts[0] || faces < h.counts[1])
        fail(CPC_ERROR_FILE_FORMAT, "OFF body ends after " + std::to_string(vertices) + " of " +
                                        std::to_string(h.counts[0]) + " vertices and " + std::to_string(faces) +
                                        " of " + std::to_string(h.counts[1]) + " faces: " + path);
    while (std::getline(in, line))
        if (!off_blank(line, h.comments))
            fail(CPC_ERROR_FILE_FORMAT, "OFF body goes on after the " + std::to_string(h.counts[1]) +
                                            " faces its header declares ('" + printable(line) + "'): " + path);
    return h.comments;
}

namespace {

// The words of a line as a stream's >> reads them (split at C-locale white space), without a
// stream per line: checking a large OBJ through streams took as long as OpenMesh's reading it.
class Words {
public:
    explicit Words(const std::string& line) : line_(line) {}
    bool next(std::string& word) {
        while (at_ < line_.size() && std::isspace(static_cast<unsigned char>(line_[at_]))) ++at_;
        if (at_ == line_.size()) return false;
        const std::size_t start = at_;
        while (at_ < line_.size() && !std::isspace(static_cast<unsigned char>(line_[at_]))) ++at_;
        word.assign(line_, start, at_ - start);
        return true;
    }

private:
    const std::string& line_;
    std::size_t at_ = 0;
};

// A whole word as a decimal integer, as std::stoll reads one (an optional sign).
bool whole_integer(const char* first, const char* last, long long& value) {
    if (last - first > 1 && *first == '+' && std::isdigit(static_cast<unsigned char>(first[1]))) ++first;
    const auto [end, error] = std::from_chars(first, last, value);
    return error == std::errc() && end == last && first != last;
}

// A face corner "v", "v/t", "v//n" or "v/t/n": each index given must name an element defined
// before the face (negative: counted back from the last).
void check_obj_corner(const std::string& ref, const long long defined[3], long long line, const std::string& path) {
    static const char* names[3] = {"vertex", "texture coordinate", "normal"};
    static const char* plural[3] = {"vertices", "texture coordinates", "normals"};
    std::size_t at = 0;
    for (int part = 0; part < 3 && at <= ref.size(); ++part) {
        const std::size_t slash = std::min(ref.find('/', at), ref.size());
        const char* first = ref.data() + at;
        const char* last = ref.data() + slash;
        at = slash + 1;
        if (first == last && part > 0) continue;  // "v//n", "v/t/"
        long long index = 0;
        if (!whole_integer(first, last, index) || (part == 2 && slash != ref.size()))
            fail(CPC_ERROR_FILE_FORMAT,
                 "line " + std::to_string(line) + ": malformed face reference '" + printable(ref) + "': " + path);
        if (index == 0 || index > defined[part] || index < -defined[part])
            fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(line) + ": face names " + names[part] + " " +
                                            std::to_string(index) + " but " + std::to_string(defined[part]) + " " +
                                            plural[part] + " precede it: " + path);
    }
}

// The first `count` values of a v, vt or vn line, each a number single precision holds.
void check_obj_values(Words& words, int count, const char* what, long long vertex, long long line,
                      const std::string& path) {
    std::string token;
    for (int k = 0; k < count; ++k) {
        double value = 0;
        bool range = false;
        if (!words.next(token) || !parse_real(token, value, range))
            fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(line) + ": a " + what + " needs " +
                                            std::to_string(count) + " numbers: " + path);
        check_vertex_value(value, range, token, what, (unsigned long long)vertex, path);
    }
}

}  // namespace

// OpenMesh's OBJ reader asserts (aborting the process) on a face line without usable vertex
// references, indexes its lists with what the file says, and drops a v, vt or vn line whose
// numbers its stream cannot read (shifting every later index): each line is checked here.
ObjLayout check_obj_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line, keyword, ref;
    long long defined[3] = {0, 0, 0}, number = 0;  // vertices, texture coordinates, normals
    ObjLayout layout;
    while (std::getline(in, line)) {
        const std::size_t cr = line.find('\r');
        layout.inner_carriage_return |= cr != std::string::npos && cr + 1 < line.size();
        layout.nul_byte |= line.find('\0') != std::string::npos;
        if (++number == 1) line.erase(0, byte_order_mark(line));
        // Keywords as OpenMesh reads them: the first whitespace-separated token of the line.
        Words words(line);
        if (!words.next(keyword)) continue;
        if (keyword == "v") {
            check_obj_values(words, 3, "coordinate", defined[0]++, number, path);
        } else if (keyword == "vt") {
            check_obj_values(words, 2, "texture coordinate", defined[1]++, number, path);
        } else if (keyword == "vn") {
            check_obj_values(words, 3, "normal", defined[2]++, number, path);
        } else if (keyword == "f") {
            int corners = 0;
            while (words.next(ref)) {
                check_obj_corner(ref, defined, number, path);
                ++corners;
            }
            if (corners < 3)
                fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(number) + ": a face needs three corners: " + path);
            layout.most_corners = std::max(layout.most_corners, std::size_t(corners));
        }
    }
    return layout;
}

// OpenMesh takes an STL as binary when its size is that of its declared triangle count; in an
// ascii one, any line holding "outer" starts a facet whose next three lines it reads as a word
// and three floats through a stream, keeping what a failed read leaves (uninitialised, under
// valgrind).  Those lines are checked as it reads them; normals are not used.
StlLayout check_stl_file(const std::string& path, std::uintmax_t bytes) {
    // OpenMesh reads a binary header of 84 bytes before it knows the form: a shorter file left it
    // deciding on bytes it never read (valgrind).  No facet fits in fewer, ascii or binary.
    if (bytes < 84)
        fail(CPC_ERROR_FILE_FORMAT, "STL file of " + std::to_string(bytes) + " bytes holds no facet: " + path);
    std::ifstream in(path, std::ios::binary);
    unsigned char head[84] = {};
    in.read(reinterpret_cast<char*>(head), sizeof head);
    const uint64_t triangles =
        uint64_t(head[80]) | uint64_t(head[81]) << 8 | uint64_t(head[82]) << 16 | uint64_t(head[83]) << 24;
    if (bytes == 84 + 50 * triangles) {
        unsigned char facet[50];
        for (uint64_t t = 0; t < triangles && in.read(reinterpret_cast<char*>(facet), sizeof facet); ++t)
            for (int k = 3; k < 12; ++k) {  // after the normal, three corners
                float f;
                std::memcpy(&f, facet + 4 * k, 4);  // STL is little endian, as this library's hosts are
                check_vertex_value(f, false, "", "coordinate", 3 * t + (k - 3) / 3, path);
            }
        return {triangles, false};
    }
    in.clear();
    in.seekg(0);
    std::string line;
    long long corner = 0, number = 0;
    while (std::getline(in, line)) {
        ++number;
        if (line.find("outer") == std::string::npos && line.find("OUTER") == std::string::npos) continue;
        for (int k = 0; k < 3; ++k) {
            std::string word;
            ++number;
            if (!std::getline(in, line)) line.clear();
            Words words(line);
            if (!words.next(word))
                fail(CPC_ERROR_FILE_FORMAT, "line " + std::to_string(number) + ": an STL facet needs three vertex "
                                                                               "lines after its 'outer loop': " + path);
            check_obj_values(words, 3, "coordinate", corner++, number, path);
        }
    }
    return {uint64_t(corner / 3), true};
}

}  // namespace cpc
