// SPDX-License-Identifier: Apache-2.0
// Checks of mesh files before OpenMesh reads them.  OpenMesh's readers trust
// what files declare: a malformed PLY header makes its parser loop forever,
// huge declared counts (PLY elements and face lists, OFF counts and corner
// counts) make it read or allocate without end, and an OBJ face without
// corners aborts it.  These checks refuse such files with FILE_FORMAT.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace cpc {

// What a PLY holds that OpenMesh does not read.
struct PlyExtras {
    std::vector<double> texture_uvs;  // (texture_u, texture_v) per vertex, when the file names them so
    std::map<std::string, std::vector<double>> vertex_properties;  // every other scalar of the vertices
};

// The header, then the body element by element: every value present and a
// number, list lengths within what the file can hold.
PlyExtras check_ply(const std::string& path, std::uintmax_t bytes);
void check_off_header(const std::string& path, std::uintmax_t bytes);
void check_obj_faces(const std::string& path);

}  // namespace cpc
