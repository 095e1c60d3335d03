// SPDX-License-Identifier: Apache-2.0
#include "bake/atlas.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <climits>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "bake/raster.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// Faces stay within this angle of their chart's mean normal, so that a chart
// is close to a height field over its plane and flattens without folds.
constexpr double kChartConeDegrees = 60.0;

// Growth takes the candidate with the least normal deviation plus this much
// per mean edge length of distance from the seed: charts come out rounder,
// which packs with less waste and less padding per texel.
constexpr double kRoundness = 0.05;

// Passes of boundary straightening after growth.
constexpr int kSmoothingPasses = 5;

// Charts are checked against a slightly tighter stretch bound than asked for,
// so that the rounding of rotation, scaling and placement cannot push a
// triangle over it.
constexpr double kStretchSafety = 0.995;

// ---------------------------------------------------------------------------
// Surface: per-face geometry and adjacency across manifold, consistently
// oriented edges between faces with area.

Vec3 position(const MeshData& m, uint32_t v) {
    return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}

// The same relative threshold as the mesh report's degenerate count: an area
// below the rounding noise of the edge lengths is no area.
bool has_area(const MeshData& m, uint32_t t) {
    const uint32_t* v = &m.triangles[3 * t];
    const Vec3 a = position(m, v[0]), b = position(m, v[1]), c = position(m, v[2]);
    const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    return m.triangle_areas[t] > 1e-14 * longest2;
}

struct Surface {
    const MeshData& mesh;
    std::size_t faces;
    std::vector<uint8_t> measured;                 // has area
    std::vector<Vec3> normals, centroids;
    std::vector<std::array<uint32_t, 3>> across;   // neighbour across edge (k, k+1), or kNone
};

void link_neighbours(Surface& s) {
    struct HalfEdge {
        uint64_t key;
        uint32_t face;
        uint8_t edge;
        bool forward;
    };
    const MeshData& m = s.mesh;
    std::vector<HalfEdge> half;
    half.reserve(3 * s.faces);
    for (uint32_t t = 0; t < s.faces; ++t) {
        if (!s.measured[t]) continue;
        for (uint8_t k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[3 * t + k], b = m.triangles[3 * t + (k + 1) % 3];
            half.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), t, k, a < b});
        }
    }
    std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
        return x.key != y.key ? x.key < y.key : x.face != y.face ? x.face < y.face : x.edge < y.edge;
    });
    for (std::size_t i = 0; i < half.size();) {
        std::size_t j = i;
        while (j < half.size() && half[j].key == half[i].key) ++j;
        // Only two faces traversing the edge in opposite directions: a
        // non-manifold or flipped neighbour would defeat the flattening.
        if (j - i == 2 && half[i].forward != half[i + 1].forward && half[i].face != half[i + 1].face) {
            s.across[half[i].face][half[i].edge] = half[i + 1].face;
            s.across[half[i + 1].face][half[i + 1].edge] = half[i].face;
        }
        i = j;
    }
}

Surface make_surface(const MeshData& m) {
    Surface s{m, m.triangles.size() / 3, {}, {}, {}, {}};
    s.measured.resize(s.faces);
    s.normals.resize(s.faces, Vec3::Zero());
    s.centroids.resize(s.faces);
    s.across.assign(s.faces, {kNone, kNone, kNone});
    for (uint32_t t = 0; t < s.faces; ++t) {
        const Vec3 a = position(m, m.triangles[3 * t]), b = position(m, m.triangles[3 * t + 1]),
                   c = position(m, m.triangles[3 * t + 2]);
        s.centroids[t] = (a + b + c) / 3.0;
        s.measured[t] = has_area(m, t);
        if (s.measured[t]) s.normals[t] = (b - a).cross(c - a).normalized();
    }
    link_neighbours(s);
    return s;
}

// The triangle in its own plane: corner 0 at the origin, corner 1 on +x,
// corner 2 above the x axis (counter-clockwise).
std::array<Vec2, 3> planar_corners(const MeshData& m, uint32_t t) {
    const Vec3 a = position(m, m.triangles[3 * t]), b = position(m, m.triangles[3 * t + 1]),
               c = position(m, m.triangles[3 * t + 2]);
    const Vec3 e1 = b - a, e2 = c - a;
    const double len = e1.norm();
    return {Vec2(0, 0), Vec2(len, 0), Vec2(e2.dot(e1) / len, e1.cross(e2).norm() / len)};
}

double signed_area(const Vec2& a, const Vec2& b, const Vec2& c) {
    return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
}

// Calls visit(x, y) for every texel of the grid that triangle t (pixel
// coordinates) touches: rasterize_conservative's texels, without the
// distances its callers need and this one does not.
template <class Visit>
void touched_texels(const Pixel t[3], int width, int height, Visit&& visit) {
    const double min_x = std::min({t[0].x, t[1].x, t[2].x}), max_x = std::max({t[0].x, t[1].x, t[2].x});
    const double min_y = std::min({t[0].y, t[1].y, t[2].y}), max_y = std::max({t[0].y, t[1].y, t[2].y});
    const int x_begin = std::max(0, int(std::floor(min_x))), x_end = std::min(width - 1, int(std::floor(max_x)));
    const int y_begin = std::max(0, int(std::floor(min_y))), y_end = std::min(height - 1, int(std::floor(max_y)));
    for (int y = y_begin; y <= y_end; ++y)
        for (int x = x_begin; x <= x_end; ++x)
            if (!detail::separated_by_edge(t[0], t[1], t[2], x, y) && !detail::separated_by_edge(t[1], t[2], t[0], x, y) &&
                !detail::separated_by_edge(t[2], t[0], t[1], x, y))
                visit(x, y);
}

// Whether p lies in triangle t: the same arithmetic as locate(t, p).inside.
bool centre_inside(const Pixel t[3], Pixel p) {
    const double area = detail::cross(t[0], t[1], t[2]);
    if (area == 0) return false;
    const double b0 = detail::cross(p, t[1], t[2]) / area;
    const double b1 = detail::cross(t[0], p, t[2]) / area;
    return b0 >= 0 && b1 >= 0 && 1.0 - b0 - b1 >= 0;
}

// ---------------------------------------------------------------------------
// Chart growing: greedy, flattest faces first, from seeds taken in face order.


// Faces of a chart holding two or more of a face's neighbours move there when
// the chart's normal admits them: it straightens the ragged boundaries that
// noisy normals leave, which would cost texels of padding.  A moved face had
// at most one neighbour in its old chart, so no chart falls apart.
void smooth_boundaries(const Surface& s, std::vector<uint32_t>& chart_of, std::vector<Vec3>& normal_sum,
                       double min_cos) {
    for (int pass = 0; pass < kSmoothingPasses; ++pass) {
        bool moved = false;
        for (uint32_t f = 0; f < s.faces; ++f) {
            if (chart_of[f] == kNone) continue;
            const auto& n = s.across[f];
            for (int k = 0; k < 3; ++k) {
                const uint32_t c = n[k] == kNone ? kNone : chart_of[n[k]];
                if (c == kNone || c == chart_of[f]) continue;
                int shared = 0;
                for (int j = 0; j < 3; ++j) shared += n[j] != kNone && chart_of[n[j]] == c;
                if (shared < 2 || s.normals[f].dot(normal_sum[c].normalized()) < min_cos) continue;
                const double a = s.mesh.triangle_areas[f];
                normal_sum[chart_of[f]] -= a * s.normals[f];
                normal_sum[c] += a * s.normals[f];
                chart_of[f] = c;
                moved = true;
                break;
            }
        }
        if (!moved) break;
    }
}

// Charts grown from seeds taken in face order, nearest faces first (so that
// charts come out round), each face admitted while its normal stays within
// the cone around the chart's mean normal.
std::vector<std::vector<uint32_t>> grow_charts(const Surface& s) {
    const double min_cos = std::cos(kChartConeDegrees * M_PI / 180.0);
    std::vector<uint32_t> chart_of(s.faces, kNone);
    std::vector<Vec3> normal_sum;
    using Candidate = std::pair<double, uint32_t>;  // (priority, face)
    double mean_edge = s.mesh.report.mean_edge_length > 0 ? s.mesh.report.mean_edge_length : 1.0;
    for (uint32_t seed = 0; seed < s.faces; ++seed) {
        if (!s.measured[seed] || chart_of[seed] != kNone) continue;
        const uint32_t id = uint32_t(normal_sum.size());
        normal_sum.push_back(Vec3::Zero());
        Vec3& sum = normal_sum.back();
        std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> front;
        front.push({0.0, seed});
        bool first = true;
        while (!front.empty()) {
            const uint32_t f = front.top().second;
            front.pop();
            if (chart_of[f] != kNone) continue;
            if (!first && s.normals[f].dot(sum.normalized()) < min_cos) continue;
            first = false;
            chart_of[f] = id;
            sum += s.mesh.triangle_areas[f] * s.normals[f];
            const Vec3 updated = sum.normalized();
            for (uint32_t g : s.across[f])
                if (g != kNone && chart_of[g] == kNone) {
                    const double deviation = 1.0 - s.normals[g].dot(updated);
                    const double distance = (s.centroids[g] - s.centroids[seed]).norm() / mean_edge;
                    front.push({deviation + kRoundness * distance, g});
                }
        }
    }
    smooth_boundaries(s, chart_of, normal_sum, min_cos);
    std::vector<std::vector<uint32_t>> charts(normal_sum.size());
    for (uint32_t f = 0; f < s.faces; ++f)
        if (chart_of[f] != kNone) charts[chart_of[f]].push_back(f);
    charts.erase(std::remove_if(charts.begin(), charts.end(), [](const auto& c) { return c.empty(); }), charts.end());
    return charts;
}

// ---------------------------------------------------------------------------
// Flattening by least-squares conformal maps, validated, split when it fails.

struct Chart {
    std::vector<uint32_t> faces;
    std::vector<Vec2> uv;  // 3 per face, in the order of faces
    double area = 0;       // surface area
};

struct Scratch {
    std::vector<int32_t> local_vertex;  // -1 outside the current chart
    std::vector<int32_t> local_face;
};

// LSCM with two far-apart vertices pinned; false when the system is singular.
bool solve_lscm(const Surface& s, const std::vector<uint32_t>& faces, Scratch& scratch, std::vector<Vec2>& uv) {
    const MeshData& m = s.mesh;
    std::vector<uint32_t> verts;
    // The local numbering lives in shared scratch space; clear it on every exit.
    struct Release {
        std::vector<int32_t>& local;
        const std::vector<uint32_t>& verts;
        ~Release() {
            for (uint32_t v : verts) local[v] = -1;
        }
    } release{scratch.local_vertex, verts};
    for (uint32_t f : faces)
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = m.triangles[3 * f + k];
            if (scratch.local_vertex[v] < 0) {
                scratch.local_vertex[v] = int32_t(verts.size());
                verts.push_back(v);
            }
        }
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
    const Vec2 pinned[2] = {Vec2(0, 0), Vec2(span, 0)};

    std::vector<int32_t> column(verts.size());
    int32_t free_count = 0;
    for (uint32_t i = 0; i < verts.size(); ++i) column[i] = (i == pin_a || i == pin_b) ? -1 : free_count++;

    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(faces.size() * 12);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * Eigen::Index(faces.size()));
    const auto add = [&](Eigen::Index row, uint32_t local, int coord, double coef) {
        if (column[local] >= 0)
            entries.emplace_back(row, 2 * column[local] + coord, coef);
        else
            rhs[row] -= coef * pinned[local == pin_a ? 0 : 1][coord];
    };
    for (std::size_t i = 0; i < faces.size(); ++i) {
        const auto q = planar_corners(m, faces[i]);
        const double twice_area = q[1].x() * q[2].y();
        const double scale2 = (q[1] - q[0]).squaredNorm() + (q[2] - q[1]).squaredNorm() + (q[0] - q[2]).squaredNorm();
        // Slivers would dominate the system's conditioning; their shape is
        // checked afterwards like any other triangle's.
        const double w = 1.0 / std::sqrt(std::max(twice_area, 1e-8 * scale2));
        const Eigen::Index re = 2 * Eigen::Index(i), im = re + 1;
        for (int j = 0; j < 3; ++j) {
            const Vec2 e = q[(j + 2) % 3] - q[(j + 1) % 3];
            const double a = e.x() * w, b = e.y() * w;
            const uint32_t local = uint32_t(scratch.local_vertex[m.triangles[3 * faces[i] + j]]);
            // (a + ib)(x + iy): the imaginary part of sum W_j U_j vanishes for a conformal map.
            add(re, local, 0, a);
            add(re, local, 1, -b);
            add(im, local, 0, b);
            add(im, local, 1, a);
        }
    }
    if (free_count == 0 || span <= 0) return false;

    Eigen::SparseMatrix<double> a(rhs.size(), 2 * free_count);
    a.setFromTriplets(entries.begin(), entries.end());
    const Eigen::SparseMatrix<double> normal = a.transpose() * a;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::VectorXd x = solver.solve(a.transpose() * rhs);
    if (solver.info() != Eigen::Success || !x.allFinite()) return false;

    std::vector<Vec2> vertex_uv(verts.size());
    for (uint32_t i = 0; i < verts.size(); ++i)
        vertex_uv[i] = column[i] >= 0 ? Vec2(x[2 * column[i]], x[2 * column[i] + 1]) : pinned[i == pin_a ? 0 : 1];
    uv.resize(3 * faces.size());
    for (std::size_t i = 0; i < faces.size(); ++i)
        for (int k = 0; k < 3; ++k) uv[3 * i + k] = vertex_uv[scratch.local_vertex[m.triangles[3 * faces[i] + k]]];
    return true;
}

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    const double d1 = signed_area(a, b, c), d2 = signed_area(a, b, d);
    const double d3 = signed_area(c, d, a), d4 = signed_area(c, d, b);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// Whether the chart's boundary crosses itself: without flips, the only way
// a flattened chart can overlap itself.
bool boundary_crosses_itself(const MeshData& m, const Chart& c) {
    struct Edge {
        uint64_t key;
        uint32_t a, b;
        Vec2 ua, ub;
    };
    std::vector<Edge> edges;
    edges.reserve(3 * c.faces.size());
    for (std::size_t i = 0; i < c.faces.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[3 * c.faces[i] + k], b = m.triangles[3 * c.faces[i] + (k + 1) % 3];
            edges.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), a, b, c.uv[3 * i + k],
                             c.uv[3 * i + (k + 1) % 3]});
        }
    std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key; });
    std::vector<Edge> boundary;
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j].key == edges[i].key) ++j;
        if (j - i != 2)
            for (std::size_t k = i; k < j; ++k) boundary.push_back(edges[k]);
        i = j;
    }
    if (boundary.size() < 4) return false;
    Vec2 lo = boundary[0].ua, hi = lo;
    for (const Edge& e : boundary) {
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
        const Edge& e = boundary[i];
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
                const Edge& e = boundary[cell[i]];
                const Edge& f = boundary[cell[j]];
                if (e.a == f.a || e.a == f.b || e.b == f.a || e.b == f.b) continue;
                if (segments_cross(e.ua, e.ub, f.ua, f.ub)) return true;
            }
    return false;
}

// Whether the triangles around some vertex turn through more than a full
// circle in uv: a fan folded over itself, which no flip reveals and which
// the boundary test misses at a boundary vertex (its two edges share it).
bool fan_wraps(const MeshData& m, const Chart& c) {
    std::vector<std::pair<uint32_t, double>> angles;
    angles.reserve(3 * c.faces.size());
    for (std::size_t i = 0; i < c.faces.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const Vec2 a = c.uv[3 * i + (k + 1) % 3] - c.uv[3 * i + k], b = c.uv[3 * i + (k + 2) % 3] - c.uv[3 * i + k];
            angles.emplace_back(m.triangles[3 * c.faces[i] + k], std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b)));
        }
    std::sort(angles.begin(), angles.end());
    for (std::size_t i = 0; i < angles.size();) {
        double sum = 0;
        std::size_t j = i;
        for (; j < angles.size() && angles[j].first == angles[i].first; ++j) sum += angles[j].second;
        if (sum > 2 * M_PI * (1 + 1e-9)) return true;
        i = j;
    }
    return false;
}

// Orients the chart counter-clockwise and scales its uv area to its surface
// area; true when no triangle flips, none stretches beyond the bound, no fan
// wraps and the boundary does not cross itself.
bool accept_chart(const MeshData& m, Chart& c, double max_stretch) {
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
    return !fan_wraps(m, c) && !boundary_crosses_itself(m, c);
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

void flatten(const Surface& s, std::vector<uint32_t> faces, double max_stretch, Scratch& scratch,
             std::vector<Chart>& out) {
    Chart c;
    c.faces = std::move(faces);
    for (uint32_t f : c.faces) c.area += s.mesh.triangle_areas[f];
    if (c.faces.size() == 1) {
        const auto q = planar_corners(s.mesh, c.faces[0]);
        c.uv.assign(q.begin(), q.end());
        out.push_back(std::move(c));
        return;
    }
    if (solve_lscm(s, c.faces, scratch, c.uv) && accept_chart(s.mesh, c, max_stretch)) {
        out.push_back(std::move(c));
        return;
    }
    auto halves = split_chart(s, c.faces, scratch);
    flatten(s, std::move(halves.first), max_stretch, scratch, out);
    flatten(s, std::move(halves.second), max_stretch, scratch, out);
}

// Every grown chart flattened (and split) on all threads, largest first so
// that no big one is left for the end; the pieces are kept in grown order,
// so the result does not depend on which thread flattened which.
std::vector<Chart> flatten_all(const Surface& s, std::vector<std::vector<uint32_t>> grown, const AtlasOptions& o) {
    std::vector<uint32_t> order(grown.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return grown[a].size() > grown[b].size(); });
    std::vector<std::vector<Chart>> pieces(grown.size());
    run_chunks(grown.size(), resolve_threads(o.threads), ProgressFn(), [&]() {
        Scratch scratch;
        scratch.local_vertex.assign(s.mesh.vertex_count(), -1);
        scratch.local_face.assign(s.faces, -1);
        return [&, scratch = std::move(scratch)](std::size_t c) mutable {
            const uint32_t i = order[c];
            flatten(s, std::move(grown[i]), o.max_area_stretch, scratch, pieces[i]);
        };
    });
    std::vector<Chart> charts;
    for (auto& list : pieces)
        for (Chart& c : list) charts.push_back(std::move(c));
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

Shape orient(const Chart& c) {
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

Grid quarter_turn(const Grid& g) {
    Grid r;
    r.width = g.height;
    r.height = g.width;
    r.cells.assign(g.cells.size(), 0);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x)
            if (g.at(x, y)) r.cells[std::size_t(x) * r.width + (g.height - 1 - y)] = 1;
    return r;
}

// The coverage grown by `padding` texels right and up, as column spans
// [bottom, top).  Two such footprints are disjoint exactly when their
// coverages are more than `padding` texels apart.
struct Footprint {
    int width = 0, top_max = 0;
    std::vector<int> bottom, top;  // bottom INT_MAX for an empty column
};

Footprint footprint(const Grid& g, int padding) {
    std::vector<int> low(g.width, INT_MAX), high(g.width, -1);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x)
            if (g.at(x, y)) low[x] = std::min(low[x], y), high[x] = std::max(high[x], y);
    Footprint f;
    f.width = g.width + padding;
    f.bottom.assign(f.width, INT_MAX);
    f.top.assign(f.width, INT_MIN);
    for (int x = 0; x < g.width; ++x) {
        if (high[x] < 0) continue;
        for (int c = x; c <= x + padding; ++c) {
            f.bottom[c] = std::min(f.bottom[c], low[x]);
            f.top[c] = std::max(f.top[c], high[x] + padding + 1);
        }
    }
    for (int c = 0; c < f.width; ++c) f.top_max = std::max(f.top_max, f.top[c]);
    return f;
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
constexpr int kParallelWidth = 24;  // narrower footprints are searched on one thread: too quick to share
constexpr int kCoarseSteps = 16;    // the first pass tries a column every 1/16 of the footprint's width

// The best spot of each turn within its window, searched in segments on all
// threads, each pruned by the best top any has found so far.  Only strictly
// worse candidates are pruned, so every turn holding the overall best top
// reports its first column with it, whichever thread searched what; turns
// reporting worse tops may or may not (the callers ignore them).
std::array<Spot, 4> search_windows(const Columns& columns, const Footprint prints[4], const Window windows[4],
                                   int threads) {
    std::atomic<int> global{INT_MAX};
    Spot found[4][kSegments];
    const auto search = [&](std::size_t task) {
        const int turns = int(task / kSegments), segment = int(task % kSegments);
        const Footprint& f = prints[turns];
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
    const bool wide = prints[0].width >= kParallelWidth && prints[1].width >= kParallelWidth;
    run_chunks(4 * kSegments, wide ? threads : 1, ProgressFn(), [&]() { return search; });
    std::array<Spot, 4> best;
    int overall = INT_MAX;
    for (int turns = 0; turns < 4; ++turns) {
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
Spot best_spot(const Columns& columns, const Footprint prints[4], int padding, int threads) {
    Window coarse[4], fine[4];
    for (int turns = 0; turns < 4; ++turns)
        coarse[turns] = {padding, columns.resolution() - prints[turns].width + 1,
                         std::max(1, prints[turns].width / kCoarseSteps)};
    const std::array<Spot, 4> rough = search_windows(columns, prints, coarse, threads);
    for (int turns = 0; turns < 4; ++turns) {
        const Window& c = coarse[turns];
        if (rough[turns].turns >= 0)
            fine[turns] = {std::max(c.from, rough[turns].x - c.step + 1), std::min(c.to, rough[turns].x + c.step), 1};
    }
    const std::array<Spot, 4> exact = search_windows(columns, prints, fine, threads);
    Spot spot;
    for (const Spot& s : exact)
        if (s.top < spot.top) spot = s;
    return spot;
}

// Packs all charts at `scale` texels per surface unit into a strip as wide
// as the square and unbounded upwards; returns the rows used.
int pack(const std::vector<Shape>& shapes, const std::vector<uint32_t>& order, double scale, int resolution,
         int padding, int threads, std::vector<Placement>& placements) {
    Columns columns(resolution, padding);
    placements.assign(shapes.size(), Placement{});
    int height = padding;
    for (uint32_t c : order) {
        Grid grid = coverage(shapes[c], scale);
        Placement& p = placements[c];
        p.grid_width = grid.width;
        p.grid_height = grid.height;
        Footprint prints[4];
        for (int turns = 0; turns < 4; ++turns) {
            if (turns > 0) grid = quarter_turn(grid);
            prints[turns] = footprint(grid, padding);
        }
        const Spot spot = best_spot(columns, prints, padding, threads);
        if (spot.turns < 0) return INT_MAX;  // wider than the square at any turn
        columns.place(prints[spot.turns], spot.x, spot.y);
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
                 const AtlasOptions& o, std::vector<Placement>& placements) {
    const double full = o.resolution / std::sqrt(area);  // every texel covered: an upper bound
    double lo = 0, hi = full, scale = 0.75 * full;
    std::vector<Placement> trial;
    const auto attempt = [&](double s) {
        const int used = pack(shapes, order, s, o.resolution, o.padding, resolve_threads(o.threads), trial);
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
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas: " + std::to_string(shapes.size()) +
                                              " charts do not fit a " + std::to_string(o.resolution) +
                                              "-texel square with padding " + std::to_string(o.padding));
    // The used height is not monotonic in the scale; every fitting try counts.
    for (int i = 0; i < 5; ++i) attempt(std::sqrt(lo * hi));
    return lo;
}

void check_options(const AtlasOptions& o) {
    if (o.resolution < 8 || o.resolution > 65536)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas resolution must be within [8, 65536], got " +
                                              std::to_string(o.resolution));
    if (o.padding < 0 || o.padding > o.resolution / 8)
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas padding must be within [0, resolution / 8], got " +
                                              std::to_string(o.padding));
    if (!(o.max_area_stretch >= 1.05) || !std::isfinite(o.max_area_stretch))
        fail(CPC_ERROR_INVALID_PARAMETER, "atlas max_area_stretch must be finite and at least 1.05");
}

// Singular values of a 2x2 matrix [[a, b], [c, d]], larger first.
std::pair<double, double> singular_values(double a, double b, double c, double d) {
    const double e = (a + d) / 2, f = (a - d) / 2, g = (c + b) / 2, h = (c - b) / 2;
    const double q = std::hypot(e, h), r = std::hypot(f, g);
    return {q + r, std::abs(q - r)};
}

}  // namespace

Atlas generate_atlas(const MeshData& mesh, const AtlasOptions& options) {
    check_options(options);
    const std::size_t faces = mesh.triangles.size() / 3;
    if (faces == 0) fail(CPC_ERROR_EMPTY_MESH, "atlas: the mesh has no triangles");
    const auto step = [&](double fraction) {
        if (options.progress && options.progress(fraction)) fail(CPC_ERROR_CANCELLED, "atlas cancelled by the progress callback");
    };
    const Surface surface = make_surface(mesh);
    step(0.1);

    std::vector<Chart> charts = flatten_all(surface, grow_charts(surface), options);
    attach_degenerate(surface, charts);
    step(0.6);

    std::vector<Shape> shapes;
    shapes.reserve(charts.size());
    double area = 0;
    for (const Chart& c : charts) {
        shapes.push_back(orient(c));
        area += c.area;
    }
    if (!(area > 0)) area = 1;  // only point charts: any scale packs them
    // Largest first, by the longer side of the bounding box, so that small
    // charts fill the gaps the large ones leave.
    std::vector<uint32_t> order(charts.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return std::max(shapes[a].width, shapes[a].height) > std::max(shapes[b].width, shapes[b].height);
    });
    std::vector<Placement> placements;
    const double scale = fit_scale(shapes, order, area, options, placements);
    step(0.7);

    Atlas atlas;
    atlas.corner_uvs.assign(6 * faces, 0.0);
    atlas.triangle_chart.assign(faces, 0);
    const double texel = 1.0 / options.resolution;
    for (uint32_t c = 0; c < charts.size(); ++c) {
        const Placement& p = placements[c];
        for (std::size_t i = 0; i < charts[c].faces.size(); ++i) {
            const uint32_t t = charts[c].faces[i];
            atlas.triangle_chart[t] = c;
            for (int k = 0; k < 3; ++k) {
                const Vec2 q = turn(to_texels(shapes[c].uv[3 * i + k], scale), p.turns, p.grid_width, p.grid_height);
                atlas.corner_uvs[6 * t + 2 * k] = std::clamp((p.x + q.x()) * texel, 0.0, 1.0);
                atlas.corner_uvs[6 * t + 2 * k + 1] = std::clamp((p.y + q.y()) * texel, 0.0, 1.0);
            }
        }
    }
    atlas.quality = measure_atlas(mesh, atlas.corner_uvs, atlas.triangle_chart, options.resolution);
    return atlas;
}

AtlasQuality measure_atlas(const MeshData& mesh, const std::vector<double>& corner_uvs,
                           const std::vector<uint32_t>& triangle_chart, int resolution) {
    const std::size_t faces = mesh.triangles.size() / 3;
    if (corner_uvs.size() != 6 * faces)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: expected " + std::to_string(6 * faces) +
                                              " corner uv values, got " + std::to_string(corner_uvs.size()));
    if (!triangle_chart.empty() && triangle_chart.size() != faces)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: triangle_chart must be empty or hold one chart per triangle");
    if (resolution < 1 || resolution > 65536)
        fail(CPC_ERROR_INVALID_PARAMETER, "measure_atlas: resolution must be within [1, 65536]");
    for (double x : corner_uvs)
        if (!std::isfinite(x)) fail(CPC_ERROR_NONFINITE_VALUE, "measure_atlas: non-finite uv");

    const auto chart_of = [&](std::size_t t) { return triangle_chart.empty() ? 0u : triangle_chart[t]; };
    const auto uv = [&](std::size_t t, int k) { return Vec2(corner_uvs[6 * t + 2 * k], corner_uvs[6 * t + 2 * k + 1]); };
    AtlasQuality q;
    uint32_t chart_count = 0;
    for (std::size_t t = 0; t < faces; ++t) chart_count = std::max(chart_count, chart_of(t) + 1);
    if (!triangle_chart.empty()) {
        std::vector<uint8_t> seen(chart_count, 0);
        for (uint32_t c : triangle_chart) q.charts += !seen[c], seen[c] = 1;
    }

    // Orientation of each chart: the side holding most of its surface area.
    std::vector<double> orientation(chart_count, 0.0);
    std::vector<double> uv_area(faces, 0.0);
    std::vector<uint8_t> measured(faces, 0);
    double total_3d = 0, total_uv = 0;
    for (std::size_t t = 0; t < faces; ++t) {
        measured[t] = has_area(mesh, uint32_t(t));
        if (!measured[t]) continue;
        uv_area[t] = signed_area(uv(t, 0), uv(t, 1), uv(t, 2));
        orientation[chart_of(t)] += uv_area[t] > 0 ? mesh.triangle_areas[t] : uv_area[t] < 0 ? -mesh.triangle_areas[t] : 0;
        total_3d += mesh.triangle_areas[t];
        total_uv += std::abs(uv_area[t]);
    }
    const double normalise = total_uv > 0 ? total_3d / total_uv : 1.0;
    double area_sum = 0, angle_sum = 0;
    q.area_stretch_max = q.angle_stretch_max = 1;
    for (double o : orientation) q.mirrored_charts += o < 0;
    for (std::size_t t = 0; t < faces; ++t) {
        if (!measured[t]) continue;
        const double side = orientation[chart_of(t)] >= 0 ? 1.0 : -1.0;
        if (!(uv_area[t] * side > 0)) ++q.flipped_triangles;
        const double a3 = mesh.triangle_areas[t];
        const double ratio = std::abs(uv_area[t]) * normalise / a3;
        const double area_stretch = ratio > 0 ? std::max(ratio, 1.0 / ratio) : INFINITY;
        // Jacobian of the map from the triangle's plane to uv.
        const auto p = planar_corners(mesh, uint32_t(t));
        const Vec2 du1 = uv(t, 1) - uv(t, 0), du2 = uv(t, 2) - uv(t, 0);
        Eigen::Matrix2d from, to;
        from << p[1].x(), p[2].x(), p[1].y(), p[2].y();
        to << du1.x(), du2.x(), du1.y(), du2.y();
        const Eigen::Matrix2d j = to * from.inverse();
        const auto [big, small] = singular_values(j(0, 0), j(0, 1), j(1, 0), j(1, 1));
        const double angle_stretch = small > 0 ? big / small : INFINITY;
        area_sum += a3 * area_stretch;
        angle_sum += a3 * angle_stretch;
        q.area_stretch_max = std::max(q.area_stretch_max, area_stretch);
        q.angle_stretch_max = std::max(q.angle_stretch_max, angle_stretch);
    }
    if (total_3d > 0) {
        q.area_stretch_mean = area_sum / total_3d;
        q.angle_stretch_mean = angle_sum / total_3d;
    }

    // Per texel: 0 empty, 1 + the chart whose triangle holds its centre, or kShared.
    constexpr uint32_t kShared = std::numeric_limits<uint32_t>::max();
    std::vector<uint32_t> holder(std::size_t(resolution) * resolution, 0);
    std::size_t inside = 0;
    for (std::size_t t = 0; t < faces; ++t) {
        Pixel tri[3];
        for (int k = 0; k < 3; ++k) tri[k] = uv_to_pixel(uv(t, k).x(), uv(t, k).y(), resolution, resolution);
        const uint32_t mine = chart_of(t) + 1;
        touched_texels(tri, resolution, resolution, [&](int x, int y) {
            uint32_t& cell = holder[std::size_t(y) * resolution + x];
            if (cell == mine || cell == kShared || !centre_inside(tri, Pixel{x + 0.5, y + 0.5})) return;
            if (cell == 0) {
                cell = mine, ++inside;
            } else {
                cell = kShared, ++q.overlapping_texels;
            }
        });
    }
    q.efficiency = double(inside) / (double(resolution) * resolution);
    return q;
}

}  // namespace cpc::bake
