// SPDX-License-Identifier: Apache-2.0
// A mesh as bytes (cpc_mesh_pack): what build_mesh_data needs to rebuild it,
// its per-vertex properties and, for a block, where it comes from.  Sent to
// another process, it rebuilds there into the same MeshData, so a block can
// be synthesised by a process that never holds the whole mesh.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

std::vector<uint8_t> pack_mesh(const MeshData& mesh);

// Throws FILE_FORMAT for bytes that are not a packed mesh of this format, or
// whose parts disagree; the errors of build_mesh_data otherwise.
MeshData unpack_mesh(const uint8_t* bytes, std::size_t size);

}  // namespace cpc
