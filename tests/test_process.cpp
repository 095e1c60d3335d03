// SPDX-License-Identifier: Apache-2.0
// The random process: the counter-based generator, exact Poisson counts, the
// 1/r^3 scale law, the multiplier laws and the normalisation.  Fixed seeds;
// tolerances are 4 standard errors of the estimator under the theory.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "process/cascade.hpp"
#include "process/poisson.hpp"
#include "util/error.hpp"
#include "util/philox.hpp"

namespace {

struct Moments {
    double mean = 0, var = 0;
};

Moments moments(const std::vector<double>& x) {
    Moments m;
    for (double v : x) m.mean += v;
    m.mean /= double(x.size());
    for (double v : x) m.var += (v - m.mean) * (v - m.mean);
    m.var /= double(x.size() - 1);
    return m;
}

cpc::Cascade cascade(cpc::LawKind law, uint64_t seed = 11) {
    cpc::Cascade c;
    c.l = 0.01;
    c.L = 0.2;
    c.c = 1.0;
    c.law.kind = law;
    c.seed = seed;
    return c;
}

}  // namespace

TEST_CASE("Philox4x32-10 matches the Random123 known-answer vectors", "[process][rng]") {
    using cpc::philox4x32_10;
    CHECK(philox4x32_10({0, 0, 0, 0}, {0, 0}) == cpc::PhiloxCounter{0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8});
    CHECK(philox4x32_10({0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}, {0xffffffff, 0xffffffff}) ==
          cpc::PhiloxCounter{0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd});
    CHECK(philox4x32_10({0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}, {0xa4093822, 0x299f31d0}) ==
          cpc::PhiloxCounter{0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1});
}

TEST_CASE("uniforms lie in the open unit interval with mean 1/2", "[process][rng]") {
    cpc::PhiloxStream rng(3, 1, 2, 3);
    const int N = 1000000;
    double sum = 0, lo = 1, hi = 0;
    for (int i = 0; i < N; ++i) {
        const double u = rng.uniform();
        sum += u, lo = std::min(lo, u), hi = std::max(hi, u);
    }
    CHECK(lo > 0.0);
    CHECK(hi < 1.0);
    CHECK(std::fabs(sum / N - 0.5) < 4 * std::sqrt(1.0 / 12 / N));
}

TEST_CASE("the portable log and exp are accurate to a few ulp", "[process][math]") {
    double worst_log = 0, worst_exp = 0;
    for (double x = 1e-300; x < 1e300; x *= 1.0137) {
        const double ref = std::log(x);
        worst_log = std::max(worst_log, std::fabs(cpc::kc::cpc_log(x) - ref) / std::max(std::fabs(ref), 1e-300));
    }
    for (double x = 0.5; x < 2.0; x += 1e-4) {  // near 1, where ln x is small
        const double ref = std::log(x);
        if (ref != 0) worst_log = std::max(worst_log, std::fabs(cpc::kc::cpc_log(x) - ref) / std::fabs(ref));
    }
    for (double x = -700; x < 700; x += 0.0123) {
        const double ref = std::exp(x);
        worst_exp = std::max(worst_exp, std::fabs(cpc::kc::cpc_exp(x) - ref) / ref);
    }
    CHECK(worst_log < 1e-15);
    CHECK(worst_exp < 1e-15);
    CHECK(cpc::kc::cpc_exp(0.0) == 1.0);
    CHECK(cpc::kc::cpc_log(1.0) == 0.0);
    CHECK(cpc::kc::cpc_exp(-800.0) == 0.0);
    CHECK(std::isinf(cpc::kc::cpc_exp(800.0)));
    CHECK(cpc::kc::cpc_log(4.9e-324) == Approx(std::log(4.9e-324)));  // subnormal input
    for (double k : {0.0, 1.0, 5.0, 15.0, 16.0, 40.0, 1000.0})
        CHECK(cpc::kc::cpc_log_factorial(k) == Approx(std::lgamma(k + 1.0)).epsilon(1e-13).margin(1e-13));
}

TEST_CASE("Poisson counts have the mean and variance of the law for any mean", "[process][poisson]") {
    const int N = 40000;
    for (double mean : {0.05, 0.5, 3.0, 9.99, 10.0, 47.5, 1e3, 1e6}) {
        INFO("mean " << mean);
        std::vector<double> x(N);
        for (int i = 0; i < N; ++i) {
            cpc::PhiloxStream rng(2024, uint32_t(i), 0, 0x706f6973u);
            x[i] = double(cpc::sample_poisson(mean, rng));
        }
        const Moments m = moments(x);
        const double se_mean = std::sqrt(mean / N);
        const double se_var = std::sqrt((mean + 2 * mean * mean) / N);  // (mu4 - sigma^4) / N for Poisson
        CHECK(std::fabs(m.mean - mean) < 4 * se_mean);
        CHECK(std::fabs(m.var - mean) < 4 * se_var);
        for (double v : x) REQUIRE(v == std::floor(v));
    }
}

TEST_CASE("Poisson probabilities match the law at small counts", "[process][poisson]") {
    const int N = 100000;
    const double mean = 1.7;
    std::vector<int> hist(8, 0);
    for (int i = 0; i < N; ++i) {
        cpc::PhiloxStream rng(99, uint32_t(i), 1, 0x706f6973u);
        const uint64_t k = cpc::sample_poisson(mean, rng);
        if (k < hist.size()) ++hist[k];
    }
    double pk = std::exp(-mean);
    for (int k = 0; k < 8; ++k) {
        const double se = std::sqrt(pk * (1 - pk) / N);
        CHECK(std::fabs(hist[k] / double(N) - pk) < 4 * se + 1e-12);
        pk *= mean / (k + 1);
    }
}

TEST_CASE("per-vertex splitting gives a Poisson total with mean c A (l^-2 - L^-2) / 2", "[process][poisson]") {
    // 500 vertices of unequal area; 300 independent seeds.
    std::vector<double> area(500);
    double A = 0;
    for (std::size_t k = 0; k < area.size(); ++k) A += area[k] = 1e-4 * (1.0 + (k % 7));
    std::vector<double> totals;
    for (uint64_t seed = 1; seed <= 300; ++seed) {
        cpc::Cascade c = cascade(cpc::LawKind::LogNormal, seed);
        double total = 0;
        for (std::size_t k = 0; k < area.size(); ++k) total += c.count_at(uint32_t(k), area[k]);
        totals.push_back(total);
    }
    const double mu = cascade(cpc::LawKind::LogNormal).density() * A;
    CHECK(mu == Approx(1.0 * A * (1e4 - 25.0) / 2));
    const Moments m = moments(totals);
    CHECK(std::fabs(m.mean - mu) < 4 * std::sqrt(mu / totals.size()));
    CHECK(std::fabs(m.var - mu) < 4 * std::sqrt((mu + 2 * mu * mu) / totals.size()));
}

TEST_CASE("scales follow the 1/r^3 law on [l, L] (Kolmogorov-Smirnov)", "[process][scales]") {
    const cpc::Cascade c = cascade(cpc::LawKind::LogNormal);
    std::vector<double> r;
    for (uint32_t k = 0; k < 4000; ++k)
        for (uint32_t j = 0; j < 5; ++j) r.push_back(c.multiplier(k, j).radius);
    std::sort(r.begin(), r.end());
    const double a = 1 / (c.l * c.l), b = 1 / (c.L * c.L);
    double D = 0;
    const double n = double(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) {
        REQUIRE(r[i] >= float(c.l));
        REQUIRE(r[i] <= float(c.L));
        const double F = (a - 1 / (r[i] * r[i])) / (a - b);
        D = std::max({D, std::fabs(F - i / n), std::fabs(F - (i + 1) / n)});
    }
    CHECK(D < 1.949 / std::sqrt(n));  // KS critical value at alpha = 0.001
}

TEST_CASE("each law has E[W] = 1 and the stated moments of ln W", "[process][laws]") {
    const int N = 200000;
    for (cpc::LawKind kind : {cpc::LawKind::LogNormal, cpc::LawKind::LogPoisson, cpc::LawKind::Gamma,
                              cpc::LawKind::Uniform, cpc::LawKind::TwoPoint}) {
        cpc::Law law;
        law.kind = kind;
        if (kind == cpc::LawKind::Gamma) law.gamma_k = 0.7;  // exercises the shape < 1 branch
        INFO(law.name());
        law.validate();
        std::vector<double> w(N), lw(N), lw2(N);
        for (int i = 0; i < N; ++i) {
            cpc::PhiloxStream rng(7, uint32_t(i), 0, 0x6c617773u);
            lw[i] = law.sample_log(rng);
            w[i] = std::exp(lw[i]);
            lw2[i] = lw[i] * lw[i];
        }
        CHECK(law.moment(1.0) == Approx(1.0).epsilon(1e-12));
        CHECK(law.moment(0.0) == Approx(1.0).epsilon(1e-12));
        const Moments mw = moments(w), ml = moments(lw), ml2 = moments(lw2);
        CHECK(std::fabs(mw.mean - 1.0) < 4 * std::sqrt((law.moment(2.0) - 1.0) / N));
        CHECK(mw.var == Approx(law.moment(2.0) - 1.0).epsilon(0.05));
        const double var_log = law.mean_log_squared() - law.mean_log() * law.mean_log();
        CHECK(std::fabs(ml.mean - law.mean_log()) < 4 * std::sqrt(var_log / N));
        CHECK(std::fabs(ml2.mean - law.mean_log_squared()) < 4 * std::sqrt(ml2.var / N));
    }
}

TEST_CASE("the log-normal moments match MODEL.md's closed forms", "[process][laws]") {
    cpc::Law law;
    law.sigma = 0.4;
    CHECK(law.mean_log() == Approx(-0.08));
    CHECK(law.mean_log_squared() == Approx(0.16 + 0.0064));
    CHECK(law.moment(2.0) == Approx(std::exp(0.16)));
}

TEST_CASE("law parameters out of range are refused by name", "[process][laws]") {
    auto message = [](cpc::Law law) -> std::string {
        try {
            law.validate();
        } catch (const cpc::Error& e) {
            CHECK(e.code() == CPC_ERROR_INVALID_PARAMETER);
            return e.what();
        }
        return "";
    };
    cpc::Law l;
    l.sigma = -1;
    CHECK_THAT(message(l), Catch::Contains("sigma"));
    l = cpc::Law{};
    l.kind = cpc::LawKind::LogPoisson;
    l.lp_beta = 1.5;
    CHECK_THAT(message(l), Catch::Contains("beta"));
    l = cpc::Law{};
    l.kind = cpc::LawKind::TwoPoint;
    l.tp_w2 = 0.9;
    CHECK_THAT(message(l), Catch::Contains("w2"));
    l = cpc::Law{};
    l.kind = cpc::LawKind::Uniform;
    l.uniform_a = NAN;
    CHECK_THAT(message(l), Catch::Contains("uniform"));
}

TEST_CASE("normalisation K: zero for the disk, the plane integral otherwise", "[process][normalisation]") {
    cpc::Cascade c = cascade(cpc::LawKind::LogNormal);
    CHECK(c.normalisation() == 0.0);
    CHECK(c.plane_mean_log() == Approx(M_PI * std::log(20.0) * c.law.mean_log()));
    CHECK(c.plane_var_log() == Approx(M_PI * std::log(20.0) * c.law.mean_log_squared()));
    for (cpc::PatternKind p : {cpc::PatternKind::Cone, cpc::PatternKind::Smooth, cpc::PatternKind::Gaussian}) {
        c.pattern = p;
        // An independent midpoint rule on 200000 cells.
        double integral = 0;
        const int n = 200000;
        for (int i = 0; i < n; ++i) {
            const double rho = (i + 0.5) / n;
            integral += (c.law.moment(cpc::pattern_value_exact(p, rho)) - 1.0) * rho / n;
        }
        INFO(cpc::pattern_name(p));
        CHECK(c.normalisation() == Approx(2 * M_PI * std::log(20.0) * integral).epsilon(1e-8));
        CHECK(c.normalisation() < 0.0);  // M(s) < 1 on (0, 1) for a log-normal
    }
}

TEST_CASE("multipliers are pure functions of (seed, vertex, index)", "[process][rng]") {
    const cpc::Cascade a = cascade(cpc::LawKind::Gamma, 5), b = cascade(cpc::LawKind::Gamma, 6);
    const cpc::Multiplier m1 = a.multiplier(17, 3), m2 = a.multiplier(17, 3), m3 = b.multiplier(17, 3),
                          m4 = a.multiplier(17, 4);
    CHECK(m1.radius == m2.radius);
    CHECK(m1.log_w == m2.log_w);
    CHECK(m1.radius != m3.radius);
    CHECK(m1.radius != m4.radius);
    CHECK(a.count_at(9, 0.5) == a.count_at(9, 0.5));
}

TEST_CASE("scale parameters are validated", "[process]") {
    auto code = [](double l, double L, double c) {
        cpc::Cascade k;
        k.l = l, k.L = L, k.c = c;
        try {
            k.validate();
        } catch (const cpc::Error& e) {
            return e.code();
        }
        return CPC_SUCCESS;
    };
    CHECK(code(0.01, 0.1, 1) == CPC_SUCCESS);
    CHECK(code(0.1, 0.1, 1) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(code(0.2, 0.1, 1) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(code(0.01, 0.1, 0) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(code(NAN, 0.1, 1) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(code(0.01, INFINITY, 1) == CPC_ERROR_INVALID_PARAMETER);
}
