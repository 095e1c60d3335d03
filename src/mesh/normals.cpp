// SPDX-License-Identifier: Apache-2.0
#include "mesh/normals.hpp"

#include <algorithm>
#include <cmath>

#include "util/union_find.hpp"

namespace cpc {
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

// Joins the corners at both ends of every smooth manifold edge.
void join_smooth_edges(const MeshData& m, const std::vector<Vec>& unit, double min_cos, UnionFind& fans) {
    struct Half {
        uint64_t key;
        uint32_t corner, next;  // the edge runs from corner to next
        bool forward;
    };
    const std::size_t faces = m.triangles.size() / 3;
    std::vector<Half> half;
    half.reserve(3 * faces);
    for (uint32_t t = 0; t < faces; ++t)
        for (uint32_t k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[3 * t + k], b = m.triangles[3 * t + (k + 1) % 3];
            if (a == b) continue;
            half.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), 3 * t + k, 3 * t + (k + 1) % 3, a < b});
        }
    std::sort(half.begin(), half.end(),
              [](const Half& x, const Half& y) { return x.key != y.key ? x.key < y.key : x.corner < y.corner; });
    for (std::size_t i = 0; i < half.size();) {
        std::size_t j = i;
        while (j < half.size() && half[j].key == half[i].key) ++j;
        if (j - i == 2 && half[i].forward != half[i + 1].forward) {
            const Half &p = half[i], &q = half[i + 1];
            const Vec &n = unit[p.corner / 3], &o = unit[q.corner / 3];
            if (n[0] * o[0] + n[1] * o[1] + n[2] * o[2] >= min_cos) {
                fans.unite(p.corner, q.next);  // opposite directions: p's start is q's end
                fans.unite(p.next, q.corner);
            }
        }
        i = j;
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

}  // namespace cpc
