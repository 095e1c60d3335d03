// SPDX-License-Identifier: Apache-2.0
// The two multiplier laws the fit tells apart, through the cumulants of ln Q.
// For the disk, ln Q at a point is a compound Poisson sum of Lambda = pi c
// ln(L/l) terms ln W (MODEL.md §2, §5), so its n-th cumulant is Lambda E[(ln W)^n]:
// the first three fix the log-normal (two parameters) with one relation to
// spare, and the log-Poisson (three).
#pragma once

namespace cpc::fit {

struct LogMoments {
    double m1 = 0, m2 = 0, m3 = 0;  // E[ln W], E[(ln W)^2], E[(ln W)^3]
};

LogMoments lognormal_moments(double sigma);
LogMoments logpoisson_moments(double lambda, double beta);

// The cumulants of ln Q the fit reads: J = ln E[Q] - E[ln Q] = -Lambda E[ln W]
// (E[Q] = 1 holds for any texture once normalised), k2 and k3 the central
// second and third moments.
struct Cumulants {
    double J = 0, k2 = 0, k3 = 0;
};

struct LawFit {
    double sigma = 0;            // log-normal
    double lambda = 0, beta = 0; // log-Poisson
    double rate = 0;             // Lambda = pi c ln(L/l)
};

// The log-normal with these J and k2 (sigma^2 = 2 (k2 / J - 2)), sigma kept in [0.02, 3].
LawFit fit_lognormal(const Cumulants& k);
// The log-normal of this rate Lambda with the variance k2 (E[(ln W)^2] = k2 / Lambda).
LawFit lognormal_with_rate(const Cumulants& k, double rate);
// The third cumulant that log-normal predicts: Lambda E[(ln W)^3].
double lognormal_k3(const Cumulants& k);
// The log-Poisson matching J, k2 and k3 (least squares on the ratios k2/J and
// k3/J), lambda kept in [0.02, 50] and beta in [0.02, 0.98].
LawFit fit_logpoisson(const Cumulants& k);

}  // namespace cpc::fit
