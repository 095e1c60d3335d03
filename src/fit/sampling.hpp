// SPDX-License-Identifier: Apache-2.0
// What the fit measures around sample centres: for each, the covariance sums
// of ln Q with the vertices in log-spaced distance bins, and the mean of Q
// over geodesic balls of log-spaced radii (the coarse-graining of tau(q)).
// Sums per centre, so that spatial blocks can leave centres out.
#pragma once

#include <cstdint>
#include <vector>

#include "geodesic/bounded_front.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::fit {

struct CentreSums {
    uint32_t vertex = 0;
    std::vector<double> cov, weight, dist;  // per bin: sum w (x_c - m)(x_y - m), sum w, sum w d
    std::vector<double> ball_q;             // per radius: area-weighted mean of Q / E[Q] over the ball
};

struct Samples {
    double mean = 0;            // area-weighted mean m of ln Q over the used vertices
    double mean_q = 0;          // area-weighted mean of Q
    std::vector<double> edges;  // bin edges, log-spaced
    std::vector<double> radii;  // ball radii, log-spaced
    std::vector<CentreSums> centres;
};

struct SampleSetup {
    MetricKind metric = MetricKind::Fmm;
    std::size_t centres = 300;
    uint64_t seed = 1;
    double d_min = 0, d_max = 0;  // the distances covered
    int bins = 28, radii = 16;
    int threads = 0;
    // Where centres and one-point moments are taken (1 per vertex), or empty: every used vertex.
    // Farther than L from a boundary, a centre sees every multiplier it shares with a partner.
    std::vector<uint8_t> interior;
};

// 1 for the used vertices farther than `margin` from every boundary edge along the edges
// (which overestimate the distance by a few per cent).
std::vector<uint8_t> interior_vertices(const MeshData& mesh, double margin);

// About setup.centres centres, stratified over the surface, drawn with the seed; fronts out to d_max.  x is ln Q
// per vertex (unused vertices ignored).  The same for any thread count.
Samples sample_centres(const MeshData& mesh, const std::vector<double>& x, const SampleSetup& setup);

}  // namespace cpc::fit
