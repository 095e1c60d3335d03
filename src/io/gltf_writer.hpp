// Binary glTF 2.0 (.glb) of one textured or vertex-coloured mesh through tinygltf, the
// images already encoded (PNG), written atomically (io/atomic_file.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cpc {

struct GltfMesh {
    std::vector<float> positions;   // xyz per vertex
    std::vector<float> normals;     // unit xyz per vertex
    std::vector<float> uvs;         // TEXCOORD_0 per vertex in glTF's convention (v down), or empty
    std::vector<uint8_t> colors;    // COLOR_0 as sRGB bytes, 3 per vertex, or empty
    std::vector<uint32_t> indices;  // 3 per triangle
    std::vector<uint8_t> base_color_png;  // baseColorTexture (with uvs), or empty
    std::vector<uint8_t> q_png;           // the material's extras "cpc_q" texture, or empty
    double lnq_min = 0, lnq_max = 0;      // the range q_png's 0..65535 spans
};

// Throws cpc::Error(INVALID_PARAMETER) on arrays of inconsistent sizes and (FILE_WRITE) naming
// the path when the file cannot be written; the target is then untouched.
void write_gltf(const std::string& path, const GltfMesh& mesh);

}  // namespace cpc
