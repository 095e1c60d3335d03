// SPDX-License-Identifier: Apache-2.0
#include "io/obj_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <future>
#include <unordered_map>
#include <utility>

#include "io/atomic_file.hpp"
#include "io/corner_pairs.hpp"
#include "mesh/differential.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

// Shortest text that reads back as the same double: full precision, no noise digits.
void append_number(std::string& out, double value) {
    char text[32];
    const auto result = std::to_chars(text, text + sizeof text, value);
    out.append(text, result.ptr);
}

bool write_text(std::FILE* file, const std::string& text) {
    return text.empty() || std::fwrite(text.data(), 1, text.size(), file) == text.size();
}

// Texture coordinates numbered in order of first appearance, and each
// corner's number (0-based).
struct UvTable {
    std::vector<std::pair<double, double>> uvs;
    std::vector<uint32_t> corner_index;
};

// Equal pairs hash alike: +0.0 has made -0 into 0 and the uvs are finite, so equal values
// have equal bits.
struct PairHash {
    std::size_t operator()(const std::pair<double, double>& uv) const {
        uint64_t a, b;
        std::memcpy(&a, &uv.first, 8);
        std::memcpy(&b, &uv.second, 8);
        return std::size_t((a * 0x9E3779B97F4A7C15ull) ^ (b + 0x7F4A7C159E3779B9ull + (a << 6) + (a >> 2)));
    }
};

// The hash sees each (vertex, uv) pair once, not each corner: pairs taken in order of their first
// corner meet each uv first where its corners do.
UvTable number_uvs(const MeshData& mesh, const std::vector<double>& corner_uvs) {
    UvTable table;
    if (corner_uvs.empty()) return table;
    const CornerPairs pairs = pair_corners(mesh, corner_uvs);
    std::vector<uint32_t> pair_led(corner_uvs.size() / 2, UINT32_MAX);  // the pair each corner leads
    for (std::size_t p = 0; p < pairs.first.size(); ++p) pair_led[pairs.first[p]] = uint32_t(p);
    std::vector<uint32_t> number(pairs.first.size());
    std::unordered_map<std::pair<double, double>, uint32_t, PairHash> seen;
    seen.reserve(pairs.first.size());
    for (std::size_t c = 0; c < pair_led.size(); ++c) {
        if (pair_led[c] == UINT32_MAX) continue;
        // + 0.0 turns -0 into 0, so they share one vt as they compare equal.
        const std::pair<double, double> uv{corner_uvs[2 * c] + 0.0, corner_uvs[2 * c + 1] + 0.0};
        const auto [it, fresh] = seen.emplace(uv, uint32_t(table.uvs.size()));
        if (fresh) table.uvs.push_back(uv);
        number[pair_led[c]] = it->second;
    }
    table.corner_index.resize(pair_led.size());
    for (std::size_t c = 0; c < pair_led.size(); ++c) table.corner_index[c] = number[pairs.of_corner[c]];
    return table;
}

void write_mtl(const std::string& mtl_path, const std::string& texture_name) {
    const std::string text = "# libcpc compound Poisson cascade texture\nnewmtl cpc\nKa 0 0 0\nKd 1 1 1\n"
                             "Ks 0 0 0\nd 1\nillum 1\nmap_Kd " + texture_name + "\n";
    write_file_atomically(mtl_path, [&](std::FILE* file) { return write_text(file, text); });
}

// The OBJ's lines in blocks of each kind (v, vt, vn, f), formatted apart and written in order.
struct Block {
    enum Kind { kPoints, kUvs, kNormals, kFaces } kind;
    std::size_t begin, end;
};

struct ObjText {
    const MeshData& mesh;
    const UvTable& uvs;
    const CornerNormals& normals;
    bool material;
};

std::vector<Block> blocks_of(const ObjText& t) {
    constexpr std::size_t kLines = 1 << 15;
    const std::size_t counts[] = {t.mesh.vertex_count(), t.uvs.uvs.size(), t.normals.normals.size(),
                                  t.mesh.triangles.size() / 3};
    std::vector<Block> blocks;
    for (int kind = Block::kPoints; kind <= Block::kFaces; ++kind)  // faces' block 0 leads with the material
        for (std::size_t b = 0; b < counts[kind] || (kind == Block::kFaces && b == 0); b += kLines)
            blocks.push_back({Block::Kind(kind), b, std::min(counts[kind], b + kLines)});
    return blocks;
}

void append_triple(std::string& buf, const char* tag, const double* xyz) {
    buf += tag;
    for (int k = 0; k < 3; ++k) buf += ' ', append_number(buf, xyz[k]);
    buf += '\n';
}

void append_faces(std::string& buf, const ObjText& t, std::size_t begin, std::size_t end) {
    const bool textured = !t.uvs.corner_index.empty();
    auto append_index = [&](unsigned long index) {
        char text[24];
        buf.append(text, std::to_chars(text, text + sizeof text, index).ptr);
    };
    for (std::size_t c = 3 * begin; c < 3 * end; c += 3) {
        buf += 'f';
        for (std::size_t k = c; k < c + 3; ++k) {  // " v/t/n" or " v//n", 1-based
            buf += ' ';
            append_index(t.mesh.triangles[k] + 1ul);
            buf += '/';
            if (textured) append_index(t.uvs.corner_index[k] + 1ul);
            buf += '/';
            append_index(t.normals.corner[k] + 1ul);
        }
        buf += '\n';
    }
}

std::string format_block(const ObjText& t, const Block& b) {
    std::string buf;
    buf.reserve((b.end - b.begin) * 48);
    switch (b.kind) {
        case Block::kPoints:
            for (std::size_t i = b.begin; i < b.end; ++i) append_triple(buf, "v", &t.mesh.positions[3 * i]);
            break;
        case Block::kUvs:
            for (std::size_t i = b.begin; i < b.end; ++i) {
                buf += "vt ";
                append_number(buf, t.uvs.uvs[i].first);
                buf += ' ';
                append_number(buf, t.uvs.uvs[i].second);
                buf += '\n';
            }
            break;
        case Block::kNormals:
            for (std::size_t i = b.begin; i < b.end; ++i) append_triple(buf, "vn", t.normals.normals[i].data());
            break;
        case Block::kFaces:
            if (b.begin == 0) buf += t.material ? "usemtl cpc\ns 1\n" : "s 1\n";  // smooth: the normals carry the creases
            append_faces(buf, t, b.begin, b.end);
            break;
    }
    return buf;
}

// The blocks formatted on all cores and streamed out in order, a few per thread held at once; the
// first failed write stops them.
bool write_obj_body(std::FILE* file, const ObjText& t, const std::string& mtl_name) {
    std::string head = "# libcpc compound Poisson cascade texture\n";
    if (!mtl_name.empty()) head += "mtllib " + mtl_name + "\n";
    if (!write_text(file, head)) return false;
    const std::vector<Block> blocks = blocks_of(t);
    bool ok = true;
    run_in_order<std::string>(
        blocks.size(), resolve_threads(0), [&]() { return [&](std::size_t k) { return format_block(t, blocks[k]); }; },
        [&](std::size_t, const std::string& text) { return ok = write_text(file, text); });
    return ok;
}

}  // namespace

void write_obj(const std::string& obj_path, const MeshData& mesh, const std::vector<double>& corner_uvs,
               const std::string& texture_name) {
    const std::size_t triangles = mesh.triangles.size() / 3;
    if (!corner_uvs.empty() && corner_uvs.size() != 6 * triangles)
        fail(CPC_ERROR_INVALID_PARAMETER, "OBJ '" + obj_path + "': " + std::to_string(corner_uvs.size()) +
                                              " corner uv values for " + std::to_string(triangles) +
                                              " triangles (6 per triangle expected)");
    if (!std::all_of(corner_uvs.begin(), corner_uvs.end(), [](double x) { return std::isfinite(x); }))
        fail(CPC_ERROR_NONFINITE_VALUE, "OBJ '" + obj_path + "': a corner uv is not finite");
    if (texture_name.find_first_of("\r\n") != std::string::npos)
        fail(CPC_ERROR_INVALID_PARAMETER, "OBJ '" + obj_path + "': the texture name holds a line break");
    std::string mtl_name;
    if (!texture_name.empty()) {
        const std::filesystem::path mtl_path = std::filesystem::path(obj_path).replace_extension(".mtl");
        if (mtl_path == std::filesystem::path(obj_path))
            fail(CPC_ERROR_INVALID_PARAMETER, "OBJ '" + obj_path + "': the path ends in .mtl");
        // The MTL first: an OBJ never names a material file that is not there.
        write_mtl(mtl_path.string(), texture_name);
        mtl_name = mtl_path.filename().string();
    }
    // The normals beside the uvs' numbers: each is a third of the OBJ's time on a large scan.
    std::future<CornerNormals> normals_made =
        std::async(std::launch::async | std::launch::deferred, [&mesh] { return crease_normals(mesh); });
    const UvTable uvs = number_uvs(mesh, corner_uvs);
    const CornerNormals normals = normals_made.get();
    const ObjText text{mesh, uvs, normals, !mtl_name.empty()};
    write_file_atomically(obj_path, [&](std::FILE* file) { return write_obj_body(file, text, mtl_name); });
}

}  // namespace cpc
