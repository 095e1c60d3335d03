// PLY output of a textured mesh: positions, triangles, float q and lnq and
// uchar red green blue per vertex; binary little endian or ascii.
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
};

// Atomic (see io/atomic_file.hpp); throws cpc::Error(FILE_WRITE).
void write_ply(const std::string& path, const MeshData& mesh, const PlyVertexData& data, bool ascii);

}  // namespace cpc
