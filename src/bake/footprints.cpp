// SPDX-License-Identifier: Apache-2.0
#include "bake/footprints.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "bake/key_ids.hpp"

namespace cpc::bake {
namespace {

// A uv point's hash, the same for either sign of zero (equal points, equal hashes).
std::size_t point_hash(const Vec2& p) {
    const double x = p.x() + 0.0, y = p.y() + 0.0;  // -0 + 0 is +0
    uint64_t bx, by;
    std::memcpy(&bx, &x, sizeof bx);
    std::memcpy(&by, &y, sizeof by);
    return std::size_t(mix_bits(bx ^ mix_bits(by)));
}

std::vector<Vec2> convex_hull(std::vector<Vec2> p) {
    std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
        return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
    });
    p.erase(std::unique(p.begin(), p.end()), p.end());
    if (p.size() < 3) return p;
    std::vector<Vec2> hull(2 * p.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        while (k >= 2 && signed_area(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
        hull[k++] = p[i];
    }
    for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
        while (k >= lower && signed_area(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
        hull[k++] = p[i];
    }
    hull.resize(k - 1);
    return hull;
}



// For each strip [s, s + 1] of the first coordinate crossed by the segment
// from (a0, b0) to (a1, b1), widens [low[s], high[s]] to the texels of the
// second coordinate that the segment touches within the strip: its extent
// there is that of its ends in the strip.  Over a chart's outline, these are
// the chart's column extents (all the packing needs), at a few operations per
// strip rather than a test per texel.
void widen_strips(double a0, double b0, double a1, double b1, std::vector<int>& low, std::vector<int>& high) {
    if (a1 < a0) std::swap(a0, a1), std::swap(b0, b1);
    const double slope = a1 > a0 ? (b1 - b0) / (a1 - a0) : 0.0;
    const int strips = int(low.size());
    const int first = std::max(0, int(a0)), last = std::min(strips - 1, int(a1));
    for (int s = first; s <= last; ++s) {
        const double from = std::max(double(s), a0), to = std::min(double(s + 1), a1);
        double lo = b0 + (from - a0) * slope, hi = b0 + (to - a0) * slope;
        if (a1 == a0) lo = b0, hi = b1;  // along the strip: both ends
        if (hi < lo) std::swap(lo, hi);
        // Truncation is the floor here: texel coordinates are positive (to_texels),
        // up to rounding, and the caller clamps to the grid.
        low[s] = std::min(low[s], int(lo));
        high[s] = std::max(high[s], int(hi));
    }
}

// The rows each column of a chart's texel grid touches, [low, high] (high -1
// for an empty column), and the columns each row touches.
struct Extents {
    int width = 0, height = 0;
    std::vector<int> column_low, column_high, row_low, row_high;
};

Extents extents(const Shape& shape, double scale) {
    Extents e;
    e.width = int(std::floor(shape.width * scale + 0.5)) + 1;
    e.height = int(std::floor(shape.height * scale + 0.5)) + 1;
    e.column_low.assign(e.width, INT_MAX), e.column_high.assign(e.width, -1);
    e.row_low.assign(e.height, INT_MAX), e.row_high.assign(e.height, -1);
    for (std::size_t i = 0; i < shape.outline.size(); i += 2) {
        const Vec2 p = to_texels(shape.outline[i], scale), q = to_texels(shape.outline[i + 1], scale);
        widen_strips(p.x(), p.y(), q.x(), q.y(), e.column_low, e.column_high);
        widen_strips(p.y(), p.x(), q.y(), q.x(), e.row_low, e.row_high);
    }
    const auto clamp_to = [](std::vector<int>& low, std::vector<int>& high, int size) {
        for (std::size_t s = 0; s < low.size(); ++s)
            if (high[s] >= 0) low[s] = std::max(low[s], 0), high[s] = std::min(high[s], size - 1);
    };
    clamp_to(e.column_low, e.column_high, e.height);
    clamp_to(e.row_low, e.row_high, e.width);
    return e;
}



// The footprint of a grid whose column x holds rows [low[x], high[x]]
// (high -1 for an empty column).
Footprint footprint(const std::vector<int>& low, const std::vector<int>& high, int padding) {
    const int width = int(low.size());
    Footprint f;
    f.width = width + padding;
    f.bottom.assign(f.width, INT_MAX);
    f.top.assign(f.width, INT_MIN);
    for (int x = 0; x < width; ++x) {
        if (high[x] < 0) continue;
        for (int c = x; c <= x + padding; ++c) {
            f.bottom[c] = std::min(f.bottom[c], low[x]);
            f.top[c] = std::max(f.top[c], high[x] + padding + 1);
        }
    }
    // Tallest first, columns of one height left to right: a counting sort by height.
    int tallest = 0;
    for (int c = 0; c < f.width; ++c)
        if (f.bottom[c] != INT_MAX) tallest = std::max(tallest, f.top[c] - f.bottom[c]);
    std::vector<int> start(std::size_t(tallest) + 2, 0);
    for (int c = 0; c < f.width; ++c)
        if (f.bottom[c] != INT_MAX) ++start[std::size_t(tallest - (f.top[c] - f.bottom[c])) + 1];
    for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    f.filled.resize(std::size_t(start.back()));
    for (int c = 0; c < f.width; ++c) {
        if (f.bottom[c] == INT_MAX) continue;
        const int h = f.top[c] - f.bottom[c];
        f.top_max = std::max(f.top_max, f.top[c]);
        f.filled[std::size_t(start[std::size_t(tallest - h)]++)] = {c, f.bottom[c], f.top[c], run_level(h)};
    }
    return f;
}

}  // namespace

std::vector<uint32_t> outline(const Chart& c) {
    const uint32_t corners = uint32_t(c.uv.size());
    // One id per distinct uv point (either zero's sign alike), and the
    // covering triangles' edges by their two points, with the count forward
    // (from the lower point to the higher) less the count back: both found
    // in open-addressed tables in one pass, where sorting the corners and
    // the edges cost the packing a quarter of its time on large meshes.
    std::vector<uint32_t> point(corners);
    {
        const std::size_t size = slot_count(corners);
        std::vector<uint32_t> first(size, kNone);  // a corner holding the slot's point
        uint32_t ids = 0;
        for (uint32_t i = 0; i < corners; ++i) {
            const Vec2& p = c.uv[i];
            for (std::size_t s = point_hash(p) & (size - 1);; s = (s + 1) & (size - 1)) {
                if (first[s] == kNone) {
                    first[s] = i, point[i] = ids++;
                    break;
                }
                const Vec2& q = c.uv[first[s]];
                if (q.x() == p.x() && q.y() == p.y()) {
                    point[i] = point[first[s]];
                    break;
                }
            }
        }
    }
    struct Edge {
        int net = 0;  // forward less back
        uint32_t corner[2] = {kNone, kNone};  // one edge back, one forward: from this corner to the next
    };
    const auto next = [](uint32_t corner) { return corner - corner % 3 + (corner % 3 + 1) % 3; };
    KeyIds ids(corners / 2 + 1);  // most edges are met twice
    std::vector<Edge> edges;
    std::vector<uint32_t> segments;
    for (uint32_t i = 0; i + 2 < corners; i += 3) {
        const bool covers = signed_area(c.uv[i], c.uv[i + 1], c.uv[i + 2]) > 0;
        for (uint32_t k = i; k < i + 3; ++k) {
            const uint32_t a = point[k], b = point[next(k)];
            if (!covers) {
                segments.insert(segments.end(), {k, next(k)});  // covers neither side
                continue;
            }
            const auto [id, fresh] = ids.insert((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
            if (fresh) edges.emplace_back();
            Edge& e = edges[id];
            e.net += a < b ? 1 : -1;
            if (e.corner[a < b] == kNone) e.corner[a < b] = k;
        }
    }
    // Edges met as often in each direction are inside; the rest bound the
    // union, as many times as one direction outnumbers the other.  All the
    // edges of one key join the same two points, so which corner stands for
    // them changes no segment's ends.
    for (const Edge& e : edges) {
        const uint32_t corner = e.corner[e.net > 0];
        for (int n = 0; n < std::abs(e.net); ++n) segments.insert(segments.end(), {corner, next(corner)});
    }
    return segments;
}

Vec2 box_axis(const Chart& c, const std::vector<uint32_t>& segments) {
    // The hull's corners are the outline's: a corner of the hull has its
    // triangles on one side, so the edges at it bound the union.
    std::vector<Vec2> ends;
    ends.reserve(segments.size());
    for (uint32_t corner : segments) ends.push_back(c.uv[corner]);
    const std::vector<Vec2> hull = convex_hull(segments.empty() ? c.uv : std::move(ends));
    Vec2 axis(1, 0);
    double best = INFINITY;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const Vec2 e = hull[(i + 1) % hull.size()] - hull[i];
        if (!(e.norm() > 0)) continue;
        const Vec2 d = e.normalized(), n(-d.y(), d.x());
        double lo_d = INFINITY, hi_d = -INFINITY, lo_n = INFINITY, hi_n = -INFINITY;
        for (const Vec2& p : hull) {
            lo_d = std::min(lo_d, p.dot(d)), hi_d = std::max(hi_d, p.dot(d));
            lo_n = std::min(lo_n, p.dot(n)), hi_n = std::max(hi_n, p.dot(n));
        }
        const double area = (hi_d - lo_d) * (hi_n - lo_n);
        if (area < best) best = area, axis = d;
    }
    return axis;
}

Shape orient(const Chart& c, const std::vector<uint32_t>& segments, Vec2 axis, double extra_turn) {
    axis = Vec2(axis.x() * std::cos(extra_turn) - axis.y() * std::sin(extra_turn),
                axis.x() * std::sin(extra_turn) + axis.y() * std::cos(extra_turn));
    const Vec2 normal(-axis.y(), axis.x());
    Shape s;
    s.uv.reserve(c.uv.size());
    Vec2 lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    for (const Vec2& p : c.uv) {
        const Vec2 r(p.dot(axis), p.dot(normal));  // a rotation: the chart keeps its orientation
        s.uv.push_back(r);
        lo = lo.cwiseMin(r), hi = hi.cwiseMax(r);
    }
    for (Vec2& p : s.uv) p -= lo;
    s.outline.reserve(segments.size());
    for (uint32_t corner : segments) s.outline.push_back(s.uv[corner]);
    s.width = hi.x() - lo.x();
    s.height = hi.y() - lo.y();
    return s;
}

Vec2 to_texels(const Vec2& uv, double scale) { return uv * scale + Vec2(0.5, 0.5); }

Vec2 turn(Vec2 p, int turns, int width, int height) {
    for (int i = 0; i < turns; ++i) {
        p = Vec2(height - p.y(), p.x());
        std::swap(width, height);
    }
    return p;
}

int run_level(int h) {
    // Looked up for every column of every footprint: a table for the usual heights.
    static const std::vector<uint8_t> table = [] {
        std::vector<uint8_t> levels(std::size_t(1) << 17);
        int k = 0;
        for (std::size_t i = 0; i < levels.size(); ++i) {
            while (k + 1 < kRunLevels && run_length(k + 1) <= long(i)) ++k;
            levels[i] = uint8_t(k);
        }
        return levels;
    }();
    if (h >= 0 && std::size_t(h) < table.size()) return table[std::size_t(h)];
    int k = 0;
    while (k + 1 < kRunLevels && run_length(k + 1) <= h) ++k;
    return k;
}

Prints chart_prints(const Shape& shape, double scale, int padding) {
    Extents e = extents(shape, scale);
    const int w = e.width, h = e.height;
    std::vector<int>&column_low = e.column_low, &column_high = e.column_high, &row_low = e.row_low,
    &row_high = e.row_high;
    // Extents of the turned grids' columns: 1 turn, column h-1-y holds row y's
    // x; 2 turns, column w-1-x holds rows h-1-y of column x; 3 turns, column y
    // holds rows w-1-x of row y.
    std::vector<int> low1(h), high1(h), low2(w), high2(w), low3(h), high3(h);
    for (int c = 0; c < h; ++c) {
        const int y = h - 1 - c;
        low1[c] = row_low[y], high1[c] = row_high[y];
        const bool empty = row_high[c] < 0;
        low3[c] = empty ? INT_MAX : w - 1 - row_high[c], high3[c] = empty ? -1 : w - 1 - row_low[c];
    }
    for (int c = 0; c < w; ++c) {
        const int x = w - 1 - c;
        const bool empty = column_high[x] < 0;
        low2[c] = empty ? INT_MAX : h - 1 - column_high[x], high2[c] = empty ? -1 : h - 1 - column_low[x];
    }
    Prints p;
    p.grid_width = w;
    p.grid_height = h;
    p.turns[0] = footprint(column_low, column_high, padding);
    p.turns[1] = footprint(low1, high1, padding);
    p.turns[2] = footprint(low2, high2, padding);
    p.turns[3] = footprint(low3, high3, padding);
    return p;
}

}  // namespace cpc::bake
