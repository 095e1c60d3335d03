// SPDX-License-Identifier: Apache-2.0
// The files a mesh file brings with it, which writers must never replace.
#pragma once

#include <string>
#include <vector>

namespace cpc {

// The mesh file itself and the files it names that exist: for an OBJ the MTL beside it and those
// its `mtllib` lines name, and the textures of those MTLs (map_*, bump, disp, decal, refl, norm);
// for a PLY the textures of its `comment TextureFile` lines.  Absolute paths.
std::vector<std::string> mesh_input_files(const std::string& path);

}  // namespace cpc
