// SPDX-License-Identifier: Apache-2.0
#include "bake/packing.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <string>
#include <utility>

#include "bake/chart_geometry.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {
namespace {

// ---------------------------------------------------------------------------
// Orientation: the chart turned to the smallest bounding rectangle of its
// convex hull (rotating calipers over the hull's edges), moved to the origin.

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
std::vector<uint32_t> outline(const Chart& c) {
    const uint32_t corners = uint32_t(c.uv.size());
    // One id per distinct uv point, in order of (u, v).
    std::vector<uint32_t> sorted(corners), point(corners);
    for (uint32_t i = 0; i < corners; ++i) sorted[i] = i;
    const auto less = [&](uint32_t a, uint32_t b) {
        return c.uv[a].x() != c.uv[b].x() ? c.uv[a].x() < c.uv[b].x() : c.uv[a].y() < c.uv[b].y();
    };
    std::sort(sorted.begin(), sorted.end(), [&](uint32_t a, uint32_t b) { return less(a, b) || (!less(b, a) && a < b); });
    for (uint32_t i = 0, id = 0; i < corners; ++i) {
        if (i > 0 && less(sorted[i - 1], sorted[i])) ++id;
        point[sorted[i]] = id;
    }
    struct Edge {
        uint64_t key;  // the unordered pair of points
        bool forward;  // from the lower point to the higher
        uint32_t corner;  // the edge from this corner to the next of its triangle
    };
    const auto next = [](uint32_t corner) { return corner - corner % 3 + (corner % 3 + 1) % 3; };
    std::vector<Edge> edges;
    std::vector<uint32_t> segments;
    edges.reserve(corners);
    for (uint32_t i = 0; i + 2 < corners; i += 3) {
        const bool covers = signed_area(c.uv[i], c.uv[i + 1], c.uv[i + 2]) > 0;
        for (uint32_t k = i; k < i + 3; ++k) {
            const uint32_t a = point[k], b = point[next(k)];
            if (covers)
                edges.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), a < b, k});
            else
                segments.insert(segments.end(), {k, next(k)});  // covers neither side
        }
    }
    std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) {
        return a.key != b.key ? a.key < b.key : a.forward != b.forward ? b.forward : a.corner < b.corner;
    });
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i, back = i;
        while (j < edges.size() && edges[j].key == edges[i].key) back += !edges[j++].forward;
        // [i, back) run backwards, [back, j) forwards: as many of each as pair up are inside.
        const std::size_t pairs = std::min(back - i, j - back);
        for (std::size_t k = i; k < j; ++k)
            if (k < back ? k - i >= pairs : k - back >= pairs) segments.insert(segments.end(), {edges[k].corner, next(edges[k].corner)});
        i = j;
    }
    return segments;
}

// `extra_turn` radians more (counter-clockwise) give the packer other
// orientations between the quarter turns: charts interlock better.
Shape orient(const Chart& c, const std::vector<uint32_t>& segments, double extra_turn) {
    const std::vector<Vec2> hull = convex_hull(c.uv);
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

// ---------------------------------------------------------------------------
// Packing: each chart's texel coverage, grown by the padding, dropped at the
// rotation and column where its top ends lowest.  Texel rows count upwards
// from v = 0 here.

// Texel coordinates of a corner at the given scale: half a texel in from the
// grid's corner so that no edge touches the grid's border.
Vec2 to_texels(const Vec2& uv, double scale) { return uv * scale + Vec2(0.5, 0.5); }

// The same point in a grid turned `turns` quarter turns counter-clockwise;
// grid texel (x, y) goes to (h - 1 - y, x), so the coverage turns exactly.
Vec2 turn(Vec2 p, int turns, int width, int height) {
    for (int i = 0; i < turns; ++i) {
        p = Vec2(height - p.y(), p.x());
        std::swap(width, height);
    }
    return p;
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

// Free runs are classed by length: level k holds runs of at least
// run_length(k) rows, four levels per octave (1 to 8, then 10, 12, 14, 16,
// 20, ...), so that a column's class is within a quarter of its height.
constexpr int kRunLevels = 64;

long run_length(int k) {
    if (k < 8) return k + 1;
    return (4L + (k - 8) % 4 + 1) << ((k - 8) / 4 + 1);
}

// The highest level whose runs are no longer than h rows.
int run_level(int h) {
    int k = 0;
    while (k + 1 < kRunLevels && run_length(k + 1) <= h) ++k;
    return k;
}

// The coverage grown by `padding` texels right and up, as column spans
// [bottom, top).  Two such footprints are disjoint exactly when their
// coverages are more than `padding` texels apart.
struct Footprint {
    int width = 0, top_max = 0;
    std::vector<int> bottom, top;  // bottom INT_MAX for an empty column
    // The non-empty columns, tallest first, each with its rows and the run
    // level of its height (run_level): the free run of that level it needs at
    // least (Columns::bound).  The tallest columns bound a spot best; kept
    // together so that the searches read them in order.
    struct Column {
        int x, bottom, top, level;
    };
    std::vector<Column> filled;
};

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
    for (int c = 0; c < f.width; ++c) {
        if (f.bottom[c] == INT_MAX) continue;
        f.top_max = std::max(f.top_max, f.top[c]);
        f.filled.push_back({c, f.bottom[c], f.top[c], run_level(f.top[c] - f.bottom[c])});
    }
    std::stable_sort(f.filled.begin(), f.filled.end(), [](const Footprint::Column& a, const Footprint::Column& b) {
        return a.top - a.bottom > b.top - b.bottom;
    });
    return f;
}

// A chart's coverage at one scale, as the footprints of its four quarter
// turns counter-clockwise (texel (x, y) of a w x h grid goes to (h - 1 - y, x)
// at each turn).  A turned grid's columns are the grid's columns or rows,
// so the four come from the extents of one grid's columns and rows.
struct Prints {
    int grid_width = 0, grid_height = 0;  // unturned
    Footprint turns[4];
};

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

struct Placement {
    int turns = 0, x = 0, y = 0;  // grid origin in atlas texels
    int grid_width = 0, grid_height = 0;  // unturned
};

// The rows taken in each column, as sorted disjoint spans [low, high): the
// footprints placed so far and the border below row `padding`.  A chart may
// land in any gap that holds it, not only on top of the others.  For each
// column and level k, the row where its lowest free run of run_length(k) rows
// or more starts: a footprint column needing h rows cannot sit lower than
// that of level run_level(h), which bounds a spot from below at one look-up
// per column, before the exact fit's search of the spans.
class Columns {
public:
    Columns(int resolution, int padding)
        : resolution_(resolution), levels_(level_count(resolution)),
          taken_(resolution, std::vector<Span>{{0, padding}}), runs_(std::size_t(levels_) * resolution, padding) {}

    // Below which row the footprint's tallest column cannot sit with the
    // footprint's left column at from + i * step, for i in [0, count).
    void first_bound(const Footprint& f, int from, int count, int step, std::vector<int>& bound) const {
        bound.resize(count);
        const Footprint::Column& c = f.filled[0];
        const int* run = &runs_[std::size_t(std::min(c.level, levels_ - 1)) * resolution_ + from + c.x];
        for (int i = 0; i < count; ++i) bound[i] = run[i * step] - c.bottom;
    }

    // Below which row the footprint cannot sit with its left column at x, or
    // INT_MAX as soon as that reaches `ceiling`.
    int bound(const Footprint& f, int x, int ceiling) const {
        int low = INT_MIN;
        for (const Footprint::Column& c : f.filled) {
            const int row = runs_[std::size_t(std::min(c.level, levels_ - 1)) * resolution_ + x + c.x] - c.bottom;
            if (row > low && (low = row) >= ceiling) return INT_MAX;
        }
        return low;
    }

    // The lowest row, from `start` up, at which the footprint fits with its
    // left column at x, or INT_MAX when it does not fit with its top below `limit`.
    int lowest_fit(const Footprint& f, int x, int start, int limit) const {
        int y = start, passed = 0;
        std::size_t j = 0;
        const std::size_t n = f.filled.size();
        if (y + f.top_max >= limit) return INT_MAX;
        while (passed < int(n)) {
            const Footprint::Column& c = f.filled[j];
            const int low = y + c.bottom, high = y + c.top;
            const std::vector<Span>& spans = taken_[x + c.x];
            const auto hit = std::upper_bound(spans.begin(), spans.end(), low,
                                              [](int row, const Span& s) { return row < s.high; });
            if (hit != spans.end() && hit->low < high) {
                y = hit->high - c.bottom;  // the lowest row clearing this span
                if (y + f.top_max >= limit) return INT_MAX;
                passed = 0;
                continue;  // the same column again: the next span may block too
            }
            ++passed;
            j = j + 1 == n ? 0 : j + 1;
        }
        return y;
    }

    void place(const Footprint& f, int x, int y) {
        for (const Footprint::Column& c : f.filled) {
            insert(taken_[x + c.x], {y + c.bottom, y + c.top});
            refresh(x + c.x);
        }
    }

    int resolution() const { return resolution_; }

private:
    struct Span {
        int low, high;
    };

    // Levels up to the first longer than the square's side: footprints taller never fit.
    static int level_count(int resolution) { return run_level(resolution) + 2; }

    static void insert(std::vector<Span>& spans, Span s) {
        auto first = std::lower_bound(spans.begin(), spans.end(), s.low,
                                      [](const Span& t, int row) { return t.high < row; });
        auto last = first;
        while (last != spans.end() && last->low <= s.high) {
            s.low = std::min(s.low, last->low);
            s.high = std::max(s.high, last->high);
            ++last;
        }
        first = spans.erase(first, last);
        spans.insert(first, s);
    }

    // The free runs of column x from the bottom: the first of each level's length.
    void refresh(int x) {
        const std::vector<Span>& spans = taken_[x];
        int k = 0;
        for (std::size_t i = 0; i < spans.size() && k < levels_; ++i) {
            const int bottom = spans[i].high;
            const long length = i + 1 < spans.size() ? long(spans[i + 1].low) - bottom : LONG_MAX;
            for (; k < levels_ && length >= run_length(k); ++k) runs_[std::size_t(k) * resolution_ + x] = bottom;
        }
    }

    int resolution_, levels_;
    std::vector<std::vector<Span>> taken_;
    std::vector<int> runs_;  // level k of column x at k * resolution + x
};

// Where a chart goes: the lowest top over its turns and columns, the first
// (turn, column) among equals.
struct Spot {
    int top = INT_MAX, turns = -1, x = 0, y = 0;
    bool before(int t, int turn, int column) const {
        return top != t ? top < t : turns != turn ? turns < turn : x < column;
    }
};

// The smallest box, and the same turned by a third and two thirds of a
// quarter turn (three rather than two: the bunny 70.3% rather than 70.7%,
// the camel head 70.4% rather than 68.3%).
constexpr int kOrientations = 3;
constexpr int kTurns = 4 * kOrientations;
constexpr int kUsualTrials = 8;     // packings fit_scale tries when the first fits

constexpr int kCoarseSteps = 16;    // the first pass tries a column every 1/16 of the footprint's width

// Columns from, from + step, ... below `to` of one turn.
struct Window {
    int from = 0, to = 0, step = 1;
};

// The spot of each turn's window columns that beats `best`, each column
// bounded from below first (Columns::bound) and fitted exactly only where
// the bound could beat the best spot so far; each turn's lowest first bound
// is fitted first, so that the bound prunes from the start.
void search(const Columns& columns, const Footprint* const prints[kTurns], const Window windows[kTurns],
            std::vector<int>& first, Spot& best) {
    for (int turns = 0; turns < kTurns; ++turns) {
        const Footprint& f = *prints[turns];
        const Window& w = windows[turns];
        if (w.to <= w.from || f.filled.empty()) continue;
        const int count = (w.to - w.from + w.step - 1) / w.step;
        columns.first_bound(f, w.from, count, w.step, first);
        const auto attempt = [&](int i) {
            const int x = w.from + i * w.step;
            // Equal tops win only from earlier turns or columns.
            const int limit = best.top == INT_MAX ? INT_MAX : best.before(best.top, turns, x) ? best.top : best.top + 1;
            if (limit != INT_MAX && first[i] >= limit - f.top_max) return;
            const int low = columns.bound(f, x, limit == INT_MAX ? INT_MAX : limit - f.top_max);
            if (low == INT_MAX) return;
            const int y = columns.lowest_fit(f, x, std::max(0, low), limit);
            if (y != INT_MAX) best = {y + f.top_max, turns, x, y};
        };
        attempt(int(std::min_element(first.begin(), first.begin() + count) - first.begin()));
        for (int i = 0; i < count; ++i) attempt(i);
    }
}

// A coarse pass over every turn's columns, then every column around the
// best coarse spot of each turn that could still win.
Spot best_spot(const Columns& columns, const Footprint* const prints[kTurns], int padding, std::vector<int>& bound) {
    Window coarse[kTurns], fine[kTurns];
    for (int turns = 0; turns < kTurns; ++turns)
        coarse[turns] = {padding, columns.resolution() - prints[turns]->width + 1,
                         std::max(1, prints[turns]->width / kCoarseSteps)};
    Spot best;
    search(columns, prints, coarse, bound, best);
    if (best.turns < 0) return best;
    const Window& c = coarse[best.turns];
    fine[best.turns] = {std::max(c.from, best.x - c.step + 1), std::min(c.to, best.x + c.step), 1};
    search(columns, prints, fine, bound, best);
    return best;
}

// Every chart's footprints at `scale` texels per surface unit: they do not
// depend on where the others go, so they are found at once on all threads.
std::vector<Prints> all_prints(const std::vector<Shape>& shapes, double scale, int padding, int threads) {
    std::vector<Prints> prints(shapes.size());  // chart c's orientation o at kOrientations * c + o
    run_chunks(shapes.size(), threads, ProgressFn(), [&]() {
        return [&](std::size_t c) { prints[c] = chart_prints(shapes[c], scale, padding); };
    });
    return prints;
}

// Packs all charts in `order` into a strip as wide as the square and
// unbounded upwards; returns the rows used.
int pack(const std::vector<Prints>& prints, const std::vector<uint32_t>& order, int resolution, int padding,
         const Phase& phase, std::vector<Placement>& placements) {
    Columns columns(resolution, padding);
    std::vector<int> bound;
    placements.assign(prints.size() / kOrientations, Placement{});
    int height = padding;
    for (std::size_t i = 0; i < order.size(); ++i) {
        phase.every(i, order.size(), 1);
        const uint32_t c = order[i];
        Placement& p = placements[c];
        const Footprint* turns[kTurns];
        for (int t = 0; t < kTurns; ++t) turns[t] = &prints[kOrientations * c + t / 4].turns[t % 4];
        const Spot spot = best_spot(columns, turns, padding, bound);
        if (spot.turns < 0) return INT_MAX;  // wider than the square at any turn
        columns.place(*turns[spot.turns], spot.x, spot.y);
        p.grid_width = prints[kOrientations * c + spot.turns / 4].grid_width;
        p.grid_height = prints[kOrientations * c + spot.turns / 4].grid_height;
        p.turns = spot.turns;
        p.x = spot.x;
        p.y = spot.y;
        height = std::max(height, spot.top);
    }
    return height;
}

// The largest scale (texels per surface unit) found at which the charts fit
// the square: a few steps of the used strip height's square-root law (the
// packed area grows with the square of the scale), then bisection.
double fit_scale(const std::vector<Shape>& shapes, const std::vector<uint32_t>& order, double area,
                 const AtlasOptions& o, const Phase& phase, std::vector<Placement>& placements) {
    const double full = o.resolution / std::sqrt(area);  // every texel covered: an upper bound
    double lo = 0, hi = full, scale = 0.75 * full;
    std::vector<Placement> trial;
    int attempts = 0;
    const auto attempt = [&](double s) {
        // Eight trials as a rule (three steps and five bisections); any more
        // report the phase's end, so that the fractions never go back.
        const int slot = std::min(attempts++, kUsualTrials);
        const Phase share = phase.part(double(slot) / kUsualTrials, double(std::min(slot + 1, kUsualTrials)) / kUsualTrials);
        const std::vector<Prints> prints = all_prints(shapes, s, o.padding, resolve_threads(o.threads));
        const int used = pack(prints, order, o.resolution, o.padding, share, trial);
        if (used <= o.resolution) {
            if (s > lo) lo = s, placements = trial;
        } else {
            hi = std::min(hi, s);
        }
        return used;
    };
    for (int i = 0; i < 3; ++i) {
        const int used = attempt(scale);
        double next = used == INT_MAX ? 0.5 * scale : scale * std::sqrt(double(o.resolution) / used);
        if (lo > 0 && !(next > lo && next < hi)) next = std::sqrt(lo * hi);
        scale = next;
    }
    for (int i = 0; i < 40 && lo == 0; ++i) attempt(scale *= 0.7);
    if (lo == 0)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas: " + std::to_string(shapes.size() / kOrientations) +
                                              " charts do not fit a " + std::to_string(o.resolution) +
                                              "-texel square with padding " + std::to_string(o.padding));
    // The used height is not monotonic in the scale; every fitting try counts.
    for (int i = 0; i < 5; ++i) attempt(std::sqrt(lo * hi));
    return lo;
}

}  // namespace

void pack_charts(const std::vector<Chart>& charts, const AtlasOptions& options, std::vector<double>& corner_uvs,
                 std::vector<uint32_t>& triangle_chart, const Phase& phase) {
    std::vector<Shape> shapes;
    shapes.reserve(charts.size());
    double area = 0;
    for (const Chart& c : charts) {
        const std::vector<uint32_t> segments = outline(c);
        for (int o = 0; o < kOrientations; ++o) shapes.push_back(orient(c, segments, o * M_PI / 2 / kOrientations));
        area += c.area;
    }
    if (!(area > 0)) area = 1;  // only point charts: any scale packs them
    // Largest first, by the chart's area, so that small charts fill the gaps
    // the large ones leave (by the area rather than the bounding box's longer
    // side or area: on the bunny and the camel head 1 to 4 points more of
    // the square's texels covered).
    std::vector<uint32_t> order(charts.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return charts[a].area > charts[b].area; });
    std::vector<Placement> placements;
    const double scale = fit_scale(shapes, order, area, options, phase, placements);

    const double texel = 1.0 / options.resolution;
    for (uint32_t c = 0; c < charts.size(); ++c) {
        const Placement& p = placements[c];
        for (std::size_t i = 0; i < charts[c].faces.size(); ++i) {
            const uint32_t t = charts[c].faces[i];
            triangle_chart[t] = c;
            for (int k = 0; k < 3; ++k) {
                const Shape& shape = shapes[kOrientations * c + p.turns / 4];
                const Vec2 q = turn(to_texels(shape.uv[3 * i + k], scale), p.turns % 4, p.grid_width, p.grid_height);
                corner_uvs[6 * t + 2 * k] = std::clamp((p.x + q.x()) * texel, 0.0, 1.0);
                corner_uvs[6 * t + 2 * k + 1] = std::clamp((p.y + q.y()) * texel, 0.0, 1.0);
            }
        }
    }
}

}  // namespace cpc::bake
