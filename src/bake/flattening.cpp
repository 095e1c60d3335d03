// SPDX-License-Identifier: Apache-2.0
#include "bake/flattening.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <queue>
#include <system_error>
#include <thread>
#include <utility>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "bake/key_ids.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {
namespace {

using Complex = std::complex<double>;

// Charts are checked against a slightly tighter stretch bound than asked for,
// so that the rounding of rotation, scaling and placement cannot push a
// triangle over it.
constexpr double kStretchSafety = 0.995;

// Progress reports over the flattening of all charts.
constexpr int kReports = 16;

// Larger charts are split before any solve: the factorisation's cost grows
// as the 1.5th power of a chart's size, so this keeps flattening linear in
// the mesh's size.  No chart of more faces passed the checks on the real
// scans (the bunny's largest accepted 8,230, the bunny split 1:4's 32,308;
// the five larger of that one, 36,560 to 70,347 faces, were all split, and
// took most of its flattening time).
constexpr std::size_t kMaxSolvedFaces = 32768;

// Charts of more faces than this, and than kCheckedShare of the mesh's, are
// split before any solve when their total absolute curvature (total_curvature)
// passes kMaxSolvedCurvature, the whole sphere's: on the scans every such chart
// was refused after its solve (the bunny's four of 12,128 to 17,769 faces, 17%
// to 26% of its faces, at 44 to 97: about half its factorisation time).  Smooth
// charts pass the curvature test (an icosphere's sixths of 20,000 faces: 3.1),
// and the share keeps the large charts of dense meshes solved (the bunny split
// 1:4 accepts one of 32,308 faces, 12% of its own; splitting it unsolved cost
// 5 points of efficiency).  Small charts are left to the solve: there the sum,
// mostly the scan's noise, says nothing.
constexpr std::size_t kCurvatureCheckedFaces = 10000;
constexpr double kCheckedShare = 1.0 / 7.0;
constexpr double kMaxSolvedCurvature = 4 * M_PI;

struct Scratch {
    std::vector<int32_t> local_vertex;  // -1 outside the current chart
    std::vector<int32_t> local_face;
};

// The chart's vertices numbered in the order its faces' corners meet them,
// in shared scratch space (`local`, -1 elsewhere), cleared on every exit.
class Numbering {
public:
    Numbering(const MeshData& m, const std::vector<uint32_t>& faces, std::vector<int32_t>& local,
              std::vector<uint32_t>& verts)
        : local_(local), verts_(verts) {
        for (uint32_t f : faces)
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = m.triangles[3 * f + k];
                if (local[v] < 0) {
                    local[v] = int32_t(verts.size());
                    verts.push_back(v);
                }
            }
    }
    ~Numbering() {
        for (uint32_t v : verts_) local_[v] = -1;
    }
    Numbering(const Numbering&) = delete;
    Numbering& operator=(const Numbering&) = delete;

private:
    std::vector<int32_t>& local_;
    const std::vector<uint32_t>& verts_;
};

// LSCM with two far-apart vertices pinned; false when the system is singular.
bool solve_lscm(const Surface& s, const std::vector<uint32_t>& faces, Scratch& scratch, std::vector<Vec2>& uv) {
    const MeshData& m = s.mesh;
    std::vector<uint32_t> verts;
    const Numbering numbering(m, faces, scratch.local_vertex, verts);
    const auto farthest_from = [&](uint32_t from) {
        const Vec3 p = position(m, verts[from]);
        uint32_t best = from;
        double best_d = -1;
        for (uint32_t i = 0; i < verts.size(); ++i) {
            const double d = (position(m, verts[i]) - p).squaredNorm();
            if (d > best_d) best_d = d, best = i;
        }
        return best;
    };
    const uint32_t pin_a = farthest_from(0), pin_b = farthest_from(pin_a);
    const double span = (position(m, verts[pin_a]) - position(m, verts[pin_b])).norm();
    const Complex pinned[2] = {Complex(0, 0), Complex(span, 0)};

    std::vector<int32_t> column(verts.size());
    int32_t free_count = 0;
    for (uint32_t i = 0; i < verts.size(); ++i) column[i] = (i == pin_a || i == pin_b) ? -1 : free_count++;
    if (free_count == 0 || span <= 0) return false;

    // Each triangle's residual is sum_j w_j U_j over its corners' complex
    // uvs U_j, zero for a conformal map; the normal equations A^H A U = A^H b
    // (b from the pins) are Hermitian, one complex unknown per vertex: a
    // quarter of the real system's entries and its factor.  Only the lower
    // triangle is assembled, all the solver reads.
    std::vector<Eigen::Triplet<Complex>> entries;
    entries.reserve(faces.size() * 6);
    Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(free_count);
    for (std::size_t i = 0; i < faces.size(); ++i) {
        const auto q = planar_corners(m, faces[i]);
        const double twice_area = q[1].x() * q[2].y();
        const double scale2 = (q[1] - q[0]).squaredNorm() + (q[2] - q[1]).squaredNorm() + (q[0] - q[2]).squaredNorm();
        // Slivers would dominate the system's conditioning; their shape is
        // checked afterwards like any other triangle's.
        const double w = 1.0 / std::sqrt(std::max(twice_area, 1e-8 * scale2));
        Complex coef[3], pinned_part(0, 0);
        int32_t col[3];
        for (int j = 0; j < 3; ++j) {
            const Vec2 e = q[(j + 2) % 3] - q[(j + 1) % 3];
            coef[j] = Complex(e.x() * w, e.y() * w);
            const uint32_t local = uint32_t(scratch.local_vertex[m.triangles[3 * faces[i] + j]]);
            col[j] = column[local];
            if (col[j] < 0) pinned_part += coef[j] * pinned[local == pin_a ? 0 : 1];
        }
        for (int j = 0; j < 3; ++j) {
            if (col[j] < 0) continue;
            rhs[col[j]] -= std::conj(coef[j]) * pinned_part;
            for (int k = 0; k < 3; ++k)
                if (col[k] >= 0 && col[k] <= col[j]) entries.emplace_back(col[j], col[k], std::conj(coef[j]) * coef[k]);
        }
    }

    Eigen::SparseMatrix<Complex> normal(free_count, free_count);
    normal.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<Complex>> solver(normal);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::VectorXcd x = solver.solve(rhs);
    if (solver.info() != Eigen::Success || !x.allFinite()) return false;

    std::vector<Vec2> vertex_uv(verts.size());
    for (uint32_t i = 0; i < verts.size(); ++i) {
        const Complex z = column[i] >= 0 ? x[column[i]] : pinned[i == pin_a ? 0 : 1];
        vertex_uv[i] = Vec2(z.real(), z.imag());
    }
    uv.resize(3 * faces.size());
    for (std::size_t i = 0; i < faces.size(); ++i)
        for (int k = 0; k < 3; ++k) uv[3 * i + k] = vertex_uv[scratch.local_vertex[m.triangles[3 * faces[i] + k]]];
    return true;
}

}  // namespace

double total_curvature(const Surface& s, const std::vector<uint32_t>& faces) {
    const MeshData& m = s.mesh;
    std::vector<uint32_t> verts;
    std::vector<int32_t> local(m.vertex_count(), -1);
    std::vector<uint8_t> in_chart(s.faces, 0);
    for (uint32_t f : faces) in_chart[f] = 1;
    std::vector<double> angle;
    std::vector<uint8_t> boundary;
    for (uint32_t f : faces)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[3 * f + k], b = m.triangles[3 * f + (k + 1) % 3],
                           c = m.triangles[3 * f + (k + 2) % 3];
            for (uint32_t v : {a, b})
                if (local[v] < 0) {
                    local[v] = int32_t(verts.size());
                    verts.push_back(v);
                    angle.push_back(0.0);
                    boundary.push_back(0);
                }
            const Vec3 u = position(m, b) - position(m, a), w = position(m, c) - position(m, a);
            angle[local[a]] += std::atan2(u.cross(w).norm(), u.dot(w));
            const uint32_t g = s.across[f][k];
            if (g == kNone || !in_chart[g]) boundary[local[a]] = boundary[local[b]] = 1;
        }
    double sum = 0;
    for (std::size_t i = 0; i < verts.size(); ++i)
        if (!boundary[i]) sum += std::abs(2 * M_PI - angle[i]);
    return sum;
}

namespace {

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    const double d1 = signed_area(a, b, c), d2 = signed_area(a, b, d);
    const double d3 = signed_area(c, d, a), d4 = signed_area(c, d, b);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// Whether the chart's boundary crosses itself: without flips, the only way
// a flattened chart can overlap itself.
// A chart's edge between vertices a and b, at uvs ua and ub.
struct UvEdge {
    uint32_t a, b;
    Vec2 ua, ub;
};

// The chart's edges by vertex pair, counted in one pass: those not met exactly twice bound it.
std::vector<UvEdge> boundary_edges(const MeshData& m, const Chart& c) {
    const std::size_t corners = 3 * c.faces.size();
    KeyIds ids(corners / 2 + 1);  // most edges are met twice
    std::vector<uint32_t> id_of(corners);
    std::vector<uint8_t> met;
    for (std::size_t i = 0; i < corners; ++i) {
        const uint32_t a = m.triangles[3 * c.faces[i / 3] + i % 3], b = m.triangles[3 * c.faces[i / 3] + (i + 1) % 3];
        const auto [id, fresh] = ids.insert((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
        if (fresh) met.push_back(0);
        id_of[i] = id;
        met[id] = uint8_t(std::min(met[id] + 1, 3));
    }
    std::vector<UvEdge> boundary;
    for (std::size_t i = 0; i < corners; ++i)
        if (met[id_of[i]] != 2) {
            const std::size_t f = i / 3, k = i % 3;
            boundary.push_back({m.triangles[3 * c.faces[f] + k], m.triangles[3 * c.faces[f] + (k + 1) % 3], c.uv[3 * f + k],
                                c.uv[3 * f + (k + 1) % 3]});
        }
    return boundary;
}

bool boundary_crosses_itself(const MeshData& m, const Chart& c) {
    const std::vector<UvEdge> boundary = boundary_edges(m, c);
    if (boundary.size() < 4) return false;
    Vec2 lo = boundary[0].ua, hi = lo;
    for (const UvEdge& e : boundary) {
        lo = lo.cwiseMin(e.ua).cwiseMin(e.ub);
        hi = hi.cwiseMax(e.ua).cwiseMax(e.ub);
    }
    // A uniform grid of about one edge per cell keeps the pair tests local.
    const int cells = std::clamp(int(std::sqrt(double(boundary.size()))), 1, 512);
    const Vec2 extent = (hi - lo).cwiseMax(Vec2(1e-300, 1e-300));
    const auto cell_of = [&](double x, double lo_x, double ext) {
        return std::clamp(int((x - lo_x) / ext * cells), 0, cells - 1);
    };
    std::vector<std::vector<uint32_t>> grid(std::size_t(cells) * cells);
    for (uint32_t i = 0; i < boundary.size(); ++i) {
        const UvEdge& e = boundary[i];
        const int x0 = cell_of(std::min(e.ua.x(), e.ub.x()), lo.x(), extent.x());
        const int x1 = cell_of(std::max(e.ua.x(), e.ub.x()), lo.x(), extent.x());
        const int y0 = cell_of(std::min(e.ua.y(), e.ub.y()), lo.y(), extent.y());
        const int y1 = cell_of(std::max(e.ua.y(), e.ub.y()), lo.y(), extent.y());
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) grid[std::size_t(y) * cells + x].push_back(i);
    }
    for (const auto& cell : grid)
        for (std::size_t i = 0; i < cell.size(); ++i)
            for (std::size_t j = i + 1; j < cell.size(); ++j) {
                const UvEdge& e = boundary[cell[i]];
                const UvEdge& f = boundary[cell[j]];
                if (e.a == f.a || e.a == f.b || e.b == f.a || e.b == f.b) continue;
                if (segments_cross(e.ua, e.ub, f.ua, f.ub)) return true;
            }
    return false;
}

// Whether the triangles around some vertex turn through more than a full
// circle in uv: a fan folded over itself, which no flip reveals and which
// the boundary test misses at a boundary vertex (its two edges share it).
bool fan_wraps(const MeshData& m, const Chart& c, Scratch& scratch) {
    // The corners' angles bucketed by vertex, each bucket summed in increasing
    // order: the sums that sorting all the (vertex, angle) pairs gives, at a
    // count and a few short sorts.
    std::vector<uint32_t> verts;
    const Numbering numbering(m, c.faces, scratch.local_vertex, verts);
    std::vector<uint32_t> start(verts.size() + 1, 0);
    for (std::size_t i = 0; i < 3 * c.faces.size(); ++i)
        ++start[std::size_t(scratch.local_vertex[m.triangles[3 * c.faces[i / 3] + i % 3]]) + 1];
    for (std::size_t v = 0; v < verts.size(); ++v) start[v + 1] += start[v];
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    std::vector<double> angles(3 * c.faces.size());
    for (std::size_t i = 0; i < c.faces.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const Vec2 a = c.uv[3 * i + (k + 1) % 3] - c.uv[3 * i + k], b = c.uv[3 * i + (k + 2) % 3] - c.uv[3 * i + k];
            const int32_t v = scratch.local_vertex[m.triangles[3 * c.faces[i] + k]];
            angles[fill[std::size_t(v)]++] = std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
        }
    for (std::size_t v = 0; v < verts.size(); ++v) {
        const auto first = angles.begin() + start[v], last = angles.begin() + start[v + 1];
        std::sort(first, last);
        double sum = 0;
        for (auto a = first; a != last; ++a) sum += *a;
        if (sum > 2 * M_PI * (1 + 1e-9)) return true;
    }
    return false;
}

// Orients the chart counter-clockwise and scales its uv area to its surface
// area; true when no triangle flips, none stretches beyond the bound, no fan
// wraps and the boundary does not cross itself.
bool accept_chart(const MeshData& m, Chart& c, double max_stretch, Scratch& scratch) {
    double uv_area = 0;
    for (std::size_t i = 0; i < c.faces.size(); ++i)
        uv_area += signed_area(c.uv[3 * i], c.uv[3 * i + 1], c.uv[3 * i + 2]);
    if (!(std::abs(uv_area) > 0) || !std::isfinite(uv_area)) return false;
    if (uv_area < 0)
        for (Vec2& p : c.uv) p.x() = -p.x();
    const double scale = std::sqrt(c.area / std::abs(uv_area));
    for (Vec2& p : c.uv) p *= scale;
    for (std::size_t i = 0; i < c.faces.size(); ++i) {
        const double a = signed_area(c.uv[3 * i], c.uv[3 * i + 1], c.uv[3 * i + 2]);
        if (!(a > 0)) return false;
        const double ratio = a / m.triangle_areas[c.faces[i]];
        if (std::max(ratio, 1.0 / ratio) > max_stretch * kStretchSafety) return false;
    }
    return !fan_wraps(m, c, scratch) && !boundary_crosses_itself(m, c);
}

// Two halves grown from two far-apart faces, each face going to the seed
// nearer along the surface; both halves stay edge-connected.
std::pair<std::vector<uint32_t>, std::vector<uint32_t>> split_chart(const Surface& s,
                                                                    const std::vector<uint32_t>& faces,
                                                                    Scratch& scratch) {
    const auto farthest_from = [&](uint32_t from) {
        uint32_t best = from;
        double best_d = -1;
        for (uint32_t i = 0; i < faces.size(); ++i) {
            const double d = (s.centroids[faces[i]] - s.centroids[faces[from]]).squaredNorm();
            if (d > best_d) best_d = d, best = i;
        }
        return best;
    };
    const uint32_t a = farthest_from(0);
    uint32_t b = farthest_from(a);
    if (b == a) b = (a + 1) % uint32_t(faces.size());
    for (uint32_t i = 0; i < faces.size(); ++i) scratch.local_face[faces[i]] = int32_t(i);

    std::vector<double> dist(faces.size(), INFINITY);
    std::vector<int8_t> side(faces.size(), -1);
    using Item = std::pair<double, std::pair<uint32_t, int8_t>>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    dist[a] = dist[b] = 0;
    queue.push({0.0, {a, 0}});
    queue.push({0.0, {b, 1}});
    while (!queue.empty()) {
        const auto [d, item] = queue.top();
        queue.pop();
        const auto [i, label] = item;
        if (side[i] >= 0) continue;
        side[i] = label;
        for (uint32_t g : s.across[faces[i]]) {
            if (g == kNone || scratch.local_face[g] < 0) continue;
            const uint32_t j = uint32_t(scratch.local_face[g]);
            const double nd = d + (s.centroids[g] - s.centroids[faces[i]]).norm();
            if (side[j] < 0 && nd < dist[j]) {
                dist[j] = nd;
                queue.push({nd, {j, label}});
            }
        }
    }
    std::pair<std::vector<uint32_t>, std::vector<uint32_t>> halves;
    for (uint32_t i = 0; i < faces.size(); ++i) {
        scratch.local_face[faces[i]] = -1;
        (side[i] == 1 ? halves.second : halves.first).push_back(faces[i]);
    }
    return halves;
}

// A chart being flattened: its faces, then either its flattened chart or,
// when that was refused, the two pieces it was split into.
struct Piece {
    std::vector<uint32_t> faces;
    Chart chart;
    bool accepted = false;
    uint32_t halves[2] = {0, 0};  // piece indices, when split
};

// Flattens the piece's faces, or splits them in two (into `halves`).
void flatten(const Surface& s, Piece& p, double max_stretch, Scratch& scratch,
             std::pair<std::vector<uint32_t>, std::vector<uint32_t>>& halves) {
    Chart& c = p.chart;
    c.faces = std::move(p.faces);
    for (uint32_t f : c.faces) c.area += s.mesh.triangle_areas[f];
    if (c.faces.size() == 1) {
        const auto q = planar_corners(s.mesh, c.faces[0]);
        c.uv.assign(q.begin(), q.end());
        p.accepted = true;
        return;
    }
    const bool hopeless = c.faces.size() > kMaxSolvedFaces ||
                          (c.faces.size() > kCurvatureCheckedFaces && double(c.faces.size()) > kCheckedShare * double(s.faces) &&
                           total_curvature(s, c.faces) > kMaxSolvedCurvature);
    if (!hopeless && solve_lscm(s, c.faces, scratch, c.uv) &&
        accept_chart(s.mesh, c, max_stretch, scratch)) {
        p.accepted = true;
        return;
    }
    halves = split_chart(s, c.faces, scratch);
    c = Chart();
}

// The pieces waiting to be flattened, largest first (the first made among
// equals), shared by the threads: a refused piece's halves join at once, so
// that the chain of splits of one large chart, the longest stretch of the
// work, starts each link as soon as the one before is refused rather than
// when every other piece of its round is done.  Which thread flattens which
// piece changes nothing: each is flattened or split on its own, and the
// charts come out in the order of the tree of splits (collect()).
class Pieces {
public:
    Pieces(std::vector<std::vector<uint32_t>> grown) : pieces_(grown.size()) {
        for (std::size_t i = 0; i < grown.size(); ++i) {
            total_ += grown[i].size();
            pieces_[i].faces = std::move(grown[i]);
            queue_.push({pieces_[i].faces.size(), uint32_t(i)});
        }
    }

    // Flattens pieces until none is left, or until stopped; the thread that
    // calls with `relay` reports the share of the faces in accepted charts.
    void work(const Surface& s, double max_stretch, const ProgressFn* relay) {
        Scratch scratch;
        scratch.local_vertex.assign(s.mesh.vertex_count(), -1);
        scratch.local_face.assign(s.faces, -1);
        std::unique_lock<std::mutex> lock(mutex_);
        for (;;) {
            const auto ready = [&] { return stop_ || !queue_.empty() || busy_ == 0; };
            if (relay) {
                // Report outside the lock, then wait a little at a time so that reports go on.
                const double fraction = double(accepted_) / double(std::max<std::size_t>(total_, 1));
                lock.unlock();
                const bool cancel = (*relay)(std::min(fraction, 0.999));
                lock.lock();
                if (cancel) stop_ = true, wake_.notify_all();
                if (!wake_.wait_for(lock, std::chrono::milliseconds(5), ready)) continue;
            } else {
                wake_.wait(lock, ready);
            }
            if (stop_ || queue_.empty()) return;
            Piece& p = pieces_[queue_.top().second];
            queue_.pop();
            ++busy_;
            lock.unlock();
            std::pair<std::vector<uint32_t>, std::vector<uint32_t>> halves;
            std::exception_ptr failure;
            try {
                flatten(s, p, max_stretch, scratch, halves);
            } catch (...) {
                failure = std::current_exception();
            }
            lock.lock();
            --busy_;
            if (failure) {
                if (!failure_) failure_ = failure;
                stop_ = true;
            } else if (p.accepted) {
                accepted_ += p.chart.faces.size();
            } else {
                for (int h = 0; h < 2; ++h) {
                    p.halves[h] = uint32_t(pieces_.size());
                    pieces_.emplace_back();
                    pieces_.back().faces = std::move(h == 0 ? halves.first : halves.second);
                    queue_.push({pieces_.back().faces.size(), p.halves[h]});
                }
            }
            wake_.notify_all();
        }
    }

    // Throws what a thread threw, or CANCELLED when stopped.
    void check() const {
        if (failure_) std::rethrow_exception(failure_);
        if (stop_) fail(CPC_ERROR_CANCELLED, "atlas cancelled by the progress callback");
    }

    Piece& operator[](uint32_t i) { return pieces_[i]; }

private:
    struct Later {  // the priority queue's order: fewer faces, then made later, come out later
        bool operator()(const std::pair<std::size_t, uint32_t>& a, const std::pair<std::size_t, uint32_t>& b) const {
            return a.first != b.first ? a.first < b.first : a.second > b.second;
        }
    };
    std::deque<Piece> pieces_;  // a deque: a piece stays put while others are added
    std::priority_queue<std::pair<std::size_t, uint32_t>, std::vector<std::pair<std::size_t, uint32_t>>, Later> queue_;
    std::size_t total_ = 0, accepted_ = 0;  // faces
    int busy_ = 0;                           // pieces being flattened
    bool stop_ = false;
    std::exception_ptr failure_;
    std::mutex mutex_;
    std::condition_variable wake_;
};

// The accepted charts under piece i, first half before second.
void collect(Pieces& pieces, uint32_t i, std::vector<Chart>& out) {
    if (pieces[i].accepted) return out.push_back(std::move(pieces[i].chart));
    const uint32_t first = pieces[i].halves[0], second = pieces[i].halves[1];
    collect(pieces, first, out);
    collect(pieces, second, out);
}

}  // namespace

// Every grown chart flattened on all threads (Pieces); the charts come out
// in grown order, each split chart's first half before its second.
std::vector<Chart> flatten_all(const Surface& s, std::vector<std::vector<uint32_t>> grown, const AtlasOptions& o,
                               const Phase& phase) {
    const std::size_t count = grown.size();
    Pieces pieces(std::move(grown));
    ProgressFn relay = phase.relay(kReports);
    std::vector<std::thread> helpers;
    for (int t = 1; t < resolve_threads(o.threads); ++t) {
        try {
            helpers.emplace_back([&] { pieces.work(s, o.max_area_stretch, nullptr); });
        } catch (const std::system_error&) {  // no thread to be had: fewer do the work
            break;
        }
    }
    pieces.work(s, o.max_area_stretch, relay ? &relay : nullptr);
    for (std::thread& t : helpers) t.join();
    pieces.check();
    if (relay && relay(1.0)) fail(CPC_ERROR_CANCELLED, "atlas cancelled by the progress callback");
    std::vector<Chart> charts;
    for (uint32_t i = 0; i < count; ++i) collect(pieces, i, charts);
    return charts;
}

// Faces without area join a chart holding one of their vertices, at that

// chart's uvs (corners it lacks sit on a corner it has); those touching no
// chart become charts of their own, collapsed to a point.
void attach_degenerate(const Surface& s, std::vector<Chart>& charts) {
    const MeshData& m = s.mesh;
    const std::size_t n = m.vertex_count();
    std::vector<uint32_t> first_chart(n, kNone);
    for (uint32_t c = 0; c < charts.size(); ++c)
        for (uint32_t f : charts[c].faces)
            for (int k = 0; k < 3; ++k) {
                uint32_t& slot = first_chart[m.triangles[3 * f + k]];
                if (slot == kNone) slot = c;
            }
    std::vector<std::vector<uint32_t>> joining(charts.size());
    std::vector<uint32_t> alone;
    for (uint32_t t = 0; t < s.faces; ++t) {
        if (s.measured[t]) continue;
        uint32_t c = kNone;
        for (int k = 0; k < 3 && c == kNone; ++k) c = first_chart[m.triangles[3 * t + k]];
        (c == kNone ? alone : joining[c]).push_back(t);
    }
    std::vector<Vec2> vertex_uv(n);
    std::vector<uint8_t> known(n, 0);
    for (uint32_t c = 0; c < charts.size(); ++c) {
        if (joining[c].empty()) continue;
        Chart& chart = charts[c];
        const std::size_t own = chart.faces.size();
        for (std::size_t i = 0; i < own; ++i)
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = m.triangles[3 * chart.faces[i] + k];
                vertex_uv[v] = chart.uv[3 * i + k];
                known[v] = 1;
            }
        for (uint32_t t : joining[c]) {
            Vec2 anchor(0, 0);
            for (int k = 2; k >= 0; --k)
                if (known[m.triangles[3 * t + k]]) anchor = vertex_uv[m.triangles[3 * t + k]];
            chart.faces.push_back(t);
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = m.triangles[3 * t + k];
                chart.uv.push_back(known[v] ? vertex_uv[v] : anchor);
            }
        }
        for (std::size_t i = 0; i < own; ++i)
            for (int k = 0; k < 3; ++k) known[m.triangles[3 * chart.faces[i] + k]] = 0;
    }
    for (uint32_t t : alone) {
        Chart c;
        c.faces = {t};
        c.uv.assign(3, Vec2(0, 0));
        charts.push_back(std::move(c));
    }
}

}  // namespace cpc::bake
