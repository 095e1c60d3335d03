// SPDX-License-Identifier: Apache-2.0
#include "fit/disk_covariance.hpp"

#include <algorithm>
#include <cmath>

namespace cpc::fit {
namespace {

constexpr double pi = 3.14159265358979323846;

// H(u) = int_u^1 h(t) / t dt with h(t) = 2 acos(t) - 2 t sqrt(1 - t^2) (the lens
// area over r^2 at t = d / 2r), tabulated in s = ln u: the covariance is then
// s [H(d / 2L) - H(d / 2a)] (dr / r = -du / u).
class LensIntegral {
public:
    LensIntegral() : table_(steps + 1, 0.0) {
        auto f = [](double s) {
            const double t = std::exp(s);
            return 2 * std::acos(std::min(1.0, t)) - 2 * t * std::sqrt(std::max(0.0, 1 - t * t));
        };
        for (int i = 1; i <= steps; ++i) {  // Simpson on each step, from s = 0 down
            const double a = -(i - 1) * ds, b = -i * ds;
            table_[i] = table_[i - 1] + ds / 6 * (f(a) + 4 * f((a + b) / 2) + f(b));
        }
    }
    double operator()(double u) const {
        if (u >= 1) return 0.0;
        const double x = -std::log(u) / ds;
        if (x >= steps) return table_[steps] + pi * (-std::log(u) - steps * ds);  // h -> pi as u -> 0
        const int i = int(x);
        return table_[i] + (x - i) * (table_[i + 1] - table_[i]);
    }

private:
    static constexpr int steps = 12000;
    static constexpr double ds = 0.0025;  // down to u = e^-30
    std::vector<double> table_;
};

const LensIntegral& lens_integral() {
    static const LensIntegral h;
    return h;
}

// s and offset <= 0 minimising sum w (y - s g - offset)^2; the residual in rss.
CovarianceFit solve_linear(const std::vector<double>& g, const std::vector<double>& y, const std::vector<double>& w) {
    double sw = 0, sg = 0, sy = 0, sgg = 0, sgy = 0, syy = 0;
    for (size_t i = 0; i < g.size(); ++i)
        sw += w[i], sg += w[i] * g[i], sy += w[i] * y[i], sgg += w[i] * g[i] * g[i], sgy += w[i] * g[i] * y[i],
            syy += w[i] * y[i] * y[i];
    const double det = sw * sgg - sg * sg;
    CovarianceFit f;
    f.rss = INFINITY;
    if (!(det > 0)) return f;
    f.s = (sw * sgy - sg * sy) / det;
    f.offset = (sgg * sy - sg * sgy) / det;
    if (f.offset > 0) f.offset = 0, f.s = sgy / sgg;
    if (!(f.s > 0)) return f;
    f.rss = syy - 2 * f.s * sgy - 2 * f.offset * sy + f.s * f.s * sgg + 2 * f.s * f.offset * sg + sw * f.offset * f.offset;
    return f;
}

CovarianceFit evaluate(const std::vector<double>& d, const std::vector<double>& y, const std::vector<double>& w,
                       double L, double log_ratio) {
    const double l = L * std::exp(-log_ratio);
    std::vector<double> g(d.size());
    for (size_t i = 0; i < d.size(); ++i) g[i] = disk_covariance(d[i], l, L);
    CovarianceFit f = solve_linear(g, y, w);
    f.l = l;
    f.L = L;
    return f;
}

}  // namespace

double disk_covariance(double d, double l, double L) {
    if (d <= 0) return pi * std::log(L / l);
    if (d >= 2 * L) return 0.0;
    const LensIntegral& H = lens_integral();
    const double a = std::max(l, d / 2);
    return H(d / (2 * L)) - H(d / (2 * a));
}

CovarianceFit fit_disk_covariance(const std::vector<double>& d, const std::vector<double>& y,
                                  const std::vector<double>& w, double L_min, double L_max) {
    // A coarse grid in (ln L, ln L/l), then finer grids around the best point.
    double lo_L = std::log(L_min), hi_L = std::log(L_max), lo_r = std::log(1.2), hi_r = 12.0;
    CovarianceFit best;
    best.rss = INFINITY;
    const int n = 48;
    for (int level = 0; level < 4; ++level) {
        for (int i = 0; i <= n; ++i)
            for (int j = 0; j <= n; ++j) {
                const double ln_L = lo_L + (hi_L - lo_L) * i / n, r = lo_r + (hi_r - lo_r) * j / n;
                const CovarianceFit f = evaluate(d, y, w, std::exp(ln_L), r);
                if (f.rss < best.rss) best = f;
            }
        if (!std::isfinite(best.rss)) break;
        const double wL = 2 * (hi_L - lo_L) / n, wr = 2 * (hi_r - lo_r) / n;
        const double cL = std::log(best.L), cr = std::log(best.L / best.l);
        lo_L = std::max(std::log(L_min), cL - wL), hi_L = std::min(std::log(L_max), cL + wL);
        lo_r = std::max(std::log(1.2), cr - wr), hi_r = std::min(12.0, cr + wr);
    }
    return best;
}

}  // namespace cpc::fit
