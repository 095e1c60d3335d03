// SPDX-License-Identifier: Apache-2.0
// OBJ output of a mesh with per-corner uvs, and the MTL that references its
// texture, so a renderer can load the pair.  Both written atomically.
#pragma once

#include <string>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

// corner_uvs: uv of corner k of triangle t at [6t + 2k, 6t + 2k + 2), or
// empty for an untextured OBJ.  Writes v lines in the mesh's vertex order, one
// vt per distinct uv (in order of first appearance), one vn per smooth fan of
// faces at a vertex (mesh/differential.hpp: split at creases only, not at uv
// seams), smooth shading (s 1), and f v/vt/vn (v//vn untextured) per triangle.
// Numbers are written in full double precision.  With a texture name, first
// writes obj_path with .mtl in place of its extension (material "cpc", map_Kd
// texture_name as given, relative to the OBJ's folder) and references it.
// Throws cpc::Error(INVALID_PARAMETER) when corner_uvs is neither empty nor 6
// values per triangle, (NONFINITE_VALUE) on a uv that is not finite, and
// (FILE_WRITE) when a file cannot be written.
void write_obj(const std::string& obj_path, const MeshData& mesh, const std::vector<double>& corner_uvs,
               const std::string& texture_name);

}  // namespace cpc
