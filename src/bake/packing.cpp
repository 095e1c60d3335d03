// SPDX-License-Identifier: Apache-2.0
#include "bake/packing.hpp"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <string>
#include <utility>

#include "bake/footprints.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {
namespace {

// Each chart's footprints (bake/footprints.hpp) dropped, largest chart
// first, at the turn and column where its top ends lowest: the first
// kHoleCharts into any gap that holds them, the rest onto the skyline.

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
          taken_(resolution, std::vector<Span>{{0, padding}}), runs_(std::size_t(levels_ + 1) * resolution, padding) {}

    // Below which row the footprint's tallest column cannot sit with the
    // footprint's left column at from + i * step, for i in [0, count); on the
    // skyline, where it sits above every span.
    void first_bound(const Footprint& f, int from, int count, int step, bool skyline, std::vector<int>& bound) const {
        bound.resize(count);
        const Footprint::Column& c = f.filled[0];
        const int* run = &runs_[std::size_t(row_of(c, skyline)) * resolution_ + from + c.x];
        for (int i = 0; i < count; ++i) bound[i] = run[i * step] - c.bottom;
    }

    // Where each column of the footprint reads its run level's row (for the
    // footprint's left column at 0), so that bound() makes no index sums.
    void offsets(const Footprint& f, bool skyline, std::vector<int>& offset, std::vector<int>& bottom) const {
        offset.clear(), bottom.clear();
        for (const Footprint::Column& c : f.filled) {
            offset.push_back(row_of(c, skyline) * resolution_ + c.x);
            bottom.push_back(c.bottom);
        }
    }

    // Below which row the footprint (offsets()) cannot sit with its left
    // column at x, or INT_MAX as soon as that reaches `ceiling`; `low` is its
    // tallest column's bound (first_bound()), the rest are read here.  The
    // column that passed the ceiling last (`hint`) is read first: the next
    // columns of the square tend to fail on it too.
    int bound(const std::vector<int>& offset, const std::vector<int>& bottom, int x, int low, int ceiling,
              std::size_t& hint) const {
        const int* runs = runs_.data() + x;
        if (low >= ceiling || runs[offset[hint]] - bottom[hint] >= ceiling) return INT_MAX;
        for (std::size_t j = 1; j < offset.size(); ++j) {
            const int row = runs[offset[j]] - bottom[j];
            if (row > low && (low = row) >= ceiling) return hint = j, INT_MAX;
        }
        return low;
    }

    // The lowest row, from `start` up, at which the footprint fits with its
    // left column at x, or INT_MAX when it does not fit with its top below
    // `limit`.  Any order of the columns finds the same row: it starts from
    // the one that blocked last (`hint`).
    int lowest_fit(const Footprint& f, int x, int start, int limit, std::size_t& hint) const {
        int y = start, passed = 0;
        std::size_t j = hint;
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
                hint = j;
                if (y + f.top_max >= limit) return INT_MAX;
                passed = 0;
                continue;  // the same column again: the next span may block too
            }
            ++passed;
            j = j + 1 == n ? 0 : j + 1;
        }
        return y;
    }

    // lowest_fit, or on the skyline (first_bound) the row `start` itself:
    // above the skyline every row is free, so the bound is the fit.
    int fit(const Footprint& f, int x, int start, int limit, bool skyline, std::size_t& hint) const {
        if (!skyline) return lowest_fit(f, x, start, limit, hint);
        return start + f.top_max < limit ? start : INT_MAX;
    }

    // On the skyline (fit()) only the skyline is kept, the footprint above
    // it: once a chart goes there every later one does, and reads nothing else.
    void place(const Footprint& f, int x, int y, bool skyline) {
        for (const Footprint::Column& c : f.filled) {
            if (skyline) {
                runs_[std::size_t(levels_) * resolution_ + x + c.x] = y + c.top;
                continue;
            }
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

    // The run table's row a footprint column reads: its level's, or the
    // skyline's (the row above the levels: where each column's last span ends).
    int row_of(const Footprint::Column& c, bool skyline) const { return skyline ? levels_ : std::min(c.level, levels_ - 1); }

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
        runs_[std::size_t(levels_) * resolution_ + x] = spans.back().high;
    }

    int resolution_, levels_;
    std::vector<std::vector<Span>> taken_;
    std::vector<int> runs_;  // level k of column x at k * resolution + x, the skyline at k = levels_
};

// Where a chart goes: the lowest top over its turns and columns, the first
// (turn, column) among equals.
struct Spot {
    int top = INT_MAX, turns = -1, x = 0, y = 0;
    bool before(int t, int turn, int column) const {
        return top != t ? top < t : turns != turn ? turns < turn : x < column;
    }
    // No spot yet, but only those with their top at `ceiling` or lower count
    // (INT_MAX: any): a spot just above it, before every turn.
    static Spot below(int ceiling) { return ceiling == INT_MAX ? Spot() : Spot{ceiling + 1, -1, 0, 0}; }
};

// A member's scratch space for its searches.
struct Scratch {
    std::vector<int> first, offset, bottom;
    std::size_t bound_hint = 0, fit_hint = 0;  // for Columns::bound and lowest_fit
};

// The smallest box, and the same turned by a third and two thirds of a
// quarter turn (three rather than two: the bunny 70.3% rather than 70.7%,
// the camel head 70.4% rather than 68.3%).
constexpr int kOrientations = 3;
constexpr int kTurns = 4 * kOrientations;
constexpr int kUsualTrials = 5;     // packings fit_scale tries when the first fits

constexpr int kCoarseSteps = 16;    // the first pass tries a column every 1/16 of the footprint's width

// Charts past the first kHoleCharts (largest first) go on the skyline, above
// every span, rather than into the lowest gap that holds them.  A gap too
// small for a chart is searched again by every later chart, and their
// number grows with the charts placed: packing thousands of small charts
// went quadratic (a noisy scan's 44,356 charts never finished).  On the
// skyline a chart costs at most a bound per column and turn, of its first
// orientation's four turns only.  The first 512 are every chart of the
// shared scans (their atlases stay as they were) and the larger charts of
// noisy ones, which hold most of their area.
constexpr std::size_t kHoleCharts = 512;

// Coarse passes of fewer candidate columns (over all turns) run on one thread:
// the large charts', a few hundred columns, take less time than a team's round.
constexpr std::size_t kTeamCandidates = 4096;

// Columns from, from + step, ... below `to` of one turn.
struct Window {
    int from = 0, to = 0, step = 1;
};

// The spot of each turn's window columns that beats `best`, each column
// bounded from below first (Columns::bound) and fitted exactly only where
// the bound could beat the best spot so far; each turn's lowest first bound
// is fitted first, so that the bound prunes from the start.  With `shared`,
// the lowest top any member of a team has found so far also prunes, but
// only spots strictly higher: the best spot of all is never pruned.
void search(const Columns& columns, const Footprint* const prints[kTurns], const Window windows[kTurns], bool skyline,
            Scratch& scratch, Spot& best, std::atomic<int>* shared = nullptr) {
    std::vector<int>& first = scratch.first;
    for (int turns = 0; turns < kTurns; ++turns) {
        const Footprint& f = *prints[turns];
        const Window& w = windows[turns];
        if (w.to <= w.from || f.filled.empty()) continue;
        const int count = (w.to - w.from + w.step - 1) / w.step;
        columns.first_bound(f, w.from, count, w.step, skyline, first);
        columns.offsets(f, skyline, scratch.offset, scratch.bottom);
        scratch.bound_hint = scratch.fit_hint = 0;
        const auto attempt = [&](int i) {
            const int x = w.from + i * w.step;
            // Equal tops win only from earlier turns or columns.
            int limit = best.top == INT_MAX ? INT_MAX : best.before(best.top, turns, x) ? best.top : best.top + 1;
            if (shared) {
                const int lowest = shared->load(std::memory_order_relaxed);
                if (lowest != INT_MAX) limit = std::min(limit, lowest + 1);
            }
            if (limit != INT_MAX && first[i] >= limit - f.top_max) return;
            const int low =
                columns.bound(scratch.offset, scratch.bottom, x, first[i], limit == INT_MAX ? INT_MAX : limit - f.top_max,
                              scratch.bound_hint);
            if (low == INT_MAX) return;
            const int y = columns.fit(f, x, std::max(0, low), limit, skyline, scratch.fit_hint);
            if (y == INT_MAX) return;
            best = {y + f.top_max, turns, x, y};
            if (shared)
                for (int lowest = shared->load(std::memory_order_relaxed);
                     best.top < lowest && !shared->compare_exchange_weak(lowest, best.top, std::memory_order_relaxed);) {
                }
        };
        // A looser cut than attempt's (ties allowed everywhere), checked in a
        // tight loop: only the columns it passes are attempted.
        const auto cut = [&]() {
            int limit = best.top == INT_MAX ? INT_MAX : best.top + 1;
            if (shared) {
                const int lowest = shared->load(std::memory_order_relaxed);
                if (lowest != INT_MAX) limit = std::min(limit, lowest + 1);
            }
            return limit == INT_MAX ? INT_MAX : limit - f.top_max;
        };
        attempt(int(std::min_element(first.begin(), first.begin() + count) - first.begin()));
        for (int i = 0, below = cut(); i < count; ++i)
            if (first[i] < below) attempt(i), below = cut();
    }
}

// Which member of a team searches a turn: for two, one quarter turn of each
// width in every orientation (turns 0 and 3, 1 and 2), so that both get as
// many columns.
int searcher(int turns, int members) { return (turns ^ (turns >> 1)) % members; }

// A coarse pass over every turn's columns, then every column around the
// best coarse spot of each turn that could still win.  The coarse pass's
// turns are shared among the team, each member keeping its own best: spots
// are ordered totally (top, turn, column), so the best of theirs is the one
// a single pass over all turns finds, on any number of threads.
Spot best_spot(const Columns& columns, const Footprint* const prints[kTurns], int padding, int ceiling, bool skyline,
               Team& team, std::vector<Scratch>& scratch, std::vector<Spot>& found) {
    Window coarse[kTurns], fine[kTurns];
    bool every_column = true;
    const int searched = skyline ? 4 : kTurns;  // on the skyline the first orientation alone (kHoleCharts)
    for (int turns = 0; turns < searched; ++turns) {
        coarse[turns] = {padding, columns.resolution() - prints[turns]->width + 1,
                         std::max(1, prints[turns]->width / kCoarseSteps)};
        every_column = every_column && coarse[turns].step == 1;
    }
    // The ceiling prunes the coarse pass only where it tries every column:
    // elsewhere the fine pass may find a spot below it under a coarse spot above.
    const int prune = every_column ? ceiling : INT_MAX;
    // A short pass is searched by one member: waking the team would cost more than it shares.
    std::size_t candidates = 0;
    for (const Window& w : coarse) candidates += w.to > w.from ? std::size_t((w.to - w.from + w.step - 1) / w.step) : 0;
    const int members = candidates < kTeamCandidates ? 1 : team.size();
    std::atomic<int> lowest{INT_MAX};
    const auto job = [&](int member) {
        Window mine[kTurns];
        for (int turns = 0; turns < kTurns; ++turns)
            if (searcher(turns, members) == member) mine[turns] = coarse[turns];
        found[std::size_t(member)] = Spot::below(prune);
        search(columns, prints, mine, skyline, scratch[std::size_t(member)], found[std::size_t(member)], &lowest);
    };
    if (members == 1)
        job(0);
    else
        team.run(job);
    Spot best;
    for (int m = 0; m < members; ++m) {
        const Spot& s = found[std::size_t(m)];
        if (s.turns >= 0 && (best.turns < 0 || s.before(best.top, best.turns, best.x))) best = s;
    }
    if (best.turns < 0) return best;
    const Window& c = coarse[best.turns];
    fine[best.turns] = {std::max(c.from, best.x - c.step + 1), std::min(c.to, best.x + c.step), 1};
    search(columns, prints, fine, skyline, scratch[0], best);
    return best.top > ceiling ? Spot() : best;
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
// unbounded upwards; returns the rows used, or INT_MAX as soon as a chart's
// top would pass `ceiling` (INT_MAX: none), when only whether they fit counts.
int pack(const std::vector<Prints>& prints, const std::vector<uint32_t>& order, int resolution, int padding,
         int ceiling, Team& team, const Phase& phase, std::vector<Placement>& placements) {
    Columns columns(resolution, padding);
    std::vector<Scratch> scratch(std::size_t(team.size()));
    std::vector<Spot> found(std::size_t(team.size()));
    placements.assign(prints.size() / kOrientations, Placement{});
    int height = padding;
    for (std::size_t i = 0; i < order.size(); ++i) {
        phase.every(i, order.size(), 1);
        const uint32_t c = order[i];
        Placement& p = placements[c];
        const Footprint* turns[kTurns];
        for (int t = 0; t < kTurns; ++t) turns[t] = &prints[kOrientations * c + t / 4].turns[t % 4];
        const bool skyline = i >= kHoleCharts;
        const Spot spot = best_spot(columns, turns, padding, ceiling, skyline, team, scratch, found);
        if (spot.turns < 0) return INT_MAX;  // wider than the square at any turn, or above the ceiling
        columns.place(*turns[spot.turns], spot.x, spot.y, skyline);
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
// the square: three steps of the used strip height's square-root law (the
// packed area grows with the square of the scale), then bisections (the
// first at 1% above the law's last guess when no step overflowed): two, and
// up to five while the bracket is wider than 0.5% (few large charts, whose
// used height follows the scale smoothly).  Near the fit of many charts the used height
// jumps by a few percent between close scales, so more bisections there
// mostly draw more lots: five, bracketed up to the scale covering every
// texel, gave the bunny, the camel head and the bunny split 1:4 0.05, 0 and
// 0.02 points more of the square at 60% more packings.
double fit_scale(const std::vector<Shape>& shapes, const std::vector<uint32_t>& order, double area,
                 const AtlasOptions& o, const Phase& phase, std::vector<Placement>& placements) {
    const double full = o.resolution / std::sqrt(area);  // every texel covered: an upper bound
    double lo = 0, hi = full, scale = 0.75 * full;
    std::vector<Placement> trial;
    Team team(std::min(resolve_threads(o.threads), kTurns));
    int attempts = 0;
    // Only the first three trials need the height used (the square-root law);
    // the rest only whether the charts fit.
    const auto attempt = [&](double s, int ceiling) {
        // Five trials as a rule (three steps and two bisections); any more
        // report the phase's end, so that the fractions never go back.
        const int slot = std::min(attempts++, kUsualTrials);
        const Phase share = phase.part(double(slot) / kUsualTrials, double(std::min(slot + 1, kUsualTrials)) / kUsualTrials);
        const std::vector<Prints> prints = all_prints(shapes, s, o.padding, resolve_threads(o.threads));
        const int used = pack(prints, order, o.resolution, o.padding, ceiling, team, share, trial);
        if (used <= o.resolution) {
            if (s > lo) lo = s, placements = trial;
        } else {
            hi = std::min(hi, s);
        }
        return used;
    };
    for (int i = 0; i < 3; ++i) {
        const int used = attempt(scale, INT_MAX);
        double next = used == INT_MAX ? 0.5 * scale : scale * std::sqrt(double(o.resolution) / used);
        if (lo > 0 && !(next > lo && next < hi)) next = std::sqrt(lo * hi);
        scale = next;
    }
    for (int i = 0; i < 40 && lo == 0; ++i) attempt(scale *= 0.7, o.resolution);
    if (lo == 0)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas: " + std::to_string(shapes.size() / kOrientations) +
                                              " charts do not fit a " + std::to_string(o.resolution) +
                                              "-texel square with padding " + std::to_string(o.padding));
    // The used height is not monotonic in the scale; every fitting try counts.
    int bisections = 0;
    if (hi == full) attempt(std::min(full, 1.01 * std::max(scale, lo)), o.resolution), ++bisections;
    for (; bisections < 5 && (bisections < 2 || hi > 1.005 * lo); ++bisections) attempt(std::sqrt(lo * hi), o.resolution);
    return lo;
}

}  // namespace

void pack_charts(const std::vector<Chart>& charts, const AtlasOptions& options, std::vector<double>& corner_uvs,
                 std::vector<uint32_t>& triangle_chart, const Phase& phase) {
    // Each chart's outline and orientations at once on all threads: they depend on it alone.
    std::vector<Shape> shapes(kOrientations * charts.size());
    run_chunks(charts.size(), resolve_threads(options.threads), ProgressFn(), [&]() {
        return [&](std::size_t c) {
            const std::vector<uint32_t> segments = outline(charts[c]);
            const Vec2 axis = box_axis(charts[c], segments);
            for (int o = 0; o < kOrientations; ++o)
                shapes[kOrientations * c + std::size_t(o)] = orient(charts[c], segments, axis, o * M_PI / 2 / kOrientations);
        };
    });
    double area = 0;
    for (const Chart& c : charts) area += c.area;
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
