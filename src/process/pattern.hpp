// SPDX-License-Identifier: Apache-2.0
// The patterns f(rho) of MODEL.md §4, supported on rho in [0, 1).
#pragma once

#include <cmath>
#include <string>

#include "util/kernel_code.hpp"

namespace cpc {

enum class PatternKind { Disk = 0, Cone = 1, Smooth = 2, Gaussian = 3 };

// The engines' single-precision value (kernels/cascade.cl).
inline float pattern_value(PatternKind kind, float rho) { return kc::cpc_pattern(int(kind), rho); }

const char* pattern_name(PatternKind kind);
bool parse_pattern(const std::string& name, PatternKind& kind);

// f(rho) in double precision, for quadratures.
inline double pattern_value_exact(PatternKind kind, double rho) {
    switch (kind) {
        case PatternKind::Disk: return 1.0;
        case PatternKind::Cone: return 1.0 - rho;
        case PatternKind::Smooth: return (1.0 - rho * rho) * (1.0 - rho * rho);
        case PatternKind::Gaussian: return std::exp(-4.5 * rho * rho);
    }
    return 0.0;
}

// int_0^1 g(f(rho)) rho drho by composite Simpson on 4096 intervals.
template <class G>
double pattern_integral(PatternKind kind, G g) {
    const int n = 4096;
    double sum = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double rho = double(i) / n;
        const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        sum += w * g(pattern_value_exact(kind, rho)) * rho;
    }
    return sum / (3.0 * n);
}

}  // namespace cpc
