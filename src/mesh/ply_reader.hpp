// SPDX-License-Identifier: Apache-2.0
// PLY files, ascii and binary, read by libcpc itself rather than OpenMesh.
// The file must be walked to be checked anyway (OpenMesh's reader trusts
// declared counts and loops on malformed headers), and OpenMesh misread valid
// files: vertex list properties, face scalars and extra elements shifted its
// reading, uint and ushort list lengths and MeshLab's per-face texcoord lists
// were refused, nan tokens left it reading uninitialised memory.  One parse
// that checks every value as it reads it serves both.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace cpc {

struct PlySoup {
    std::vector<double> positions;    // xyz per vertex
    std::vector<uint32_t> triangles;  // faces fan-triangulated from their first corner
    std::vector<double> uvs;          // per vertex (the file's, else each vertex's first face corner), or empty
    std::vector<double> corner_uvs;   // per triangle corner (faces' texcoord lists, else vertex uvs), or empty
    std::map<std::string, std::vector<double>> vertex_properties;  // the vertices' other scalars, for maps
};

// Reads the whole file; throws FILE_FORMAT naming what is malformed, and
// NONFINITE_VALUE for a coordinate that is not finite.
PlySoup read_ply(const std::string& path, std::uintmax_t bytes);

// The file as it is laid out, for checking what a writer wrote: its format, the first vertex
// element's scalars in their order with each vertex's values, and each face's corners as
// listed.  The same parse and checks as read_ply.
struct PlyTable {
    bool binary = false;
    std::vector<std::string> vertex_properties;
    std::vector<std::vector<double>> vertex_values;  // per vertex, per property
    std::vector<std::vector<uint32_t>> faces;
};
PlyTable read_ply_table(const std::string& path, std::uintmax_t bytes);

}  // namespace cpc
