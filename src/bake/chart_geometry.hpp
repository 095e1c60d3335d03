// SPDX-License-Identifier: Apache-2.0
// The small geometry the atlas modules share: a mesh's points and triangles,
// the test for surface area, a triangle laid into its plane, and whether a
// uv triangle holds a texel centre.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bake/raster.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::bake {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

inline Vec3 position(const MeshData& m, uint32_t v) {
    return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}

// The same relative threshold as the mesh report's degenerate count: an area
// below the rounding noise of the edge lengths is no area.
inline bool has_area(const MeshData& m, uint32_t t) {
    const uint32_t* v = &m.triangles[3 * t];
    const Vec3 a = position(m, v[0]), b = position(m, v[1]), c = position(m, v[2]);
    const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    return m.triangle_areas[t] > 1e-14 * longest2;
}


// The triangle in its own plane: corner 0 at the origin, corner 1 on +x,
// corner 2 above the x axis (counter-clockwise).
inline std::array<Vec2, 3> planar_corners(const MeshData& m, uint32_t t) {
    const Vec3 a = position(m, m.triangles[3 * t]), b = position(m, m.triangles[3 * t + 1]),
               c = position(m, m.triangles[3 * t + 2]);
    const Vec3 e1 = b - a, e2 = c - a;
    const double len = e1.norm();
    return {Vec2(0, 0), Vec2(len, 0), Vec2(e2.dot(e1) / len, e1.cross(e2).norm() / len)};
}

inline double signed_area(const Vec2& a, const Vec2& b, const Vec2& c) {
    return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
}

// Whether p lies in triangle t: the same arithmetic as locate(t, p).inside.
inline bool centre_inside(const Pixel t[3], Pixel p) {
    const double area = detail::cross(t[0], t[1], t[2]);
    if (area == 0) return false;
    const double b0 = detail::cross(p, t[1], t[2]) / area;
    const double b1 = detail::cross(t[0], p, t[2]) / area;
    return b0 >= 0 && b1 >= 0 && 1.0 - b0 - b1 >= 0;
}

}  // namespace cpc::bake
