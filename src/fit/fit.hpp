// SPDX-License-Identifier: Apache-2.0
// The inverse problem: from ln Q per vertex, the cascade that made it.  The
// log-covariance gives c E[(ln W)^2], l and L (fit_disk_covariance), the
// cumulants of ln Q the law (laws.hpp), the coarse-grained moments tau(q) the
// check; standard errors are a jackknife over spatial blocks 2L wide, since
// one realisation is log-correlated (MODEL.md §7).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geodesic/bounded_front.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc::fit {

struct FitOptions {
    MetricKind metric = MetricKind::Fmm;
    std::size_t centres = 300;
    uint64_t seed = 1;
    double max_distance = 0;   // farthest pair distance measured, mesh units (> 0)
    double law_threshold = 2;  // log-Poisson when the third cumulant lies this many s.e. off the log-normal's
    int threads = 0;
};

struct Value {
    double value = 0, se = 0;  // se NaN when there are fewer than two blocks
};

struct FitResult {
    bool logpoisson = false;
    double law_z = 0;           // (k3 - the log-normal's k3) / its s.e.
    std::string reason;
    Value s, l, L, c, sigma, lp_lambda, lp_beta;
    Value mean_q, mean_log_q, var_log_q, k3, k3_lognormal, jensen;
    std::vector<double> tau_q;  // the orders of the moments
    std::vector<Value> tau;     // coarse-grained
    std::vector<double> tau_model;
    std::vector<double> bin_distance, bin_model;  // d = 0 first: the variance
    std::vector<Value> bin_covariance;
    double covariance_chi2 = 0, tau_chi2 = 0;
    int covariance_dof = 0, tau_dof = 0;
    std::size_t blocks = 0, centres = 0, vertices = 0;
    double block_size = 0;
    double L_max = 0;  // the largest L the fronts measured allow
};

// Throws Error(INVALID_PARAMETER) when the values cannot be fitted (constant,
// too few vertices, no covariance that falls to zero within max_distance).
FitResult fit_texture(const MeshData& mesh, const std::vector<double>& log_q, const FitOptions& options);

}  // namespace cpc::fit
