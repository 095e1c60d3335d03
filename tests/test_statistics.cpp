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
