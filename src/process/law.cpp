// SPDX-License-Identifier: Apache-2.0
#include "process/law.hpp"

#include <cmath>
#include <string>

#include "util/error.hpp"

namespace cpc {
namespace {

void require(bool ok, const char* message) {
    if (!ok) fail(CPC_ERROR_INVALID_PARAMETER, message);
}

// psi(x) and psi'(x) for x > 0: recurrence up to x >= 8, then the asymptotic series.
double digamma(double x) {
    double acc = 0.0;
    while (x < 8.0) {
        acc -= 1.0 / x;
        x += 1.0;
    }
    const double i2 = 1.0 / (x * x);
    return acc + std::log(x) - 0.5 / x -
           i2 * (1.0 / 12 - i2 * (1.0 / 120 - i2 * (1.0 / 252 - i2 * (1.0 / 240 - i2 / 132))));
}

double trigamma(double x) {
    double acc = 0.0;
    while (x < 8.0) {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    const double i = 1.0 / x, i2 = i * i;
    return acc + i + 0.5 * i2 + i * i2 * (1.0 / 6 - i2 * (1.0 / 30 - i2 * (1.0 / 42 - i2 / 30)));
}

}  // namespace

void Law::validate() const {
    switch (kind) {
        case LawKind::LogNormal:
            require(std::isfinite(sigma) && sigma > 0 && sigma <= 10, "sigma must be in (0, 10]");
            break;
        case LawKind::LogPoisson:
            require(std::isfinite(lp_lambda) && lp_lambda > 0 && lp_lambda <= 1e3,
                    "log-Poisson lambda must be in (0, 1000]");
            require(std::isfinite(lp_beta) && lp_beta > 0 && lp_beta < 1,
                    "log-Poisson beta must be in (0, 1)");
            break;
        case LawKind::Gamma:
            require(std::isfinite(gamma_k) && gamma_k >= 0.01 && gamma_k <= 1e6,
                    "gamma shape k must be in [0.01, 1e6]");
            break;
        case LawKind::Uniform:
            require(std::isfinite(uniform_a) && uniform_a > 0 && uniform_a < 1,
                    "uniform half-width a must be in (0, 1)");
            break;
        case LawKind::TwoPoint:
            require(std::isfinite(tp_w1) && tp_w1 > 0 && tp_w1 < 1, "two-point w1 must be in (0, 1)");
            require(std::isfinite(tp_w2) && tp_w2 > 1 && tp_w2 <= 1e6, "two-point w2 must be in (1, 1e6]");
            break;
        default:
            fail(CPC_ERROR_INVALID_PARAMETER, "unknown multiplier law");
    }
}

const char* Law::name() const {
    switch (kind) {
        case LawKind::LogNormal: return "lognormal";
        case LawKind::LogPoisson: return "logpoisson";
        case LawKind::Gamma: return "gamma";
        case LawKind::Uniform: return "uniform";
        case LawKind::TwoPoint: return "twopoint";
    }
    return "unknown";
}

double Law::moment(double s) const {
    switch (kind) {
        case LawKind::LogNormal: return std::exp(sigma * sigma * s * (s - 1.0) / 2.0);
        case LawKind::LogPoisson:
            return std::exp(s * lp_lambda * (1.0 - lp_beta) + lp_lambda * (std::pow(lp_beta, s) - 1.0));
        case LawKind::Gamma:
            return std::exp(std::lgamma(gamma_k + s) - std::lgamma(gamma_k) - s * std::log(gamma_k));
        case LawKind::Uniform: {
            const double a = uniform_a;
            if (std::fabs(s + 1.0) < 1e-12) return (std::log1p(a) - std::log1p(-a)) / (2.0 * a);
            return (std::pow(1.0 + a, s + 1.0) - std::pow(1.0 - a, s + 1.0)) / (2.0 * a * (s + 1.0));
        }
        case LawKind::TwoPoint: {
            const double p = two_point_p();
            return p * std::pow(tp_w1, s) + (1.0 - p) * std::pow(tp_w2, s);
        }
    }
    return NAN;
}

double Law::mean_log() const {
    switch (kind) {
        case LawKind::LogNormal: return -sigma * sigma / 2.0;
        case LawKind::LogPoisson: return lp_lambda * (1.0 - lp_beta) + lp_lambda * std::log(lp_beta);
        case LawKind::Gamma: return digamma(gamma_k) - std::log(gamma_k);
        case LawKind::Uniform: {
            auto F = [](double w) { return w * std::log(w) - w; };  // antiderivative of ln w
            return (F(1.0 + uniform_a) - F(1.0 - uniform_a)) / (2.0 * uniform_a);
        }
        case LawKind::TwoPoint: {
            const double p = two_point_p();
            return p * std::log(tp_w1) + (1.0 - p) * std::log(tp_w2);
        }
    }
    return NAN;
}

double Law::mean_log_squared() const {
    switch (kind) {
        case LawKind::LogNormal: return sigma * sigma + sigma * sigma * sigma * sigma / 4.0;
        case LawKind::LogPoisson: {
            const double m = mean_log(), lb = std::log(lp_beta);
            return lp_lambda * lb * lb + m * m;
        }
        case LawKind::Gamma: {
            const double m = mean_log();
            return trigamma(gamma_k) + m * m;
        }
        case LawKind::Uniform: {
            auto F = [](double w) {  // antiderivative of (ln w)^2
                const double lw = std::log(w);
                return w * (lw * lw - 2.0 * lw + 2.0);
            };
            return (F(1.0 + uniform_a) - F(1.0 - uniform_a)) / (2.0 * uniform_a);
        }
        case LawKind::TwoPoint: {
            const double p = two_point_p(), a = std::log(tp_w1), b = std::log(tp_w2);
            return p * a * a + (1.0 - p) * b * b;
        }
    }
    return NAN;
}

kc::cpc_law_desc Law::descriptor() const {
    kc::cpc_law_desc d{};
    d.kind = int(kind);
    switch (kind) {
        case LawKind::LogNormal: d.p[0] = sigma, d.p[1] = -0.5 * sigma * sigma; break;
        case LawKind::LogPoisson:
            d.p[0] = lp_lambda, d.p[1] = lp_lambda * (1.0 - lp_beta), d.p[2] = std::log(lp_beta);
            break;
        case LawKind::Gamma: d.p[0] = gamma_k, d.p[1] = std::log(gamma_k); break;
        case LawKind::Uniform: d.p[0] = 1.0 - uniform_a, d.p[1] = 2.0 * uniform_a; break;
        case LawKind::TwoPoint: d.p[0] = two_point_p(), d.p[1] = std::log(tp_w1), d.p[2] = std::log(tp_w2); break;
    }
    return d;
}

double Law::sample_log(PhiloxStream& rng) const {
    const kc::cpc_law_desc d = descriptor();
    return kc::cpc_sample_log_w(d.kind, d.p, rng.raw());
}

bool parse_law(const std::string& name, LawKind& kind) {
    static const std::pair<const char*, LawKind> names[] = {
        {"lognormal", LawKind::LogNormal}, {"logpoisson", LawKind::LogPoisson}, {"gamma", LawKind::Gamma},
        {"uniform", LawKind::Uniform},     {"twopoint", LawKind::TwoPoint}};
    for (const auto& n : names)
        if (name == n.first) {
            kind = n.second;
            return true;
        }
    return false;
}

}  // namespace cpc
