// SPDX-License-Identifier: Apache-2.0
#include "io/ply_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "io/atomic_file.hpp"
#include "io/corner_pairs.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

// Writes value at p and returns the end (x86 and ARM are little endian; PLY says so in its header).
template <class T>
unsigned char* put(unsigned char* p, T value) {
    std::memcpy(p, &value, sizeof(T));
    return p + sizeof(T);
}

}  // namespace

SplitVertices split_at_seams(const MeshData& mesh, const std::vector<double>& uv) {
    CornerPairs pairs = pair_corners(mesh, uv);
    SplitVertices split;
    split.origin.reserve(pairs.first.size());
    split.st.reserve(2 * pairs.first.size());
    for (uint32_t c : pairs.first) {
        split.origin.push_back(mesh.triangles[c]);
        split.st.push_back(float(uv[2 * c]));
        split.st.push_back(float(uv[2 * c + 1]));
    }
    split.triangles = std::move(pairs.of_corner);
    return split;
}

namespace {

// Float holds a point to 2^-24 of its distance from the origin: for a mesh further out than 16
// times its size (a georeferenced scan) that is more than 1e-6 of the mesh, and 0.06 units at 1e6,
// which merged its vertices.  Such a mesh's points are written as double.
bool needs_double_positions(const MeshData& mesh) {
    return mesh.report.farthest_coordinate() > 16 * mesh.report.bbox_diagonal;
}

std::string make_header(bool ascii, std::size_t vertices, std::size_t faces, bool colors, bool uvs,
                        bool double_positions) {
    std::string header = "ply\nformat ";
    header += ascii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
    header += "comment libcpc compound Poisson cascade texture\n";
    header += "element vertex " + std::to_string(vertices) + "\n";
    header += double_positions ? "property double x\nproperty double y\nproperty double z\n"
                               : "property float x\nproperty float y\nproperty float z\n";
    header += "property float q\nproperty float lnq\n";
    if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (uvs) header += "property float s\nproperty float t\n";
    header += "element face " + std::to_string(faces) + "\n";
    header += "property list uchar int vertex_indices\nend_header\n";
    return header;
}

}  // namespace

void write_ply(const std::string& path, const MeshData& mesh, const PlyVertexData& data, bool ascii) {
    static_assert(sizeof(float) == 4, "PLY float is 32 bits");
    const std::size_t t = mesh.triangles.size() / 3;
    if (!data.log_q || data.log_q->size() != mesh.vertex_count())
        fail(CPC_ERROR_INVALID_PARAMETER, "PLY '" + path + "': ln Q must be given for every vertex");
    if (data.colors && data.colors->size() != mesh.vertex_count())
        fail(CPC_ERROR_INVALID_PARAMETER, "PLY '" + path + "': colours must be given for every vertex");
    if (data.corner_uvs && data.corner_uvs->size() != 6 * t)
        fail(CPC_ERROR_INVALID_PARAMETER, "PLY '" + path + "': corner uvs must be 6 values per triangle");
    if (data.corner_uvs && !std::all_of(data.corner_uvs->begin(), data.corner_uvs->end(),
                                        [](double x) { return std::isfinite(x); }))
        fail(CPC_ERROR_NONFINITE_VALUE, "PLY '" + path + "': a corner uv is not finite");
    const auto& lnq = *data.log_q;
    const bool colors = data.colors != nullptr;
    const bool uvs = data.corner_uvs != nullptr;
    SplitVertices split;
    if (uvs) split = split_at_seams(mesh, *data.corner_uvs);
    const std::size_t n = uvs ? split.origin.size() : mesh.vertex_count();
    const uint32_t* triangles = uvs ? split.triangles.data() : mesh.triangles.data();
    const bool wide = needs_double_positions(mesh);
    write_file_atomically(path, [&](std::FILE* f) {
        const std::string header = make_header(ascii, n, t, colors, uvs, wide);
        if (std::fputs(header.c_str(), f) < 0) return false;
        std::vector<unsigned char> buf;
        buf.reserve(1 << 20);
        auto flush = [&]() {
            const bool ok = buf.empty() || std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
            buf.clear();
            return ok;
        };
        char line[256];
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t v = uvs ? split.origin[i] : i;
            const double* xyz = &mesh.positions[3 * v];
            const float x = float(xyz[0]), y = float(xyz[1]), z = float(xyz[2]);
            const float lq = float(lnq[v]), q = float(std::exp(lnq[v]));
            if (ascii) {
                int len = wide ? std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.9g %.9g", xyz[0], xyz[1],
                                               xyz[2], q, lq)
                               : std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g", x, y, z, q, lq);
                if (colors) {
                    const auto& c = (*data.colors)[v];
                    len += std::snprintf(line + len, sizeof line - len, " %u %u %u", c[0], c[1], c[2]);
                }
                if (uvs)
                    len += std::snprintf(line + len, sizeof line - len, " %.9g %.9g", split.st[2 * i],
                                         split.st[2 * i + 1]);
                line[len++] = '\n';
                buf.insert(buf.end(), line, line + len);
            } else {  // one record, appended at once
                unsigned char record[52];
                unsigned char* p = record;
                if (wide)
                    for (int k = 0; k < 3; ++k) p = put(p, xyz[k]);
                else
                    for (float value : {x, y, z}) p = put(p, value);
                for (float value : {q, lq}) p = put(p, value);
                if (colors)
                    for (uint8_t c : (*data.colors)[v]) p = put(p, c);
                if (uvs) p = put(put(p, split.st[2 * i]), split.st[2 * i + 1]);
                buf.insert(buf.end(), record, p);
            }
            if (buf.size() > (1 << 20) - 256 && !flush()) return false;
        }
        for (std::size_t i = 0; i < t; ++i) {
            const uint32_t* tri = &triangles[3 * i];
            if (ascii) {
                const int len = std::snprintf(line, sizeof line, "3 %u %u %u\n", tri[0], tri[1], tri[2]);
                buf.insert(buf.end(), line, line + len);
            } else {
                unsigned char record[13];
                unsigned char* p = put(record, uint8_t(3));
                for (int k = 0; k < 3; ++k) p = put(p, int32_t(tri[k]));
                buf.insert(buf.end(), record, p);
            }
            if (buf.size() > (1 << 20) - 256 && !flush()) return false;
        }
        return flush();
    });
}

}  // namespace cpc
