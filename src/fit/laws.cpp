// SPDX-License-Identifier: Apache-2.0
#include "fit/laws.hpp"

#include <algorithm>
#include <cmath>

namespace cpc::fit {

LogMoments lognormal_moments(double sigma) {
    const double v = sigma * sigma, mu = -v / 2;
    return {mu, v + mu * mu, mu * mu * mu + 3 * mu * v};
}

LogMoments logpoisson_moments(double lambda, double beta) {
    // ln W = a + b X, X ~ Poisson(lambda): central moments lambda b^2 and lambda b^3.
    const double b = std::log(beta), mean = lambda * (1 - beta + b);
    const double var = lambda * b * b, third = lambda * b * b * b;
    return {mean, var + mean * mean, third + 3 * var * mean + mean * mean * mean};
}

LawFit fit_lognormal(const Cumulants& k) {
    LawFit f;
    const double v = k.J > 0 ? 2 * (k.k2 / k.J - 2) : 0;
    f.sigma = std::clamp(std::sqrt(std::max(v, 0.0)), 0.02, 3.0);
    f.rate = k.k2 / lognormal_moments(f.sigma).m2;
    return f;
}

LawFit lognormal_with_rate(const Cumulants& k, double rate) {
    // sigma^2 + sigma^4 / 4 = m2: (sigma^2 / 2 + 1)^2 = m2 + 1.
    LawFit f;
    f.rate = rate;
    f.sigma = std::sqrt(2 * (std::sqrt(k.k2 / rate + 1) - 1));
    return f;
}

double lognormal_k3(const Cumulants& k) {
    const LawFit f = fit_lognormal(k);
    return f.rate * lognormal_moments(f.sigma).m3;
}

namespace {

double logpoisson_misfit(const Cumulants& k, double lambda, double beta) {
    const LogMoments m = logpoisson_moments(lambda, beta);
    const double r2 = -m.m2 / m.m1, r3 = -m.m3 / m.m1;
    const double e2 = r2 / (k.k2 / k.J) - 1, e3 = (r3 - k.k3 / k.J) / std::max(std::fabs(k.k3 / k.J), 1e-3);
    return e2 * e2 + e3 * e3;
}

}  // namespace

LawFit fit_logpoisson(const Cumulants& k) {
    // A grid in (ln lambda, beta), refined three times around the best point.
    double lo_a = std::log(0.02), hi_a = std::log(50.0), lo_b = 0.02, hi_b = 0.98;
    double best = INFINITY, best_a = 0, best_b = 0.5;
    const int n = 40;
    for (int level = 0; level < 4; ++level) {
        for (int i = 0; i <= n; ++i)
            for (int j = 0; j <= n; ++j) {
                const double a = lo_a + (hi_a - lo_a) * i / n, b = lo_b + (hi_b - lo_b) * j / n;
                const double e = logpoisson_misfit(k, std::exp(a), b);
                if (e < best) best = e, best_a = a, best_b = b;
            }
        const double wa = 2 * (hi_a - lo_a) / n, wb = 2 * (hi_b - lo_b) / n;
        lo_a = std::max(std::log(0.02), best_a - wa), hi_a = std::min(std::log(50.0), best_a + wa);
        lo_b = std::max(0.02, best_b - wb), hi_b = std::min(0.98, best_b + wb);
    }
    LawFit f;
    f.lambda = std::exp(best_a);
    f.beta = best_b;
    f.rate = k.k2 / logpoisson_moments(f.lambda, f.beta).m2;
    return f;
}

}  // namespace cpc::fit
