// SPDX-License-Identifier: Apache-2.0
// Triangles onto a texel grid.  Texel (x, y) is the unit square
// [x, x+1] x [y, y+1] in pixel coordinates, row 0 at the top of the image
// (EXR and PNG order), so uv (0, 0) is the bottom-left corner.  Coverage is
// conservative: every texel the triangle touches is visited, not only those
// whose centre it contains, so no texel of a covered triangle stays empty.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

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
        // Squared distances compare alike; one root at the end (hypot is slow).
        const double d = (p.x - qx) * (p.x - qx) + (p.y - qy) * (p.y - qy);
        if (d < best.distance) {
            best.distance = d;
            best.bary[0] = best.bary[1] = best.bary[2] = 0;
            best.bary[i] = 1.0 - s;
            best.bary[j] = s;
        }
    }
    best.distance = std::sqrt(best.distance);
    return best;
}

namespace detail {

// The extent in x of triangle t within the row strip y0 <= y <= y0 + 1: the
// strip's part of the triangle is convex, so it is the extent of the edges'
// parts, each a segment whose ends in the strip give its extent.  False when
// the triangle misses the strip.
inline bool row_extent(const Pixel t[3], double y0, double& lo, double& hi) {
    lo = INFINITY, hi = -INFINITY;
    for (int e = 0; e < 3; ++e) {
        const Pixel a = t[e], b = t[e == 2 ? 0 : e + 1];
        const double from = std::max(y0, std::min(a.y, b.y)), to = std::min(y0 + 1, std::max(a.y, b.y));
        if (!(from <= to)) continue;
        if (a.y == b.y) {
            lo = std::min({lo, a.x, b.x}), hi = std::max({hi, a.x, b.x});
            continue;
        }
        const double slope = (b.x - a.x) / (b.y - a.y);
        const double x0 = a.x + (from - a.y) * slope, x1 = a.x + (to - a.y) * slope;
        lo = std::min({lo, x0, x1}), hi = std::max({hi, x0, x1});
    }
    return lo <= hi;
}

}  // namespace detail

// Calls visit(x, y) for every texel of rows [row_begin, row_end) of a grid
// `width` texels wide whose square touches triangle t (pixel coordinates), row
// by row: a texel of a row touches the triangle exactly when its columns meet
// the triangle's extent within the row.  As a triangle's bounding box does,
// a texel meeting the triangle only along its lower or left side is left out.
template <class Visit>
void touched_rows(const Pixel t[3], int width, int row_begin, int row_end, Visit&& visit) {
    const double min_y = std::min({t[0].y, t[1].y, t[2].y}), max_y = std::max({t[0].y, t[1].y, t[2].y});
    const double min_x = std::min({t[0].x, t[1].x, t[2].x}), max_x = std::max({t[0].x, t[1].x, t[2].x});
    if (!(min_x <= max_x && min_y <= max_y)) return;  // NaN
    const int y_begin = std::max(row_begin, int(std::floor(std::max(min_y, -1.0))));
    const int y_end = std::min(row_end - 1, int(std::floor(std::min(max_y, double(row_end)))));
    for (int y = y_begin; y <= y_end; ++y) {
        double lo, hi;
        if (!detail::row_extent(t, y, lo, hi)) continue;
        const int x_begin = std::max(0, int(std::floor(std::max(lo, -1.0))));
        const int x_end = std::min(width - 1, int(std::floor(std::min(hi, double(width)))));
        for (int x = x_begin; x <= x_end; ++x) visit(x, y);
    }
}

// Calls visit(x, y, hit) for every texel of the width x height grid whose
// square touches triangle t (pixel coordinates), hit relating its centre to t.
template <class Visit>
void rasterize_conservative(const Pixel t[3], int width, int height, Visit&& visit) {
    touched_rows(t, width, 0, height, [&](int x, int y) { visit(x, y, locate(t, Pixel{x + 0.5, y + 0.5})); });
}

// The triangles whose texels may fall in each band of `rows` rows of a grid
// `height` texels high: band b's at triangles[offsets[b], offsets[b + 1]),
// in index order, so that a band's texels can be rasterised on their own
// with the same ties as the whole grid.
struct Bands {
    int rows = 1;
    std::vector<uint32_t> offsets, triangles;
};

inline Bands band_triangles(const std::vector<double>& corner_uvs, int width, int height, int rows) {
    Bands b;
    b.rows = rows;
    const int count = (height + rows - 1) / rows;
    const std::size_t triangles = corner_uvs.size() / 6;
    const auto span = [&](std::size_t t, int& first, int& last) {
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 3; ++k) {
            const double y = uv_to_pixel(corner_uvs[6 * t + 2 * k], corner_uvs[6 * t + 2 * k + 1], width, height).y;
            lo = std::min(lo, y), hi = std::max(hi, y);
        }
        if (!(lo <= hi)) return false;  // NaN
        first = std::clamp(int(std::floor(std::max(lo, -1.0))), 0, height - 1) / rows;
        last = std::clamp(int(std::floor(std::min(hi, double(height)))), 0, height - 1) / rows;
        return true;
    };
    b.offsets.assign(count + 1, 0);
    for (std::size_t t = 0; t < triangles; ++t) {
        int first, last;
        if (span(t, first, last))
            for (int i = first; i <= last; ++i) ++b.offsets[i + 1];
    }
    for (int i = 0; i < count; ++i) b.offsets[i + 1] += b.offsets[i];
    b.triangles.resize(b.offsets[count]);
    std::vector<uint32_t> fill(b.offsets.begin(), b.offsets.end() - 1);
    for (std::size_t t = 0; t < triangles; ++t) {
        int first, last;
        if (span(t, first, last))
            for (int i = first; i <= last; ++i) b.triangles[fill[i]++] = uint32_t(t);
    }
    return b;
}

}  // namespace cpc::bake
