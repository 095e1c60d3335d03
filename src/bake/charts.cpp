// SPDX-License-Identifier: Apache-2.0
#include "bake/charts.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <utility>

namespace cpc::bake {
namespace {

// Faces stay within this angle of their chart's mean normal, so that a chart
// is close to a height field over its plane and flattens without folds.
constexpr double kChartConeDegrees = 60.0;

// Growth takes the candidate with the least normal deviation plus this much
// per mean edge length of distance from the seed: charts come out rounder,
// which packs with less waste and less padding per texel (0.17 rather than
// 0.05: the bunny 70.7% of texels rather than 68.8%, the camel head 69.9%
// rather than 67.8%; from 0.12 to 0.3 the figures move by 2 to 4 points).
constexpr double kRoundness = 0.17;

// Passes of boundary straightening after growth.
constexpr int kSmoothingPasses = 5;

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

}  // namespace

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

std::vector<std::vector<uint32_t>> grow_charts(const Surface& s, const Phase& phase) {
    const double min_cos = std::cos(kChartConeDegrees * M_PI / 180.0);
    std::vector<uint32_t> chart_of(s.faces, kNone);
    std::vector<Vec3> normal_sum;
    using Candidate = std::pair<double, uint32_t>;  // (priority, face)
    double mean_edge = s.mesh.report.mean_edge_length > 0 ? s.mesh.report.mean_edge_length : 1.0;
    for (uint32_t seed = 0; seed < s.faces; ++seed) {
        phase.every(seed, s.faces, 4096);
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

}  // namespace cpc::bake
