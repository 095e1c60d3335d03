// SPDX-License-Identifier: Apache-2.0
// A point or vector in 3D with the few operations the geometry needs.  Each
// is written out component by component, in one fixed order, so that every
// caller rounds alike (the library builds with -ffp-contract=off).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace cpc {

struct Vec3 {
    double x = 0, y = 0, z = 0;
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
inline bool finite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

// Element i of a flat array of 3 values per element (positions, normals, directions).
inline Vec3 load(const std::vector<double>& values, std::size_t i) {
    return {values[3 * i], values[3 * i + 1], values[3 * i + 2]};
}
inline Vec3 load(const double* values) { return {values[0], values[1], values[2]}; }
inline void store(std::vector<double>& values, std::size_t i, Vec3 a) {
    values[3 * i] = a.x;
    values[3 * i + 1] = a.y;
    values[3 * i + 2] = a.z;
}

// A unit vector perpendicular to unit n (any unit vector when n is zero).
inline Vec3 any_perpendicular(Vec3 n) {
    const double ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
    const Vec3 axis = ax <= ay && ax <= az ? Vec3{1, 0, 0} : ay <= az ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
    const Vec3 t = cross(n, axis);
    const double len = norm(t);
    return len > 0 ? (1.0 / len) * t : Vec3{1, 0, 0};
}

}  // namespace cpc
