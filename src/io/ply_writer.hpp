// PLY output of a textured mesh: positions, triangles, float q and lnq,
// optionally uchar red green blue and float s t per vertex; binary little
// endian or ascii.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

struct PlyVertexData {
    const std::vector<double>* log_q = nullptr;        // required
    const std::vector<std::array<uint8_t, 3>>* colors = nullptr;  // optional
    // Optional uv of corner k of triangle t at [6t + 2k, 6t + 2k + 2).  Vertices
    // are then split at uv seams: one PLY vertex per distinct (vertex, uv) pair,
    // ordered by original vertex, then by first appearance among the corners,
    // with float s t after the other properties and the faces renumbered.
    // Vertices in no triangle are then left out.
    const std::vector<double>* corner_uvs = nullptr;
};

// Vertices split where uvs differ at seams: each one's original vertex and uv, and the
// triangles renumbered onto them.  One per distinct (vertex, uv) pair, ordered by original
// vertex, then by the pair's first corner; vertices in no triangle have no pair and are left
// out.  uv: 6 per triangle as in MeshData.
struct SplitVertices {
    std::vector<uint32_t> origin;
    std::vector<float> st;  // s, t of each
    std::vector<uint32_t> triangles;
};
SplitVertices split_at_seams(const MeshData& mesh, const std::vector<double>& uv);

// Atomic (see io/atomic_file.hpp).  Throws cpc::Error(INVALID_PARAMETER) when
// the per-vertex or per-corner arrays do not fit the mesh, (NONFINITE_VALUE)
// on a uv that is not finite, and (FILE_WRITE) when the file cannot be written.
void write_ply(const std::string& path, const MeshData& mesh, const PlyVertexData& data, bool ascii);

}  // namespace cpc
