// SPDX-License-Identifier: Apache-2.0
// Mesh files in: OBJ, PLY, OFF, STL (and OM) through OpenMesh's readers.
#pragma once

#include <string>

#include "mesh/mesh_data.hpp"

namespace cpc {

// Reads the file, fan-triangulates polygons and keeps the file's vertex order
// (unreferenced vertices included).  Throws cpc::Error: FILE_NOT_FOUND,
// FILE_READ, FILE_FORMAT, or those of build_mesh_data.  A large OBJ is checked and parsed on
// two threads when `threads` (0: every core) allows; a large mesh builds its corners and curves on
// threads of their own whatever `threads` says.  The mesh is the same on any count.
MeshData load_mesh_file(const std::string& path, int threads = 1);

}  // namespace cpc
