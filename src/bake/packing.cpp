// SPDX-License-Identifier: Apache-2.0
#include "bake/packing.hpp"

#include <algorithm>
#include <array>
#include <atomic>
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
    double width = 0, height = 0;
};

// `extra_turn` radians more (counter-clockwise) give the packer a second
// orientation between the quarter turns: charts interlock better.
Shape orient(const Chart& c, double extra_turn) {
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
    s.width = hi.x() - lo.x();
    s.height = hi.y() - lo.y();
    return s;
}

// ---------------------------------------------------------------------------
// Packing: each chart's texel coverage, grown by the padding, dropped onto a
// skyline at the rotation and column where its top ends lowest.  Texel rows
// count upwards from v = 0 here.

struct Grid {
    int width = 0, height = 0;
    std::vector<uint8_t> cells;  // row-major, row 0 at the bottom
    uint8_t at(int x, int y) const { return cells[std::size_t(y) * width + x]; }
};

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

Grid coverage(const Shape& shape, double scale) {
    Grid g;
    g.width = int(std::floor(shape.width * scale + 0.5)) + 1;
    g.height = int(std::floor(shape.height * scale + 0.5)) + 1;
    g.cells.assign(std::size_t(g.width) * g.height, 0);
    for (std::size_t i = 0; i < shape.uv.size(); i += 3) {
        Pixel t[3];
        for (int k = 0; k < 3; ++k) {
            const Vec2 p = to_texels(shape.uv[i + k], scale);
            t[k] = {p.x(), p.y()};
        }
        touched_texels(t, g.width, g.height, [&](int x, int y) { g.cells[std::size_t(y) * g.width + x] = 1; });
    }
    return g;
}

// The coverage grown by `padding` texels right and up, as column spans
// [bottom, top).  Two such footprints are disjoint exactly when their
// coverages are more than `padding` texels apart.
struct Footprint {
    int width = 0, top_max = 0;
    std::vector<int> bottom, top;  // bottom INT_MAX for an empty column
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
    for (int c = 0; c < f.width; ++c) f.top_max = std::max(f.top_max, f.top[c]);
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
    const Grid g = coverage(shape, scale);
    const int w = g.width, h = g.height;
    std::vector<int> column_low(w, INT_MAX), column_high(w, -1), row_low(h, INT_MAX), row_high(h, -1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (g.at(x, y)) {
                column_low[x] = std::min(column_low[x], y), column_high[x] = std::max(column_high[x], y);
                row_low[y] = std::min(row_low[y], x), row_high[y] = std::max(row_high[y], x);
            }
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
// land in any gap that holds it, not only on top of the others.
class Columns {
public:
    Columns(int resolution, int padding)
        : resolution_(resolution), taken_(resolution, std::vector<Span>{{0, padding}}) {}

    // The lowest row at which the footprint fits with its left column at x,
    // or INT_MAX when it does not fit with its top below `limit`.
    int lowest_fit(const Footprint& f, int x, int limit) const {
        int y = 0, passed = 0, c = 0;
        while (passed < f.width) {
            if (f.bottom[c] != INT_MAX) {
                const int low = y + f.bottom[c], high = y + f.top[c];
                const std::vector<Span>& spans = taken_[x + c];
                const auto hit = std::upper_bound(spans.begin(), spans.end(), low,
                                                  [](int row, const Span& s) { return row < s.high; });
                if (hit != spans.end() && hit->low < high) {
                    y = hit->high - f.bottom[c];  // the lowest row clearing this span
                    if (y + f.top_max >= limit) return INT_MAX;
                    passed = 0;
                    continue;  // the same column again: the next span may block too
                }
            }
            ++passed;
            c = c + 1 == f.width ? 0 : c + 1;
        }
        return y;
    }

    void place(const Footprint& f, int x, int y) {
        for (int c = 0; c < f.width; ++c)
            if (f.bottom[c] != INT_MAX) insert(taken_[x + c], {y + f.bottom[c], y + f.top[c]});
    }

    int resolution() const { return resolution_; }

private:
    struct Span {
        int low, high;
    };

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

    int resolution_;
    std::vector<std::vector<Span>> taken_;
};

// Where a chart goes: the lowest top over its four turns and the columns
// searched, the first (turn, column) among equals.
struct Spot {
    int top = INT_MAX, turns = -1, x = 0, y = 0;
};

// Columns from, from + step, ... below `to` of one turn.
struct Window {
    int from = 0, to = 0, step = 1;
};

constexpr int kSegments = 8;        // pieces of each turn's window searched as separate tasks
// Narrower footprints are searched on one thread: their coarse pass costs
// about the same at any width and their fine pass is short, less than
// starting, waiting for and joining threads (which on a busy machine made
// two threads slower than one on the bunny).
constexpr int kParallelWidth = 512;
constexpr int kOrientations = 2;    // the smallest box, and the same turned by an eighth of a turn
constexpr int kTurns = 4 * kOrientations;
constexpr int kUsualTrials = 8;     // packings fit_scale tries when the first fits
constexpr int kCoarseSteps = 16;    // the first pass tries a column every 1/16 of the footprint's width

// The best spot of each turn within its window, searched in segments on all
// threads, each pruned by the best top any has found so far.  Only strictly
// worse candidates are pruned, so every turn holding the overall best top
// reports its first column with it, whichever thread searched what; turns
// reporting worse tops may or may not (the callers ignore them).
std::array<Spot, kTurns> search_windows(const Columns& columns, const Footprint* const prints[kTurns], const Window windows[kTurns],
                                   int threads) {
    std::atomic<int> global{INT_MAX};
    Spot found[kTurns][kSegments];
    const auto search = [&](std::size_t task) {
        const int turns = int(task / kSegments), segment = int(task % kSegments);
        const Footprint& f = *prints[turns];
        const Window& w = windows[turns];
        if (w.to <= w.from) return;
        const int count = (w.to - w.from + w.step - 1) / w.step, share = (count + kSegments - 1) / kSegments;
        Spot& best = found[turns][segment];
        for (int i = segment * share; i < std::min(count, (segment + 1) * share); ++i) {
            const int x = w.from + i * w.step;
            const int g = global.load(std::memory_order_relaxed);
            const int y = columns.lowest_fit(f, x, std::min(best.top, g == INT_MAX ? INT_MAX : g + 1));
            if (y == INT_MAX) continue;
            best = {y + f.top_max, turns, x, y};
            for (int seen = g; best.top < seen && !global.compare_exchange_weak(seen, best.top);) {
            }
        }
    };
    const bool wide = prints[0]->width >= kParallelWidth && prints[1]->width >= kParallelWidth;
    run_chunks(kTurns * kSegments, wide ? threads : 1, ProgressFn(), [&]() { return search; });
    std::array<Spot, kTurns> best;
    int overall = INT_MAX;
    for (int turns = 0; turns < kTurns; ++turns) {
        for (int segment = 0; segment < kSegments; ++segment)
            if (found[turns][segment].top < best[turns].top) best[turns] = found[turns][segment];
        overall = std::min(overall, best[turns].top);
    }
    for (Spot& b : best)
        if (b.top != overall) b = Spot{};  // found or not depending on timing: dropped
    return best;
}

// A coarse pass over every turn's columns, then every column around the
// turns that came out best: the search costs a few hundred fits per chart
// whatever its width, and the same on any thread count.
Spot best_spot(const Columns& columns, const Footprint* const prints[kTurns], int padding, int threads) {
    Window coarse[kTurns], fine[kTurns];
    for (int turns = 0; turns < kTurns; ++turns)
        coarse[turns] = {padding, columns.resolution() - prints[turns]->width + 1,
                         std::max(1, prints[turns]->width / kCoarseSteps)};
    const std::array<Spot, kTurns> rough = search_windows(columns, prints, coarse, threads);
    for (int turns = 0; turns < kTurns; ++turns) {
        const Window& c = coarse[turns];
        if (rough[turns].turns >= 0)
            fine[turns] = {std::max(c.from, rough[turns].x - c.step + 1), std::min(c.to, rough[turns].x + c.step), 1};
    }
    const std::array<Spot, kTurns> exact = search_windows(columns, prints, fine, threads);
    Spot spot;
    for (const Spot& s : exact)
        if (s.top < spot.top) spot = s;
    return spot;
}

// Packs all charts at `scale` texels per surface unit into a strip as wide
// as the square and unbounded upwards; returns the rows used.
int pack(const std::vector<Shape>& shapes, const std::vector<uint32_t>& order, double scale, int resolution,
         int padding, int threads, const Phase& phase, std::vector<Placement>& placements) {
    // Each chart's footprints do not depend on where the others go: found at once on all threads.
    std::vector<Prints> prints(shapes.size());  // chart c's orientation o at kOrientations * c + o
    run_chunks(shapes.size(), threads, ProgressFn(), [&]() {
        return [&](std::size_t c) { prints[c] = chart_prints(shapes[c], scale, padding); };
    });
    Columns columns(resolution, padding);
    placements.assign(shapes.size() / kOrientations, Placement{});
    int height = padding;
    for (std::size_t i = 0; i < order.size(); ++i) {
        phase.every(i, order.size(), 1);
        const uint32_t c = order[i];
        Placement& p = placements[c];
        const Footprint* turns[kTurns];
        for (int t = 0; t < kTurns; ++t) turns[t] = &prints[kOrientations * c + t / 4].turns[t % 4];
        const Spot spot = best_spot(columns, turns, padding, threads);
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
        const int used = pack(shapes, order, s, o.resolution, o.padding, resolve_threads(o.threads), share, trial);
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
        for (int o = 0; o < kOrientations; ++o) shapes.push_back(orient(c, o * M_PI / 2 / kOrientations));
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
