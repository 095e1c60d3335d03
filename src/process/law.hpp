// SPDX-License-Identifier: Apache-2.0
// The multiplier laws of MODEL.md §3: sampling ln W from uniforms, the
// moment function M(s) = E[W^s], and the moments of ln W.
#pragma once

#include <string>

#include "util/philox.hpp"

namespace cpc {

enum class LawKind { LogNormal = 0, LogPoisson = 1, Gamma = 2, Uniform = 3, TwoPoint = 4 };

struct Law {
    LawKind kind = LawKind::LogNormal;
    double sigma = 0.4;                 // log-normal
    double lp_lambda = 1.0, lp_beta = 0.7;  // log-Poisson
    double gamma_k = 4.0;               // gamma
    double uniform_a = 0.5;             // uniform
    double tp_w1 = 0.5, tp_w2 = 1.5;    // two-point

    // Throws INVALID_PARAMETER naming the offending parameter.
    void validate() const;
    const char* name() const;
    double two_point_p() const { return (tp_w2 - 1.0) / (tp_w2 - tp_w1); }
    double moment(double s) const;        // M(s) = E[W^s]
    double mean_log() const;              // E[ln W]
    double mean_log_squared() const;      // E[(ln W)^2]
    double sample_log(PhiloxStream& rng) const;  // one draw of ln W
    kc::cpc_law_desc descriptor() const;          // the constants the samplers use
};

// Parses "lognormal", "logpoisson", "gamma", "uniform", "twopoint".
bool parse_law(const std::string& name, LawKind& kind);

}  // namespace cpc
