// SPDX-License-Identifier: Apache-2.0
// Files that appear whole or not at all: written under a temporary name in
// the target's folder, flushed, then renamed over the target.
#pragma once

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace cpc {

// Calls write(file) on a temporary file beside `path` and renames it to
// `path` when write returns true and every byte reached the disk.  On any
// failure the temporary file is removed, `path` is untouched, and
// cpc::Error(CPC_ERROR_FILE_WRITE) names the problem.
void write_file_atomically(const std::string& path, const std::function<bool(std::FILE*)>& write);

// Throws cpc::Error(FILE_WRITE) when `path` names one of the files a mesh was read from
// (mesh_input_files: the mesh, an OBJ's MTL files and their textures, a PLY's texture):
// an input is never written over.
void refuse_overwriting_source(const std::string& path, const std::vector<std::string>& inputs);

}  // namespace cpc
