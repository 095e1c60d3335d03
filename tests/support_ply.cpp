// SPDX-License-Identifier: Apache-2.0
// The tests read PLY files back through the library's own reader: one PLY parser
// in the tree, whose checks also hold for what the writers write.
#include "support.hpp"

#include <filesystem>
#include <stdexcept>

#include "mesh/ply_reader.hpp"

namespace cpc_test {

Ply read_ply(const std::string& path) {
    std::error_code error;
    const std::uintmax_t bytes = std::filesystem::file_size(path, error);
    if (error) throw std::runtime_error("cannot open " + path);
    const cpc::PlyTable table = cpc::read_ply_table(path, bytes);  // throws cpc::Error, a runtime_error
    Ply ply;
    ply.binary = table.binary;
    ply.vertex_properties = table.vertex_properties;
    ply.vertices = table.vertex_values.size();
    ply.faces = table.faces.size();
    ply.vertex_values = table.vertex_values;
    for (const auto& corners : table.faces) ply.face_indices.emplace_back(corners.begin(), corners.end());
    return ply;
}

}  // namespace cpc_test
