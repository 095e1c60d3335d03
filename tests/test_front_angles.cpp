// SPDX-License-Identifier: Apache-2.0
// The fronts' own sine, cosine and arctangent (kernels/metric.cl) against the
// C library over the ranges the fmm front calls them on.
#include <catch2/catch.hpp>

#include <cmath>

#include "util/kernel_code.hpp"

TEST_CASE("the fronts' arctangent is within 1e-15 of atan2 on the upper half plane", "[geodesic][metric]") {
    double worst = 0.0;
    for (int i = 0; i <= 20000; ++i) {
        const double t = M_PI * i / 20000.0;  // every direction of the upper half, both ends included
        for (const double r : {1e-3, 1.0, 7.5}) {
            const double y = r * std::sin(t), x = r * std::cos(t);
            worst = std::max(worst, std::abs(cpc::kc::cpc_angle_upper(y, x) - std::atan2(y, x)));
        }
    }
    CHECK(worst < 1e-15);
    // the ends exact: along the edge and straight back
    CHECK(cpc::kc::cpc_angle_upper(0.0, 2.0) == 0.0);
    CHECK(cpc::kc::cpc_angle_upper(0.0, -2.0) == CPC_PI);
    CHECK(cpc::kc::cpc_angle_upper(3.0, 0.0) == Approx(M_PI / 2).margin(1e-16));
}

TEST_CASE("the fronts' sine and cosine are within 1e-15 of the C library's below 8 pi", "[geodesic][metric]") {
    double worst = 0.0;
    for (int i = -40000; i <= 40000; ++i) {
        const double t = 8.0 * M_PI * i / 40000.0;
        double s, c;
        cpc::kc::cpc_sincos(t, &s, &c);
        worst = std::max({worst, std::abs(s - std::sin(t)), std::abs(c - std::cos(t))});
    }
    CHECK(worst < 1e-15);
    double s, c;
    cpc::kc::cpc_sincos(0.0, &s, &c);
    CHECK(s == 0.0);
    CHECK(c == 1.0);
}
