// SPDX-License-Identifier: Apache-2.0
// The angles the fmm front unfolds with (kernels/metric.cl): each vertex's
// triangles laid out around it in one fan, so a direction at the vertex is an
// angle measured along the surface (the sum of the corner angles crossed), not
// the 3D angle between edges of different triangles, which is smaller wherever
// the surface bends and made paths around curved vertices too short.
#pragma once

#include <cstdint>
#include <vector>

namespace cpc {

// For the corners of corner_offsets / corner_pairs (a vertex u, its triangle's other corners
// (a, b) in order), 4 floats per corner: the fan angle at u of the edge to a and to b (b's is
// a's plus the corner angle), the fan angle at b of its edge to u, and at a of its edge to u.
// Then one float per vertex: its whole fan angle, positive where the fan closes around the
// vertex, minus it where the fan is open (a boundary), 0 where the triangles around the vertex
// form no single consistently oriented fan (fronts then cross none of them straight).
std::vector<float> corner_angles(const std::vector<double>& positions, const std::vector<uint32_t>& corner_offsets,
                                 const std::vector<uint32_t>& corner_pairs);

}  // namespace cpc
