// SPDX-License-Identifier: Apache-2.0
// Triangles onto a texel grid.  Texel (x, y) is the unit square
// [x, x+1] x [y, y+1] in pixel coordinates, row 0 at the top of the image
// (EXR and PNG order), so uv (0, 0) is the bottom-left corner.  Coverage is
// conservative: every texel the triangle touches is visited, not only those
// whose centre it contains, so no texel of a covered triangle stays empty.
#pragma once

#include <algorithm>
#include <cmath>

namespace cpc::bake {

struct Pixel {
    double x, y;
};

inline Pixel uv_to_pixel(double u, double v, int width, int height) {
    return {u * width, (1.0 - v) * height};
}

// Where a texel centre lies relative to a triangle: inside, or how far from
// it, with the barycentric coordinates of the nearest point of the triangle.
struct TexelHit {
    bool inside;
    double distance;  // 0 when inside
    double bary[3];
};

namespace detail {

inline double cross(Pixel a, Pixel b, Pixel c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Nearest point to p of the segment a + t (b - a), t in [0, 1].
inline double segment_parameter(Pixel a, Pixel b, Pixel p) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double len2 = dx * dx + dy * dy;
    if (!(len2 > 0)) return 0.0;
    return std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0);
}

// Whether the texel square at (x0, y0) lies wholly on the side of the line
// through a that normal n points to.
inline bool beyond(Pixel a, double nx, double ny, double x0, double y0) {
    const double lowest = std::min(0.0, nx) + std::min(0.0, ny);  // of n . (corner - (x0, y0))
    return nx * (x0 - a.x) + ny * (y0 - a.y) + lowest > 0;
}

// Separating-axis test of the texel square against the triangle along the
// normal of edge (a, b), oriented away from c (both ways when c is on the line).
inline bool separated_by_edge(Pixel a, Pixel b, Pixel c, double x0, double y0) {
    const double nx = b.y - a.y, ny = a.x - b.x;
    const double side = (c.x - a.x) * nx + (c.y - a.y) * ny;
    if (side > 0) return beyond(a, -nx, -ny, x0, y0);
    if (side < 0) return beyond(a, nx, ny, x0, y0);
    return beyond(a, nx, ny, x0, y0) || beyond(a, -nx, -ny, x0, y0);
}

}  // namespace detail

// The relation of point p to triangle t.
inline TexelHit locate(const Pixel t[3], Pixel p) {
    const double area = detail::cross(t[0], t[1], t[2]);
    if (area != 0) {
        const double b0 = detail::cross(p, t[1], t[2]) / area;
        const double b1 = detail::cross(t[0], p, t[2]) / area;
        const double b2 = 1.0 - b0 - b1;
        if (b0 >= 0 && b1 >= 0 && b2 >= 0) return {true, 0.0, {b0, b1, b2}};
    }
    TexelHit best{false, INFINITY, {1, 0, 0}};
    for (int e = 0; e < 3; ++e) {
        const int i = e, j = (e + 1) % 3;
        const double s = detail::segment_parameter(t[i], t[j], p);
        const double qx = t[i].x + s * (t[j].x - t[i].x), qy = t[i].y + s * (t[j].y - t[i].y);
        const double d = std::hypot(p.x - qx, p.y - qy);
        if (d < best.distance) {
            best.distance = d;
            best.bary[0] = best.bary[1] = best.bary[2] = 0;
            best.bary[i] = 1.0 - s;
            best.bary[j] = s;
        }
    }
    return best;
}

// Calls visit(x, y, hit) for every texel of the width x height grid whose
// square touches triangle t (pixel coordinates), hit relating its centre to t.
template <class Visit>
void rasterize_conservative(const Pixel t[3], int width, int height, Visit&& visit) {
    const double min_x = std::min({t[0].x, t[1].x, t[2].x}), max_x = std::max({t[0].x, t[1].x, t[2].x});
    const double min_y = std::min({t[0].y, t[1].y, t[2].y}), max_y = std::max({t[0].y, t[1].y, t[2].y});
    if (!(min_x <= max_x && min_y <= max_y)) return;  // NaN
    const int x_begin = std::max(0, int(std::floor(std::max(min_x, -1.0))));
    const int x_end = std::min(width - 1, int(std::floor(std::min(max_x, double(width)))));
    const int y_begin = std::max(0, int(std::floor(std::max(min_y, -1.0))));
    const int y_end = std::min(height - 1, int(std::floor(std::min(max_y, double(height)))));
    for (int y = y_begin; y <= y_end; ++y) {
        for (int x = x_begin; x <= x_end; ++x) {
            if (detail::separated_by_edge(t[0], t[1], t[2], x, y) ||
                detail::separated_by_edge(t[1], t[2], t[0], x, y) ||
                detail::separated_by_edge(t[2], t[0], t[1], x, y))
                continue;
            visit(x, y, locate(t, Pixel{x + 0.5, y + 0.5}));
        }
    }
}

}  // namespace cpc::bake
