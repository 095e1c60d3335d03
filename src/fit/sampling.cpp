// SPDX-License-Identifier: Apache-2.0
#include "fit/sampling.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <random>

#include "geodesic/bounded_dijkstra.hpp"
#include "util/parallel.hpp"

namespace cpc::fit {
namespace {

std::vector<double> log_spaced(double lo, double hi, int count) {
    std::vector<double> v(count);
    for (int i = 0; i < count; ++i) v[i] = lo * std::pow(hi / lo, count > 1 ? double(i) / (count - 1) : 0.0);
    return v;
}

// One centre per occupied cell of a cubic grid whose cells hold about `count` of the surface's
// area each, drawn in the cell by vertex area: stratified, so the centres cover the surface
// evenly and their own scatter adds little to the estimates' errors.
std::vector<uint32_t> draw_centres(const MeshData& mesh, const std::vector<uint8_t>& where, std::size_t count,
                                   uint64_t seed) {
    const double side = std::sqrt(mesh.report.area / double(count));
    const double* lo = mesh.report.bbox_min;
    std::map<std::array<long, 3>, std::vector<uint32_t>> cells;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        if (!where[v] || !(mesh.vertex_areas[v] > 0)) continue;
        const double* p = &mesh.positions[3 * v];
        cells[{long((p[0] - lo[0]) / side), long((p[1] - lo[1]) / side), long((p[2] - lo[2]) / side)}].push_back(v);
    }
    std::mt19937_64 rng(seed);
    std::vector<uint32_t> centres;
    for (const auto& [key, members] : cells) {
        double total = 0;
        for (uint32_t v : members) total += mesh.vertex_areas[v];
        double u = std::uniform_real_distribution<double>(0.0, total)(rng);
        std::size_t k = 0;
        while (k + 1 < members.size() && (u -= mesh.vertex_areas[members[k]]) > 0) ++k;
        centres.push_back(members[k]);
    }
    return centres;
}

}  // namespace

std::vector<uint8_t> interior_vertices(const MeshData& mesh, double margin) {
    std::map<std::pair<uint32_t, uint32_t>, int> edge_faces;
    for (std::size_t t = 0; t + 2 < mesh.triangles.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = mesh.triangles[t + k], b = mesh.triangles[t + (k + 1) % 3];
            if (a != b) ++edge_faces[{std::min(a, b), std::max(a, b)}];
        }
    std::vector<uint32_t> seeds;
    for (const auto& [edge, faces] : edge_faces)
        if (faces == 1) seeds.push_back(edge.first), seeds.push_back(edge.second);
    std::vector<uint8_t> interior(mesh.used);
    if (seeds.empty()) return interior;
    const std::vector<float> zeros(seeds.size(), 0.0f);
    BoundedDijkstra dijkstra(CsrGraph{mesh.row_offsets.data(), mesh.neighbours.data(), mesh.edge_lengths.data(),
                                      mesh.vertex_count()});
    dijkstra.run_seeds(seeds.data(), zeros.data(), seeds.size(), float(margin), [&](uint32_t v, float) { interior[v] = 0; });
    return interior;
}

Samples sample_centres(const MeshData& mesh, const std::vector<double>& x, const SampleSetup& setup) {
    Samples s;
    const std::vector<uint8_t>& where = setup.interior.empty() ? mesh.used : setup.interior;
    double w = 0, sx = 0, sq = 0;
    for (std::size_t v = 0; v < x.size(); ++v)
        if (where[v]) w += mesh.vertex_areas[v], sx += mesh.vertex_areas[v] * x[v];
    s.mean = sx / w;
    for (std::size_t v = 0; v < x.size(); ++v)
        if (where[v]) sq += mesh.vertex_areas[v] * std::exp(x[v] - s.mean);
    s.mean_q = sq / w * std::exp(s.mean);
    s.edges = log_spaced(setup.d_min, setup.d_max, setup.bins + 1);
    s.radii = log_spaced(setup.d_min * 2, setup.d_max / 2, setup.radii);
    const std::vector<uint32_t> vertices = draw_centres(mesh, where, setup.centres, setup.seed);
    s.centres.resize(vertices.size());
    const double log_lo = std::log(setup.d_min), log_step = std::log(setup.d_max / setup.d_min) / setup.bins;
    const double q_scale = std::exp(s.mean) / s.mean_q;  // Q / E[Q] = exp(x - m) * q_scale
    run_chunks(vertices.size(), resolve_threads(setup.threads), ProgressFn(), [&]() {
        return [&, front = BoundedFront(mesh, setup.metric)](std::size_t i) mutable {
            CentreSums& c = s.centres[i];
            c.vertex = vertices[i];
            c.cov.assign(setup.bins, 0.0), c.weight.assign(setup.bins, 0.0), c.dist.assign(setup.bins, 0.0);
            std::vector<double> bq(s.radii.size(), 0.0), bw(s.radii.size(), 0.0);
            const double xc = x[c.vertex] - s.mean;
            front.run(c.vertex, float(setup.d_max), [&](uint32_t y, float d) {
                const double a = mesh.vertex_areas[y], q = std::exp(x[y] - s.mean) * q_scale;
                for (std::size_t k = s.radii.size(); k-- > 0 && d < s.radii[k];) bq[k] += a * q, bw[k] += a;
                if (d < setup.d_min) return;
                const int b = std::min(setup.bins - 1, int((std::log(double(d)) - log_lo) / log_step));
                c.cov[b] += a * xc * (x[y] - s.mean), c.weight[b] += a, c.dist[b] += a * d;
            });
            c.ball_q.resize(s.radii.size());
            for (std::size_t k = 0; k < s.radii.size(); ++k) c.ball_q[k] = bw[k] > 0 ? bq[k] / bw[k] : 1.0;
        };
    });
    return s;
}

}  // namespace cpc::fit
