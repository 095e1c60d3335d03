// SPDX-License-Identifier: Apache-2.0
#include "mesh/differential.hpp"

#include <algorithm>
#include <cmath>

#include "util/union_find.hpp"
#include "util/vec3.hpp"

namespace cpc {

std::vector<double> vertex_normals(const MeshData& mesh) {
    std::vector<double> sums(mesh.positions.size(), 0.0);
    for (std::size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) {
        const uint32_t* c = &mesh.triangles[t];
        const Vec3 p0 = load(mesh.positions, c[0]);
        // |cross| is twice the area: the area weighting for free.
        const Vec3 w = cross(load(mesh.positions, c[1]) - p0, load(mesh.positions, c[2]) - p0);
        for (int k = 0; k < 3; ++k) store(sums, c[k], load(sums, c[k]) + w);
    }
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        const Vec3 s = load(sums, v);
        const double len = norm(s);
        store(sums, v, len > 0 ? (1.0 / len) * s : Vec3{});
    }
    return sums;
}

std::vector<double> curvature_directions(const MeshData& mesh, bool most) {
    const std::vector<double> normals = vertex_normals(mesh);
    std::vector<double> out(mesh.positions.size(), 0.0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        const Vec3 n = load(normals, v), p = load(mesh.positions, v);
        const uint32_t begin = mesh.row_offsets[v], end = mesh.row_offsets[v + 1];
        if (norm(n) == 0 || end - begin < 3) continue;
        const Vec3 e1 = any_perpendicular(n), e2 = cross(n, e1);
        // Least squares for the height over the tangent plane, h = a u^2 + b u w + c w^2:
        // its Hessian is the shape operator in (e1, e2).
        double m[3][3] = {}, rhs[3] = {};
        for (uint32_t e = begin; e < end; ++e) {
            const Vec3 d = load(mesh.positions, mesh.neighbours[e]) - p;
            const double u = dot(d, e1), w = dot(d, e2), h = dot(d, n);
            const double row[3] = {u * u, u * w, w * w};
            for (int i = 0; i < 3; ++i) {
                rhs[i] += row[i] * h;
                for (int j = 0; j < 3; ++j) m[i][j] += row[i] * row[j];
            }
        }
        const auto det3 = [](const double a[3][3]) {
            return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                   a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        };
        const double det = det3(m), scale = m[0][0] + m[1][1] + m[2][2];
        if (!(std::fabs(det) > 1e-12 * scale * scale * scale)) continue;  // the ring does not pin a quadric
        double coef[3];
        for (int k = 0; k < 3; ++k) {  // Cramer's rule
            double mk[3][3];
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) mk[i][j] = j == k ? rhs[i] : m[i][j];
            coef[k] = det3(mk) / det;
        }
        // Shape operator [[2a, b], [b, 2c]]: the eigenvector of the larger eigenvalue lies at
        // angle theta; the bending's size is the eigenvalue's magnitude, whatever the normals' side.
        const double a = coef[0], b = coef[1], c = coef[2];
        const double mean = a + c, spread = std::hypot(a - c, b), theta = 0.5 * std::atan2(b, a - c);
        const bool first_bends_most = std::fabs(mean + spread) >= std::fabs(mean - spread);
        const double angle = first_bends_most == most ? theta : theta + 1.5707963267948966;
        store(out, v, std::cos(angle) * e1 + std::sin(angle) * e2);
    }
    return out;
}

// Crease normals.
namespace {

using Vec = std::array<double, 3>;

Vec face_cross(const MeshData& m, std::size_t t) {  // twice the area times the unit normal
    const double* a = &m.positions[3 * std::size_t(m.triangles[3 * t])];
    const double* b = &m.positions[3 * std::size_t(m.triangles[3 * t + 1])];
    const double* c = &m.positions[3 * std::size_t(m.triangles[3 * t + 2])];
    const Vec u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

double length(const Vec& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void add(Vec& into, const Vec& v) {
    for (int k = 0; k < 3; ++k) into[k] += v[k];
}

bool normalise(Vec& v) {
    const double l = length(v);
    if (!(l > 0) || !std::isfinite(l)) return false;
    for (double& x : v) x /= l;
    return true;
}

// Joins the corners at both ends of every smooth manifold edge.  An edge's halves meet in the
// bucket of its lower vertex (a counting sort, in corner order), sorted there by the higher one:
// small sorts in place of one of every half-edge.
void join_smooth_edges(const MeshData& m, const std::vector<Vec>& unit, double min_cos, UnionFind& fans) {
    struct Half {
        uint32_t other, corner, next;  // the edge runs from corner to next; other: its higher vertex
        bool forward;
    };
    const std::size_t corners = m.triangles.size() / 3 * 3;
    auto next_of = [](uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; };
    std::vector<uint32_t> start(m.vertex_count() + 1, 0);
    for (uint32_t c = 0; c < corners; ++c) {
        const uint32_t a = m.triangles[c], b = m.triangles[next_of(c)];
        if (a != b) ++start[std::min(a, b) + 1];
    }
    for (std::size_t v = 0; v < m.vertex_count(); ++v) start[v + 1] += start[v];
    std::vector<Half> half(start.back());
    {
        std::vector<uint32_t> fill(start.begin(), start.end() - 1);
        for (uint32_t c = 0; c < corners; ++c) {
            const uint32_t a = m.triangles[c], b = m.triangles[next_of(c)];
            if (a != b) half[fill[std::min(a, b)]++] = {std::max(a, b), c, next_of(c), a < b};
        }
    }
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        Half* const begin = half.data() + start[v];
        Half* const end = half.data() + start[v + 1];
        std::sort(begin, end, [](const Half& x, const Half& y) {
            return x.other != y.other ? x.other < y.other : x.corner < y.corner;
        });
        for (Half* i = begin; i != end;) {
            Half* j = i;
            while (j != end && j->other == i->other) ++j;
            if (j - i == 2 && i[0].forward != i[1].forward) {
                const Half &p = i[0], &q = i[1];
                const Vec &n = unit[p.corner / 3], &o = unit[q.corner / 3];
                if (n[0] * o[0] + n[1] * o[1] + n[2] * o[2] >= min_cos) {
                    fans.unite(p.corner, q.next);  // opposite directions: p's start is q's end
                    fans.unite(p.next, q.corner);
                }
            }
            i = j;
        }
    }
}

}  // namespace

CornerNormals crease_normals(const MeshData& m, double crease_degrees) {
    const std::size_t faces = m.triangles.size() / 3, corners = 3 * faces;
    std::vector<Vec> weighted(faces), unit(faces);
    std::vector<Vec> vertex_sum(m.vertex_count(), Vec{0, 0, 0});
    for (std::size_t t = 0; t < faces; ++t) {
        weighted[t] = face_cross(m, t);
        unit[t] = weighted[t];
        if (!normalise(unit[t])) unit[t] = {0, 0, 0};  // never within the cone: no smooth edges
        if (!std::isfinite(length(weighted[t]))) weighted[t] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) add(vertex_sum[m.triangles[3 * t + k]], weighted[t]);
    }
    UnionFind fans(corners);
    join_smooth_edges(m, unit, std::cos(crease_degrees * M_PI / 180.0), fans);

    std::vector<Vec> fan_sum(corners, Vec{0, 0, 0});
    for (uint32_t c = 0; c < corners; ++c) add(fan_sum[fans.find(c)], weighted[c / 3]);
    CornerNormals out;
    out.corner.resize(corners);
    std::vector<uint32_t> number(corners, UINT32_MAX);
    for (uint32_t c = 0; c < corners; ++c) {
        const uint32_t root = fans.find(c);
        if (number[root] == UINT32_MAX) {
            Vec n = fan_sum[root];
            if (!normalise(n)) {
                n = vertex_sum[m.triangles[c]];
                if (!normalise(n)) n = {0, 0, 1};
            }
            number[root] = uint32_t(out.normals.size());
            out.normals.push_back(n);
        }
        out.corner[c] = number[root];
    }
    return out;
}

// Curvatures.
namespace {

constexpr double kPi = 3.14159265358979323846;

// One triangle's corners: the edge opposite each, the cotangent and the angle there.
struct Corners {
    double e[3][3];  // e[i]: the edge opposite corner i, from corner i+1 to i+2
    double cot[3], angle[3], len2[3];
    bool obtuse = false;
};

Corners corners_of(const MeshData& mesh, std::size_t t) {
    Corners g;
    const uint32_t* c = &mesh.triangles[3 * t];
    auto at = [&](uint32_t v, int k) { return mesh.positions[3 * std::size_t(v) + std::size_t(k)]; };
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) g.e[i][k] = at(c[(i + 2) % 3], k) - at(c[(i + 1) % 3], k);
    const double twice_area = 2.0 * mesh.triangle_areas[t];
    for (int i = 0; i < 3; ++i) {
        const double* a = g.e[(i + 1) % 3];
        const double* b = g.e[(i + 2) % 3];
        const double dot = -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
        g.cot[i] = dot / twice_area;
        g.angle[i] = std::atan2(twice_area, dot);
        g.len2[i] = g.e[i][0] * g.e[i][0] + g.e[i][1] * g.e[i][1] + g.e[i][2] * g.e[i][2];
        g.obtuse |= dot < 0;
    }
    return g;
}

// Mixed Voronoi areas (Meyer et al. 2003): a third of the area would bias
// vertices of unusual valence.
std::vector<double> mixed_areas(const MeshData& mesh) {
    std::vector<double> area(mesh.vertex_count(), 0.0);
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const uint32_t* c = &mesh.triangles[3 * t];
        const Corners g = corners_of(mesh, t);
        for (int i = 0; i < 3; ++i) {
            if (g.obtuse)
                area[c[i]] += mesh.triangle_areas[t] * (g.cot[i] < 0 ? 0.5 : 0.25);
            else  // the Voronoi part: the two edges at corner i, each with the cot of the angle it faces
                area[c[i]] += (g.len2[(i + 1) % 3] * g.cot[(i + 1) % 3] + g.len2[(i + 2) % 3] * g.cot[(i + 2) % 3]) / 8.0;
        }
    }
    return area;
}

}  // namespace

std::vector<double> mean_curvature(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const std::vector<double> area = mixed_areas(mesh);
    std::vector<double> laplacian(3 * n, 0.0), normal(3 * n, 0.0);
    auto at = [&](uint32_t v, int k) { return mesh.positions[3 * std::size_t(v) + std::size_t(k)]; };
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const uint32_t* c = &mesh.triangles[3 * t];
        const Corners g = corners_of(mesh, t);
        double face_normal[3];
        for (int k = 0; k < 3; ++k)
            face_normal[k] = g.e[2][(k + 1) % 3] * g.e[0][(k + 2) % 3] - g.e[2][(k + 2) % 3] * g.e[0][(k + 1) % 3];
        for (int i = 0; i < 3; ++i) {
            // The cot of the angle at corner i weighs the edge it faces.
            const uint32_t p = c[(i + 1) % 3], q = c[(i + 2) % 3];
            for (int k = 0; k < 3; ++k) {
                const double d = at(q, k) - at(p, k);
                laplacian[3 * std::size_t(p) + std::size_t(k)] += 0.5 * g.cot[i] * d;
                laplacian[3 * std::size_t(q) + std::size_t(k)] -= 0.5 * g.cot[i] * d;
            }
        }
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) normal[3 * std::size_t(c[i]) + std::size_t(k)] += face_normal[k];
    }
    // The Laplacian of the positions is -2 H n per unit area.
    std::vector<double> h(n, 0.0);
    for (std::size_t v = 0; v < n; ++v) {
        if (!(area[v] > 0)) continue;
        const double* l = &laplacian[3 * v];
        const double* nv = &normal[3 * v];
        const double nn = std::sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
        const double magnitude = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) / (2.0 * area[v]);
        const double along = nn > 0 ? (l[0] * nv[0] + l[1] * nv[1] + l[2] * nv[2]) / nn : 0.0;
        h[v] = along > 0 ? -magnitude : magnitude;
    }
    return h;
}

std::vector<double> gaussian_curvature(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const std::vector<double> area = mixed_areas(mesh);
    std::vector<double> angles(n, 0.0);
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const Corners g = corners_of(mesh, t);
        for (int i = 0; i < 3; ++i) angles[mesh.triangles[3 * t + std::size_t(i)]] += g.angle[i];
    }
    std::vector<double> K(n, 0.0);
    for (std::size_t v = 0; v < n; ++v) {
        // A closed fan has as many triangles as neighbours; anywhere else the
        // angle defect measures the boundary's bending, not the surface's.
        const uint32_t fan = mesh.corner_offsets[v + 1] - mesh.corner_offsets[v];
        const uint32_t ring = mesh.row_offsets[v + 1] - mesh.row_offsets[v];
        if (area[v] > 0 && fan == ring) K[v] = (2.0 * kPi - angles[v]) / area[v];
    }
    return K;
}

}  // namespace cpc
