// SPDX-License-Identifier: Apache-2.0
// Per-vertex maps from the mesh itself, for parameters that vary over the
// surface: height along an axis, distance from a point, a scalar the file
// carried, or the mean curvature (mesh/differential.hpp).  Each is normalised to [0, 1] over the used vertices and
// stretched to [low, high].
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc {

enum class MapSource { Height = 0, Distance = 1, Property = 2, Curvature = 3 };

struct MapSpec {
    MapSource source = MapSource::Height;
    int axis = 1;
    std::array<double, 3> point = {0, 0, 0};
    std::string property;
    double low = 1, high = 1;
};

// Throws INVALID_PARAMETER naming what is wrong (an unknown property lists the known ones).
std::vector<double> make_map(const MeshData& mesh, const MapSpec& spec);

// A per-vertex scalar of the file, as read.  Throws INVALID_PARAMETER naming
// the properties the mesh has when it has no such one.
const std::vector<double>& vertex_property(const MeshData& mesh, const std::string& name);

}  // namespace cpc
