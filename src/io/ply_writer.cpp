#include "io/ply_writer.hpp"

#include <cmath>
#include <cstring>

#include "io/atomic_file.hpp"

namespace cpc {
namespace {

template <class T>
void put(std::vector<unsigned char>& buf, T value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));  // x86 and ARM are little endian; PLY says so in its header
    buf.insert(buf.end(), bytes, bytes + sizeof(T));
}

}  // namespace

void write_ply(const std::string& path, const MeshData& mesh, const PlyVertexData& data, bool ascii) {
    static_assert(sizeof(float) == 4, "PLY float is 32 bits");
    const std::size_t n = mesh.vertex_count(), t = mesh.triangles.size() / 3;
    const auto& lnq = *data.log_q;
    const bool colors = data.colors != nullptr;
    write_file_atomically(path, [&](std::FILE* f) {
        std::string header = "ply\nformat ";
        header += ascii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
        header += "comment libcpc compound Poisson cascade texture\n";
        header += "element vertex " + std::to_string(n) + "\n";
        header += "property float x\nproperty float y\nproperty float z\n";
        header += "property float q\nproperty float lnq\n";
        if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        header += "element face " + std::to_string(t) + "\n";
        header += "property list uchar int vertex_indices\nend_header\n";
        if (std::fputs(header.c_str(), f) < 0) return false;
        std::vector<unsigned char> buf;
        buf.reserve(1 << 20);
        auto flush = [&]() {
            const bool ok = buf.empty() || std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
            buf.clear();
            return ok;
        };
        char line[256];
        for (std::size_t v = 0; v < n; ++v) {
            const float x = float(mesh.positions[3 * v]), y = float(mesh.positions[3 * v + 1]),
                        z = float(mesh.positions[3 * v + 2]);
            const float lq = float(lnq[v]), q = float(std::exp(lnq[v]));
            if (ascii) {
                int len = std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g", x, y, z, q, lq);
                if (colors) {
                    const auto& c = (*data.colors)[v];
                    len += std::snprintf(line + len, sizeof line - len, " %u %u %u", c[0], c[1], c[2]);
                }
                line[len++] = '\n';
                buf.insert(buf.end(), line, line + len);
            } else {
                put(buf, x), put(buf, y), put(buf, z), put(buf, q), put(buf, lq);
                if (colors)
                    for (uint8_t c : (*data.colors)[v]) put(buf, c);
            }
            if (buf.size() > (1 << 20) - 256 && !flush()) return false;
        }
        for (std::size_t i = 0; i < t; ++i) {
            const uint32_t* tri = &mesh.triangles[3 * i];
            if (ascii) {
                const int len = std::snprintf(line, sizeof line, "3 %u %u %u\n", tri[0], tri[1], tri[2]);
                buf.insert(buf.end(), line, line + len);
            } else {
                put(buf, uint8_t(3));
                for (int k = 0; k < 3; ++k) put(buf, int32_t(tri[k]));
            }
            if (buf.size() > (1 << 20) - 256 && !flush()) return false;
        }
        return flush();
    });
}

}  // namespace cpc
