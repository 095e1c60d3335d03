#include "process/poisson.hpp"

#include <cmath>

namespace cpc {

uint64_t sample_poisson(double mean, PhiloxStream& rng) {
    if (!(mean > 0.0)) return 0;
    if (mean < 10.0) {
        // Inversion by sequential search: exact, and one uniform per draw.
        const double u = rng.uniform();
        double p = std::exp(-mean), cdf = p;
        uint64_t k = 0;
        while (u > cdf) {
            ++k;
            p *= mean / double(k);
            const double next = cdf + p;
            if (next == cdf) break;  // the tail is below double resolution
            cdf = next;
        }
        return k;
    }
    // PTRS (W. Hormann, "The transformed rejection method for generating
    // Poisson random variables", 1993).
    const double slam = std::sqrt(mean), loglam = std::log(mean);
    const double b = 0.931 + 2.53 * slam;
    const double a = -0.059 + 0.02483 * b;
    const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
    const double vr = 0.9277 - 3.6224 / (b - 2.0);
    for (;;) {
        const double u = rng.uniform() - 0.5;
        const double v = rng.uniform();
        const double us = 0.5 - std::fabs(u);
        const double k = std::floor((2.0 * a / us + b) * u + mean + 0.43);
        if (us >= 0.07 && v <= vr) return uint64_t(k);
        if (k < 0.0 || (us < 0.013 && v > us)) continue;
        if (std::log(v) + std::log(inv_alpha) - std::log(a / (us * us) + b) <=
            -mean + k * loglam - std::lgamma(k + 1.0))
            return uint64_t(k);
    }
}

}  // namespace cpc
