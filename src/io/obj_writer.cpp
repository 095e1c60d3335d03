// SPDX-License-Identifier: Apache-2.0
#include "io/obj_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unordered_map>
#include <utility>

#include "io/atomic_file.hpp"
#include "mesh/differential.hpp"
#include "util/error.hpp"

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

UvTable number_uvs(const std::vector<double>& corner_uvs) {
    UvTable table;
    std::unordered_map<std::pair<double, double>, uint32_t, PairHash> seen;
    const std::size_t corners = corner_uvs.size() / 2;
    seen.reserve(corners);
    table.corner_index.resize(corners);
    for (std::size_t c = 0; c < corners; ++c) {
        // + 0.0 turns -0 into 0, so they share one vt as they compare equal.
        const std::pair<double, double> uv{corner_uvs[2 * c] + 0.0, corner_uvs[2 * c + 1] + 0.0};
        const auto [it, fresh] = seen.emplace(uv, uint32_t(table.uvs.size()));
        if (fresh) table.uvs.push_back(uv);
        table.corner_index[c] = it->second;
    }
    return table;
}

void write_mtl(const std::string& mtl_path, const std::string& texture_name) {
    const std::string text = "# libcpc compound Poisson cascade texture\nnewmtl cpc\nKa 0 0 0\nKd 1 1 1\n"
                             "Ks 0 0 0\nd 1\nillum 1\nmap_Kd " + texture_name + "\n";
    write_file_atomically(mtl_path, [&](std::FILE* file) { return write_text(file, text); });
}

// Streams the OBJ in pieces so a large mesh never sits in memory twice.
bool write_obj_body(std::FILE* file, const MeshData& mesh, const UvTable& uvs, const CornerNormals& normals,
                    const std::string& mtl_name) {
    std::string buf = "# libcpc compound Poisson cascade texture\n";
    if (!mtl_name.empty()) buf += "mtllib " + mtl_name + "\n";
    constexpr std::size_t chunk = 1 << 20;
    auto flush_if_full = [&]() {
        if (buf.size() < chunk) return true;
        const bool ok = write_text(file, buf);
        buf.clear();
        return ok;
    };
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        buf += "v";
        for (int k = 0; k < 3; ++k) buf += ' ', append_number(buf, mesh.positions[3 * v + k]);
        buf += '\n';
        if (!flush_if_full()) return false;
    }
    for (const auto& [u, v] : uvs.uvs) {
        buf += "vt ";
        append_number(buf, u);
        buf += ' ';
        append_number(buf, v);
        buf += '\n';
        if (!flush_if_full()) return false;
    }
    for (const auto& n : normals.normals) {
        buf += "vn";
        for (int k = 0; k < 3; ++k) buf += ' ', append_number(buf, n[k]);
        buf += '\n';
        if (!flush_if_full()) return false;
    }
    if (!mtl_name.empty()) buf += "usemtl cpc\n";
    buf += "s 1\n";  // smooth shading: the normals carry the creases
    const bool textured = !uvs.corner_index.empty();
    auto append_index = [&](unsigned long index) {
        char text[24];
        buf.append(text, std::to_chars(text, text + sizeof text, index).ptr);
    };
    for (std::size_t c = 0; c < mesh.triangles.size(); c += 3) {
        buf += 'f';
        for (std::size_t k = c; k < c + 3; ++k) {  // " v/t/n" or " v//n", 1-based
            buf += ' ';
            append_index(mesh.triangles[k] + 1ul);
            buf += '/';
            if (textured) append_index(uvs.corner_index[k] + 1ul);
            buf += '/';
            append_index(normals.corner[k] + 1ul);
        }
        buf += '\n';
        if (!flush_if_full()) return false;
    }
    return write_text(file, buf);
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
    const UvTable uvs = number_uvs(corner_uvs);
    const CornerNormals normals = crease_normals(mesh);
    write_file_atomically(obj_path, [&](std::FILE* file) { return write_obj_body(file, mesh, uvs, normals, mtl_name); });
}

}  // namespace cpc
