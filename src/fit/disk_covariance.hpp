// SPDX-License-Identifier: Apache-2.0
// The covariance of ln Q for the disk pattern on a plane (MODEL.md §5), and
// the least-squares fit of its three parameters to a measured covariance.
#pragma once

#include <vector>

namespace cpc::fit {

// Cov(ln Q(x), ln Q(y)) / (c E[(ln W)^2]) at distance d: the integral over
// r in [max(l, d/2), L] of the lens area of two balls of radius r, over r^3.
// At d = 0 it is pi ln(L/l); from d = 2L on it is 0.
double disk_covariance(double d, double l, double L);

struct CovarianceFit {
    double s = 0;       // c E[(ln W)^2]
    double l = 0, L = 0;
    double offset = 0;  // the constant the field's own mean adds to every covariance
    double rss = 0;     // residual sum of squares
};

// Fits s * disk_covariance(d_b; l, L) + offset to the points (d_b, y_b), d = 0
// being the variance, by least squares weighted by w_b (1 / the point's
// variance; 0 leaves a point out), with L searched in [L_min, L_max] and L / l
// in [1.2, e^12].  s and offset are solved exactly for each (l, L), the offset
// kept <= 0: subtracting the field's own mean can only lower every covariance.
CovarianceFit fit_disk_covariance(const std::vector<double>& d, const std::vector<double>& y,
                                  const std::vector<double>& w, double L_min, double L_max);

}  // namespace cpc::fit
