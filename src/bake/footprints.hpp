// SPDX-License-Identifier: Apache-2.0
// Footprints: a flattened chart turned to its smallest bounding rectangle,
// and the texels it covers at a given scale, grown by the padding, as column
// spans for each quarter turn (the packing's view of a chart).  Texel rows
// count upwards from v = 0 here.
#pragma once

#include <cstdint>
#include <vector>

#include "bake/chart_geometry.hpp"
#include "bake/charts.hpp"

namespace cpc::bake {

// A chart turned and moved to the origin.
struct Shape {
    std::vector<Vec2> uv;  // corners, in surface units, with the bounding box at the origin
    std::vector<Vec2> outline;  // the ends of the chart's outline segments (outline()), in the same frame
    double width = 0, height = 0;
};

// The segments bounding the union of a chart's triangles, as pairs of corner
// indices: every edge but those met in the opposite direction by a triangle
// of positive area on its other side (the same two uv points: one vertex has
// one uv in a chart), both sides of which are covered.  The lowest and highest
// point of the chart within any strip lie on these (a minimum lies on the
// boundary), and they are a few of the triangles' edges.
std::vector<uint32_t> outline(const Chart& c);

// The direction of the smallest bounding rectangle of the chart's convex hull
// (rotating calipers over the hull's edges), the hull of its outline's
// `segments` (outline()): found once per chart, shared by its orientations.
Vec2 box_axis(const Chart& c, const std::vector<uint32_t>& segments);

// The chart turned so that `axis` (box_axis()) runs along u, then
// `extra_turn` radians more (counter-clockwise), and moved to the origin;
// `segments` its outline().
Shape orient(const Chart& c, const std::vector<uint32_t>& segments, Vec2 axis, double extra_turn);

// Texel coordinates of a corner at the given scale: half a texel in from the
// grid's corner so that no edge touches the grid's border.
Vec2 to_texels(const Vec2& uv, double scale);

// The same point in a grid turned `turns` quarter turns counter-clockwise;
// grid texel (x, y) goes to (h - 1 - y, x), so the coverage turns exactly.
Vec2 turn(Vec2 p, int turns, int width, int height);

// Free runs are classed by length: level k holds runs of at least
// run_length(k) rows, four levels per octave (1 to 8, then 10, 12, 14, 16,
// 20, ...), so that a column's class is within a quarter of its height.
constexpr int kRunLevels = 64;
inline long run_length(int k) {  // inline: the packing reads it for every column it fills
    if (k < 8) return k + 1;
    return (4L + (k - 8) % 4 + 1) << ((k - 8) / 4 + 1);
}

// The highest level whose runs are no longer than h rows.
int run_level(int h);

// The coverage grown by `padding` texels right and up, as column spans
// [bottom, top).  Two such footprints are disjoint exactly when their
// coverages are more than `padding` texels apart.
struct Footprint {
    int width = 0, top_max = 0;
    std::vector<int> bottom, top;  // bottom INT_MAX for an empty column
    // The non-empty columns, tallest first, each with its rows and the run
    // level of its height (run_level): the free run of that level it needs at
    // least (the packing's bound).  The tallest columns bound a spot best; kept
    // together so that the searches read them in order.
    struct Column {
        int x, bottom, top, level;
    };
    std::vector<Column> filled;
};

// A chart's coverage at one scale, as the footprints of its four quarter
// turns counter-clockwise (texel (x, y) of a w x h grid goes to (h - 1 - y, x)
// at each turn).  A turned grid's columns are the grid's columns or rows,
// so the four come from the extents of one grid's columns and rows.
struct Prints {
    int grid_width = 0, grid_height = 0;  // unturned
    Footprint turns[4];
};

Prints chart_prints(const Shape& shape, double scale, int padding);

}  // namespace cpc::bake
