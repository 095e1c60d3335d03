// SPDX-License-Identifier: Apache-2.0
// The texture's statistics against the theory (MODEL.md §5 and §7), on a fine
// jittered flat grid with the graph metric.  The expectation for vertex m is
// exact for the discrete process: a multiplier at vertex k with scale r
// reaches m iff d(k, m) < r, so the number reaching m is Poisson with mean
//   lambda(m) = sum_k c A_k (max(l, d_km)^-2 - L^-2) / 2   (d_km < L),
// and for the disk E[ln Q(m)] = E[ln W] lambda(m), Var[ln Q(m)] = E[(ln W)^2]
// lambda(m), E[Q(m)] = 1.  Standard errors come from independent seeds.
#include <catch2/catch.hpp>

#include <cmath>

#include "engine/engine.hpp"
#include "geodesic/bounded_dijkstra.hpp"
#include "mesh/generators.hpp"

namespace {

struct Estimate {
    double mean = 0, se = 0;
};

Estimate across_seeds(const std::vector<double>& x) {
    double mean = 0, var = 0;
    for (double v : x) mean += v;
    mean /= double(x.size());
    for (double v : x) var += (v - mean) * (v - mean);
    var /= double(x.size() - 1);
    return {mean, std::sqrt(var / double(x.size()))};
}

}  // namespace

TEST_CASE("disk cascade on a flat grid: E[Q] = 1, E[ln Q] and Var[ln Q] match the graph-metric theory",
          "[stats]") {
    const uint32_t cells = 200;
    const cpc::MeshData mesh = cpc::make_grid(1.0, 1.0, cells, cells, 0.25, true, 12345);
    cpc::Cascade base;
    base.l = 2.0 / cells;  // two cell widths
    base.L = 0.1;          // a tenth of the mesh, MODEL.md §7
    base.c = 1.0;

    // Interior window, farther than L from the boundary.
    std::vector<uint32_t> window;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const double x = mesh.positions[3 * v], y = mesh.positions[3 * v + 1];
        if (x > base.L && x < 1 - base.L && y > base.L && y < 1 - base.L) window.push_back(v);
    }
    REQUIRE(window.size() > 20000);

    // lambda(m) from the graph distances around m (the graph metric is symmetric).
    std::vector<double> lambda(window.size(), 0.0);
    cpc::BoundedDijkstra solver(
        {mesh.row_offsets.data(), mesh.neighbours.data(), mesh.edge_lengths.data(), mesh.vertex_count()});
    const double inv_L2 = 1.0 / (base.L * base.L);
    for (std::size_t i = 0; i < window.size(); ++i)
        solver.run(window[i], float(base.L), [&](uint32_t k, float d) {
            const double r = std::max(base.l, double(d));
            lambda[i] += base.c * mesh.vertex_areas[k] * (1.0 / (r * r) - inv_L2) / 2.0;
        });
    double lambda_mean = 0;
    for (double x : lambda) lambda_mean += x;
    lambda_mean /= double(lambda.size());
    const double plane = M_PI * base.c * std::log(base.L / base.l);  // exact-distance value
    // Dijkstra balls on a jittered grid hold 0.89 to 0.90 of pi r^2 (MODEL.md §7).
    CHECK(lambda_mean / plane > 0.85);
    CHECK(lambda_mean / plane < 0.95);

    for (cpc::LawKind kind : {cpc::LawKind::LogNormal, cpc::LawKind::LogPoisson}) {
        cpc::Cascade c = base;
        c.law.kind = kind;
        INFO(c.law.name());
        const auto engine = cpc::make_reference_engine(0);
        std::vector<double> mean_log, var_log, mean_q;
        for (uint64_t seed = 1; seed <= 64; ++seed) {
            c.seed = 1000 * uint64_t(kind) + seed;
            const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
            double a = 0, v = 0, q = 0;
            for (std::size_t i = 0; i < window.size(); ++i) {
                const double x = f.log_q[window[i]];
                a += x;
                const double dev = x - c.law.mean_log() * lambda[i];
                v += dev * dev;
                q += std::exp(x);
            }
            mean_log.push_back(a / double(window.size()));
            var_log.push_back(v / double(window.size()));
            mean_q.push_back(q / double(window.size()));
        }
        const Estimate eq = across_seeds(mean_q), el = across_seeds(mean_log), ev = across_seeds(var_log);
        const double expect_mean = c.law.mean_log() * lambda_mean;
        const double expect_var = c.law.mean_log_squared() * lambda_mean;
        INFO("E[Q] " << eq.mean << " +- " << eq.se);
        INFO("E[ln Q] " << el.mean << " +- " << el.se << " expected " << expect_mean);
        INFO("Var[ln Q] " << ev.mean << " +- " << ev.se << " expected " << expect_var);
        CHECK(std::fabs(eq.mean - 1.0) < 4 * eq.se);
        CHECK(std::fabs(el.mean - expect_mean) < 4 * el.se);
        CHECK(std::fabs(ev.mean - expect_var) < 4 * ev.se);
        // The estimates are sharp enough to mean something.
        CHECK(el.se < 0.05 * std::fabs(expect_mean));
        CHECK(ev.se < 0.05 * expect_var);
    }
}

// ---- with exact distances: the plane theory itself ---------------------------

#include "geodesic/bounded_front.hpp"

namespace {

constexpr int kFmm = int(cpc::MetricKind::Fmm), kEuclidean = int(cpc::MetricKind::Euclidean);

std::vector<uint32_t> interior(const cpc::MeshData& m, double margin, double width, double height) {
    std::vector<uint32_t> w;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) {
        const double x = m.positions[3 * v], y = m.positions[3 * v + 1];
        if (x > margin && x < width - margin && y > margin && y < height - margin) w.push_back(v);
    }
    return w;
}

// Weighted least-squares slope of y against x, with its standard error.
Estimate weighted_slope(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& se) {
    double sw = 0, sx = 0, sy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        const double w = 1 / (se[i] * se[i]);
        sw += w, sx += w * x[i], sy += w * y[i];
    }
    const double mx = sx / sw, my = sy / sw;
    double sxx = 0, sxy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        const double w = 1 / (se[i] * se[i]);
        sxx += w * (x[i] - mx) * (x[i] - mx), sxy += w * (x[i] - mx) * (y[i] - my);
    }
    return {sxy / sxx, std::sqrt(1 / sxx)};
}

double ols_slope(const std::vector<double>& x, const std::vector<double>& y) {
    return weighted_slope(x, y, std::vector<double>(x.size(), 1.0)).mean;
}

}  // namespace

TEST_CASE("default cascade (fmm, surface centres) on a flat grid: E[Q] = 1, E[ln Q] and Var[ln Q] equal the plane formulas",
          "[stats]") {
    // A small L against the mesh (many independent patches per realisation) keeps the
    // standard errors near 1%, so the 3% ratio test means something.
    const uint32_t cells = 300;
    const cpc::MeshData mesh = cpc::make_grid(1.0, 1.0, cells, cells, 0.25, true, 777);
    const std::vector<uint32_t> window = interior(mesh, 0.05, 1.0, 1.0);
    const auto engine = cpc::make_reference_engine(0);
    for (cpc::PatternKind pattern : {cpc::PatternKind::Disk, cpc::PatternKind::Smooth}) {
        for (cpc::LawKind law : {cpc::LawKind::LogNormal, cpc::LawKind::LogPoisson}) {
            cpc::Cascade c;
            c.l = 2.0 / cells;
            c.L = 0.05;
            c.metric = kFmm;
            c.surface_centres = true;
            c.pattern = pattern;
            c.law.kind = law;
            // Laws whose E[ln W] is large against the spread of ln W, so that E[ln Q] is
            // measured to about 1% (for sigma = 0.4 it is a fifth of the spread).
            c.law.sigma = 1.0;
            c.law.lp_lambda = 2.0, c.law.lp_beta = 0.3;
            const double expect_mean = c.plane_mean_log(), expect_var = c.plane_var_log();
            std::vector<double> mean_log, var_log, mean_q;
            for (uint64_t seed = 1; seed <= 40; ++seed) {
                c.seed = 5000 + 100 * uint64_t(law) + 10 * uint64_t(pattern) + seed;
                const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
                double a = 0, v = 0, q = 0;
                for (uint32_t i : window) {
                    const double x = f.log_q[i];
                    a += x, v += (x - expect_mean) * (x - expect_mean), q += std::exp(x);
                }
                mean_log.push_back(a / window.size());
                var_log.push_back(v / window.size());
                mean_q.push_back(q / window.size());
            }
            const Estimate eq = across_seeds(mean_q), el = across_seeds(mean_log), ev = across_seeds(var_log);
            INFO(c.law.name() << ", " << cpc::pattern_name(pattern));
            INFO("E[Q] " << eq.mean << " +- " << eq.se);
            INFO("E[ln Q] " << el.mean << " +- " << el.se << " theory " << expect_mean);
            INFO("Var[ln Q] " << ev.mean << " +- " << ev.se << " theory " << expect_var);
            CHECK(std::fabs(eq.mean - 1.0) < 4 * eq.se);
            CHECK(std::fabs(el.mean - expect_mean) < 4 * el.se);
            CHECK(std::fabs(ev.mean - expect_var) < 4 * ev.se);
            CHECK(el.mean / expect_mean == Approx(1.0).margin(0.03));
            CHECK(ev.mean / expect_var == Approx(1.0).margin(0.03));
            CHECK(el.se < 0.015 * std::fabs(expect_mean));  // the ratio test is sharper than its noise
        }
    }
}

TEST_CASE("moments scale: log E[Q^q] against log(L/l) has slope tau(q)", "[stats]") {
    const uint32_t cells = 256;
    const cpc::MeshData mesh = cpc::make_grid(1.0, 1.0, cells, cells, 0.25, true, 99);
    const auto engine = cpc::make_reference_engine(0);
    cpc::Cascade c;
    c.l = 2.0 / cells;
    c.metric = kEuclidean;  // exact on a plane
    c.law.sigma = 0.2;      // q = 3 stays measurable
    const double qs[] = {0.5, 2.0, 3.0};
    std::vector<double> x;
    std::vector<std::vector<double>> y(3), se(3);
    for (double ratio : {4.0, 8.0, 16.0}) {
        c.L = ratio * c.l;
        const std::vector<uint32_t> window = interior(mesh, c.L, 1.0, 1.0);
        std::vector<std::vector<double>> per_seed(3);
        for (uint64_t seed = 1; seed <= 48; ++seed) {
            c.seed = 9000 + uint64_t(ratio) * 100 + seed;
            const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
            for (int k = 0; k < 3; ++k) {
                double s = 0;
                for (uint32_t i : window) s += std::exp(qs[k] * f.log_q[i]);
                per_seed[k].push_back(s / window.size());
            }
        }
        x.push_back(std::log(ratio));
        for (int k = 0; k < 3; ++k) {
            const Estimate e = across_seeds(per_seed[k]);
            y[k].push_back(std::log(e.mean));
            se[k].push_back(e.se / e.mean);  // delta method
        }
    }
    for (int k = 0; k < 3; ++k) {
        const double q = qs[k];
        const double tau = M_PI * c.c * (c.law.moment(q) - 1.0);  // disk: MODEL.md §5
        const Estimate slope = weighted_slope(x, y[k], se[k]);
        INFO("q = " << q << ": slope " << slope.mean << " +- " << slope.se << ", tau(q) " << tau);
        CHECK(std::fabs(slope.mean - tau) < 4 * slope.se);
        CHECK(slope.se < 0.25 * std::fabs(tau));  // sharp enough to mean something
    }
}

TEST_CASE("log-correlation: Cov(ln Q(x), ln Q(y)) falls like -pi c E[(ln W)^2] ln(distance)", "[stats]") {
    // A regular grid (pairs at exact offsets) twice as wide as tall, with l << delta << L.
    const uint32_t cells = 256;
    const double width = 2.0, h = 1.0 / cells;
    const cpc::MeshData mesh = cpc::make_grid(width, 1.0, 2 * cells, cells, 0.0, true, 5);
    cpc::Cascade c;
    c.l = 2 * h;
    c.L = 0.3;
    c.metric = kEuclidean;
    const int offsets[] = {4, 6, 8, 12, 16};
    const std::vector<uint32_t> window = interior(mesh, c.L, width - 16 * h, 1.0);
    std::vector<double> x;
    for (int k : offsets) x.push_back(std::log(k * h));
    // The exact covariance (MODEL.md §5) over the same distances, by quadrature.
    auto lens = [](double r, double d) { return 2 * r * r * std::acos(d / (2 * r)) - d / 2 * std::sqrt(4 * r * r - d * d); };
    std::vector<double> exact;
    for (int k : offsets) {
        const double d = k * h, a = std::max(c.l, d / 2);
        double integral = 0;
        const int steps = 20000;
        for (int i = 0; i < steps; ++i) {  // midpoint rule in log r
            const double r = a * std::pow(c.L / a, (i + 0.5) / steps);
            integral += lens(r, d) / (r * r * r) * r * std::log(c.L / a) / steps;
        }
        exact.push_back(c.c * c.law.mean_log_squared() * integral);
    }
    const double exact_slope = ols_slope(x, exact);
    const double asymptote = -M_PI * c.c * c.law.mean_log_squared();

    const auto engine = cpc::make_reference_engine(0);
    std::vector<double> slopes;
    for (uint64_t seed = 1; seed <= 24; ++seed) {
        c.seed = 31000 + seed;
        const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
        double mu = 0;
        for (uint32_t i : window) mu += f.log_q[i];
        mu /= window.size();  // a constant shift of the covariances leaves the slope alone
        std::vector<double> cov;
        for (int k : offsets) {
            double s = 0;
            for (uint32_t i : window) s += (f.log_q[i] - mu) * (f.log_q[i + k] - mu);  // k cells along x
            cov.push_back(s / window.size());
        }
        slopes.push_back(ols_slope(x, cov));
    }
    const Estimate slope = across_seeds(slopes);
    INFO("slope " << slope.mean << " +- " << slope.se << ", exact " << exact_slope << ", -pi c E[(ln W)^2] " << asymptote);
    CHECK(std::fabs(slope.mean - exact_slope) < 4 * slope.se);
    CHECK(slope.mean / asymptote == Approx(1.0).margin(0.10));
    CHECK(slope.se < 0.05 * std::fabs(asymptote));
}

// ---- a curved closed surface: the unit sphere --------------------------------
//
// On a sphere of radius 1 the geodesic ball of radius r is a cap of area
// A(r) = 2 pi (1 - cos r), less than the plane's pi r^2, so the number of
// multipliers reaching a point is Poisson with mean lambda = c int_l^L A(r) r^-3 dr
// (the plane's pi c ln(L / l) with A = pi r^2).  For the disk ln Q = S - K with
// S a compound Poisson sum of ln W: E[ln Q] = E[ln W] lambda - K and Var[ln Q] =
// E[(ln W)^2] lambda.  The errors come from the same theory: two points an angle
// theta apart are both reached by C(theta) = c int_l^L I(r, theta) r^-3 dr
// multipliers on average, I the area of two caps' intersection, so over uniform
// points the spatial mean of S has variance E[(ln W)^2] E_theta[C], and that of
// (S - E S)^2 has variance E_theta[E[(ln W)^4] C + 2 E[(ln W)^2]^2 C^2] (joint
// cumulants of a Poisson functional), theta with density sin(theta) / 2.

namespace {

// Area of the intersection of two caps of angular radius a, centres theta apart, on the unit sphere.
double cap_intersection(double a, double theta) {
    const int steps = 200;
    double area = 0;
    for (int i = 0; i < steps; ++i) {  // rings about the first centre at polar angle phi
        const double phi = a * (i + 0.5) / steps;
        const double s = std::sin(phi) * std::sin(theta);
        double width = 2 * M_PI;  // azimuths of the ring inside the second cap
        if (s > 1e-12) {
            const double x = (std::cos(a) - std::cos(phi) * std::cos(theta)) / s;
            width = 2 * std::acos(std::min(1.0, std::max(-1.0, x)));
        } else if (std::cos(phi) * std::cos(theta) < std::cos(a)) {
            width = 0;
        }
        area += std::sin(phi) * width * a / steps;
    }
    return area;
}

struct SphereTheory {
    double lambda = 0;     // mean number of multipliers reaching a point
    double mean_c = 0;     // E_theta[C(theta)]
    double mean_c2 = 0;    // E_theta[C(theta)^2]
};

SphereTheory sphere_theory(const cpc::Cascade& c) {
    const int r_steps = 120, theta_steps = 240;
    const auto coverage = [&](double theta) {  // C(theta), midpoint rule in ln r
        double sum = 0;
        for (int i = 0; i < r_steps; ++i) {
            const double r = c.l * std::pow(c.L / c.l, (i + 0.5) / r_steps);
            sum += c.c * cap_intersection(r, theta) / (r * r * r) * r * std::log(c.L / c.l) / r_steps;
        }
        return sum;
    };
    SphereTheory t;
    for (int i = 0; i < r_steps; ++i) {
        const double r = c.l * std::pow(c.L / c.l, (i + 0.5) / r_steps);
        t.lambda += c.c * 2 * M_PI * (1 - std::cos(r)) / (r * r) * std::log(c.L / c.l) / r_steps;
    }
    for (int j = 0; j < theta_steps; ++j) {
        const double theta = M_PI * (j + 0.5) / theta_steps, w = std::sin(theta) / 2 * M_PI / theta_steps;
        const double C = coverage(theta);
        t.mean_c += w * C;
        t.mean_c2 += w * C * C;
    }
    return t;
}

}  // namespace

TEST_CASE("default cascade (fmm, surface centres) on a sphere: E[ln Q] and Var[ln Q] follow the cap areas, "
          "not the plane",
          "[stats][curved]") {
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 4);
    cpc::Cascade c;
    c.l = 0.5;
    c.L = 3.0;  // balls up to most of the sphere: 17% less coverage than the plane's
    c.metric = kFmm;
    c.surface_centres = true;
    c.law.sigma = 0.5;
    const SphereTheory t = sphere_theory(c);
    const double m1 = c.law.mean_log(), m2 = c.law.mean_log_squared(), s2 = m2 - m1 * m1;
    const double m4 = m1 * m1 * m1 * m1 + 6 * m1 * m1 * s2 + 3 * s2 * s2;  // ln W is normal
    const double K = c.normalisation();
    const double expect_mean = m1 * t.lambda - K, expect_var = m2 * t.lambda;
    // The quadrature against closed forms: the mean cap over the sphere is A^2 / (4 pi) per scale.
    double mean_c = 0;
    for (int i = 0; i < 2000; ++i) {
        const double r = c.l + (c.L - c.l) * (i + 0.5) / 2000, A = 2 * M_PI * (1 - std::cos(r));
        mean_c += c.c * A * A / (4 * M_PI) / (r * r * r) * (c.L - c.l) / 2000;
    }
    REQUIRE(t.mean_c == Approx(mean_c).epsilon(0.01));
    REQUIRE(t.lambda / (M_PI * c.c * std::log(c.L / c.l)) == Approx(0.825).margin(0.01));

    const int seeds = 400;
    double area = 0;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) area += mesh.vertex_areas[v];
    const auto engine = cpc::make_reference_engine(0);
    std::vector<double> means, vars;
    for (int s = 1; s <= seeds; ++s) {
        c.seed = 71000 + uint64_t(s);
        const cpc::FieldData f = engine->synthesise(mesh, c, nullptr);
        double a = 0, v = 0;  // area-weighted: the spatial means of the theory
        for (uint32_t i = 0; i < mesh.vertex_count(); ++i) {
            const double x = f.log_q[i], w = mesh.vertex_areas[i] / area;
            a += w * x, v += w * (x - expect_mean) * (x - expect_mean);
        }
        means.push_back(a), vars.push_back(v);
    }
    const Estimate el = across_seeds(means), ev = across_seeds(vars);
    const double mean_log = el.mean, var_log = ev.mean;
    const double se_mean = std::sqrt(m2 * t.mean_c / seeds);
    const double se_var = std::sqrt((m4 * t.mean_c + 2 * m2 * m2 * t.mean_c2) / seeds);
    const double plane_var = c.plane_var_log();
    INFO("E[ln Q] " << mean_log << " expected " << expect_mean << " +- " << se_mean << " (plane " << c.plane_mean_log()
                    << ")");
    INFO("Var[ln Q] " << var_log << " expected " << expect_var << " +- " << se_var << " (plane " << plane_var << ")");
    CHECK(std::fabs(mean_log - expect_mean) < 4 * se_mean);
    CHECK(std::fabs(var_log - expect_var) < 4 * se_var);
    // The theory's errors are the spread the seeds show (a sample deviation of 400 is good to
    // about 4%, 8% for the heavier-tailed squares).
    INFO("spread across seeds: " << el.se << " and " << ev.se);
    CHECK(el.se / se_mean == Approx(1.0).margin(0.15));
    CHECK(ev.se / se_var == Approx(1.0).margin(0.3));
    // Sharp enough to tell the sphere from the plane.
    CHECK(std::fabs(plane_var - expect_var) > 4 * se_var);
}
