// SPDX-License-Identifier: Apache-2.0
#include "fit/fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>

#include "fit/disk_covariance.hpp"
#include "fit/laws.hpp"
#include "fit/sampling.hpp"
#include "util/error.hpp"

namespace cpc::fit {
namespace {

constexpr double pi = 3.14159265358979323846;
const std::vector<double> moment_orders = {0.5, 2.0, 3.0};
// Where J and Var[ln Q] cannot tell sigma from 0 (many weak multipliers), c would grow without
// bound at the same c E[(ln W)^2]; beyond this c the texture is Gaussian to the eye either way.
constexpr double max_lognormal_c = 8.0;

// The sums of one spatial block: its vertices' moments of x - m and its
// centres' covariance and ball sums.  Blocks add up to the whole.
struct Part {
    double w = 0, s1 = 0, s2 = 0, s3 = 0, sq = 0;  // area, (x - m)^k, exp(x - m)
    std::vector<double> cov, weight, dist;         // per bin
    std::vector<double> ball;                      // sum of Q_r^q, at [order * radii + radius]
    double centres = 0;
    std::array<long, 3> cell = {0, 0, 0};  // the block's place on the grid of blocks

    Part(std::size_t bins, std::size_t balls) : cov(bins), weight(bins), dist(bins), ball(balls) {}
    void add(const Part& o, double sign) {
        w += sign * o.w, s1 += sign * o.s1, s2 += sign * o.s2, s3 += sign * o.s3, sq += sign * o.sq;
        centres += sign * o.centres;
        for (std::size_t b = 0; b < cov.size(); ++b)
            cov[b] += sign * o.cov[b], weight[b] += sign * o.weight[b], dist[b] += sign * o.dist[b];
        for (std::size_t k = 0; k < ball.size(); ++k) ball[k] += sign * o.ball[k];
    }
};

// What each set of sums gives, in this order; the covariance bins follow.
enum Index { S, BIG_L, SMALL_L, OFFSET, JENSEN, K2, K3, K3_LN, K3_EXCESS, SIGMA, C_LN, LAMBDA, BETA, C_LP, MEAN_Q,
             MEAN_LNQ, TAU, BINS = TAU + 3 };

struct Setting {
    double mean = 0;  // m
    double L_min = 0, L_max = 0;
    double tau_lo = 0, tau_hi = 0;  // the radii tau(q) is fitted over
    std::vector<double> radii;
    // Per covariance point (the variance first): 1 / its block variance, or empty for equal weights.
    std::vector<double> weight;
};

double ols_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
    mx /= double(x.size()), my /= double(y.size());
    double sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
    return sxy / sxx;
}

// The variance, then each bin's covariance (NaN where the bin is empty).
void covariance_points(const Part& p, std::vector<double>& d, std::vector<double>& y) {
    d = {0.0};
    y = {p.s2 / p.w};
    for (std::size_t b = 0; b < p.cov.size(); ++b) {
        const bool some = p.weight[b] > 0;
        d.push_back(some ? p.dist[b] / p.weight[b] : NAN), y.push_back(some ? p.cov[b] / p.weight[b] : NAN);
    }
}

CovarianceFit fit_covariance(const Part& p, const Setting& set) {
    std::vector<double> d, y;
    covariance_points(p, d, y);
    std::vector<double> w(d.size(), 0.0);
    for (std::size_t i = 0; i < d.size(); ++i)
        if (std::isfinite(y[i])) w[i] = set.weight.empty() ? 1.0 : set.weight[i];
        else d[i] = y[i] = 0;
    return fit_disk_covariance(d, y, w, set.L_min, set.L_max);
}

// -d ln E[Q_r^q] / d ln r over the radii in [tau_lo, tau_hi]: E[Q_r^q] ~ (L / r)^tau(q).
double coarse_tau(const Part& p, const Setting& set, std::size_t order) {
    std::vector<double> x, y;
    for (std::size_t k = 0; k < set.radii.size(); ++k)
        if (set.radii[k] >= set.tau_lo && set.radii[k] <= set.tau_hi)
            x.push_back(std::log(set.radii[k])), y.push_back(std::log(p.ball[order * set.radii.size() + k] / p.centres));
    return x.size() >= 3 ? -ols_slope(x, y) : NAN;
}

std::vector<double> quantities(const Part& p, const Setting& set) {
    std::vector<double> q(BINS, NAN);
    const CovarianceFit f = fit_covariance(p, set);
    q[S] = f.s, q[BIG_L] = f.L, q[SMALL_L] = f.l, q[OFFSET] = f.offset;
    const double mu = p.s1 / p.w;
    Cumulants k;
    k.J = std::log(p.sq / p.w) - mu;
    k.k2 = p.s2 / p.w - mu * mu;
    k.k3 = p.s3 / p.w - 3 * mu * p.s2 / p.w + 2 * mu * mu * mu;
    q[JENSEN] = k.J, q[K2] = k.k2, q[K3] = k.k3, q[K3_LN] = lognormal_k3(k), q[K3_EXCESS] = k.k3 - q[K3_LN];
    const double log_ratio = std::log(f.L / f.l);
    LawFit ln = fit_lognormal(k);
    const LawFit lp = fit_logpoisson(k);
    if (ln.rate / (pi * log_ratio) > max_lognormal_c) ln = lognormal_with_rate(k, max_lognormal_c * pi * log_ratio);
    q[SIGMA] = ln.sigma, q[C_LN] = ln.rate / (pi * log_ratio);
    q[LAMBDA] = lp.lambda, q[BETA] = lp.beta, q[C_LP] = lp.rate / (pi * log_ratio);
    q[MEAN_Q] = p.sq / p.w * std::exp(set.mean);
    q[MEAN_LNQ] = set.mean + mu;
    for (std::size_t i = 0; i < moment_orders.size(); ++i) q[TAU + i] = coarse_tau(p, set, i);
    std::vector<double> d, y;
    covariance_points(p, d, y);
    q.insert(q.end(), y.begin(), y.end());  // every bin after the variance, empty ones as NaN
    return q;
}

// The sums of each block of side `cell` (blocks holding no centre included).
std::vector<Part> block_parts(const MeshData& mesh, const std::vector<double>& x, const Samples& s, double cell,
                              const std::vector<uint8_t>& where) {
    const std::size_t bins = s.edges.size() - 1, balls = moment_orders.size() * s.radii.size();
    const double* lo = mesh.report.bbox_min;
    std::map<std::array<long, 3>, std::size_t> index;
    std::vector<std::size_t> block_of(x.size(), 0);
    std::vector<Part> parts;
    for (std::size_t v = 0; v < x.size(); ++v) {
        if (!where[v]) continue;
        const double* p = &mesh.positions[3 * v];
        const std::array<long, 3> key = {long(std::floor((p[0] - lo[0]) / cell)), long(std::floor((p[1] - lo[1]) / cell)),
                                         long(std::floor((p[2] - lo[2]) / cell))};
        const auto it = index.emplace(key, parts.size()).first;
        if (it->second == parts.size()) parts.emplace_back(bins, balls), parts.back().cell = key;
        Part& part = parts[block_of[v] = it->second];
        const double a = mesh.vertex_areas[v], e = x[v] - s.mean;
        part.w += a, part.s1 += a * e, part.s2 += a * e * e, part.s3 += a * e * e * e, part.sq += a * std::exp(e);
    }
    for (const CentreSums& c : s.centres) {
        Part& part = parts[block_of[c.vertex]];
        part.centres += 1;
        for (std::size_t b = 0; b < bins; ++b)
            part.cov[b] += c.cov[b], part.weight[b] += c.weight[b], part.dist[b] += c.dist[b];
        for (std::size_t i = 0; i < moment_orders.size(); ++i)
            for (std::size_t k = 0; k < s.radii.size(); ++k)
                part.ball[i * s.radii.size() + k] += std::pow(c.ball_q[k], moment_orders[i]);
    }
    return parts;
}

// Weight of the product of two blocks' deviations: a Bartlett window of width two blocks along each
// axis (1 for the block itself, 1/2 per axis a neighbour steps), positive semi-definite like its 1D
// factors.  A centre's sums reach vertices up to 4L away, two blocks: neighbouring blocks' leave-outs
// move together, and the plain jackknife, which takes them as independent, counts too little.
double neighbour_weight(const Part& a, const Part& b) {
    double w = 1;
    for (int k = 0; k < 3; ++k) {
        const long step = std::labs(a.cell[k] - b.cell[k]);
        if (step > 1) return 0;
        w *= step ? 0.5 : 1.0;
    }
    return w;
}

// Values of f on all blocks, standard errors by leaving each block out in turn, the products of
// neighbouring blocks' deviations counted with the Bartlett window above when `neighbours`.
template <class F>
std::vector<Value> jackknife(const std::vector<Part>& parts, const Part& total, F f, bool neighbours = true) {
    const std::vector<double> full = f(total);
    std::vector<Value> out(full.size());
    for (std::size_t i = 0; i < full.size(); ++i) out[i] = {full[i], NAN};
    if (parts.size() < 2) return out;
    std::vector<std::vector<double>> partial;
    std::vector<const Part*> left_out;
    for (const Part& p : parts) {
        Part rest = total;
        rest.add(p, -1);
        if (rest.centres < 1) continue;
        partial.push_back(f(rest)), left_out.push_back(&p);
    }
    const std::size_t g = partial.size();
    std::vector<std::pair<std::size_t, std::size_t>> pairs;  // neighbours, a < b
    std::vector<double> pair_weight;
    for (std::size_t a = 0; a < g && neighbours; ++a)
        for (std::size_t b = a + 1; b < g; ++b)
            if (const double w = neighbour_weight(*left_out[a], *left_out[b]); w > 0)
                pairs.emplace_back(a, b), pair_weight.push_back(w);
    std::vector<double> dev(g);
    for (std::size_t i = 0; i < full.size(); ++i) {
        double mean = 0;
        for (const auto& q : partial) mean += q[i];
        mean /= double(g);
        double var = 0;
        for (std::size_t a = 0; a < g; ++a) dev[a] = partial[a][i] - mean, var += dev[a] * dev[a];
        for (std::size_t k = 0; k < pairs.size(); ++k) var += 2 * pair_weight[k] * dev[pairs[k].first] * dev[pairs[k].second];
        out[i].se = std::sqrt(std::max(var, 0.0) * double(g - 1) / double(g));
    }
    return out;
}

// 1 / the block variance of each covariance point, 0 where it has none: the far bins, where few
// large multipliers are shared, and the nearest, with few pairs, count for what they are worth.
// Relative weights: the blocks taken as independent, whose variances are the less noisy.
std::vector<double> point_weights(const std::vector<Part>& parts, const Part& total) {
    const std::vector<Value> points = jackknife(parts, total, [](const Part& p) {
        std::vector<double> d, y;
        covariance_points(p, d, y);
        return y;
    }, false);
    std::vector<double> w(points.size(), 0.0);
    for (std::size_t i = 0; i < w.size(); ++i)
        if (points[i].se > 0 && std::isfinite(points[i].value)) w[i] = 1 / (points[i].se * points[i].se);
    return w;
}

double model_tau(const FitResult& r, double q) {
    const double m = r.logpoisson
                         ? std::exp(q * r.lp_lambda.value * (1 - r.lp_beta.value) +
                                    r.lp_lambda.value * (std::pow(r.lp_beta.value, q) - 1))
                         : std::exp(r.sigma.value * r.sigma.value * q * (q - 1) / 2);
    return pi * r.c.value * (m - 1);
}

void decide_law(FitResult& r, const std::vector<Value>& v, double threshold) {
    r.law_z = v[K3_EXCESS].value / v[K3_EXCESS].se;
    r.logpoisson = std::fabs(r.law_z) > threshold;  // either way off the log-normal's relation
    char text[256];
    std::snprintf(text, sizeof text,
                  "third cumulant of ln Q %.4g against %.4g for the log-normal of the same mean and variance: %.2f "
                  "standard errors %s, %s %.1f)",
                  v[K3].value, v[K3_LN].value, std::fabs(r.law_z), r.law_z < 0 ? "below" : "above",
                  r.logpoisson ? "so not log-normal (beyond" : "log-normal (within", threshold);
    r.reason = text;
    r.c = r.logpoisson ? v[C_LP] : v[C_LN];
    if (r.logpoisson)
        r.lp_lambda = v[LAMBDA], r.lp_beta = v[BETA];
    else
        r.sigma = v[SIGMA];
}

FitResult report(const std::vector<Value>& v, const std::vector<double>& d_bins, const Setting& set,
                 double threshold) {
    FitResult r;
    r.s = v[S], r.l = v[SMALL_L], r.L = v[BIG_L];
    r.mean_q = v[MEAN_Q], r.mean_log_q = v[MEAN_LNQ], r.var_log_q = v[K2], r.k3 = v[K3], r.k3_lognormal = v[K3_LN];
    r.jensen = v[JENSEN];
    decide_law(r, v, threshold);
    r.tau_q = moment_orders;
    for (std::size_t i = 0; i < moment_orders.size(); ++i) {
        r.tau.push_back(v[TAU + i]);
        r.tau_model.push_back(model_tau(r, moment_orders[i]));
        const double z = (v[TAU + i].value - r.tau_model.back()) / v[TAU + i].se;
        if (std::isfinite(z)) r.tau_chi2 += z * z, ++r.tau_dof;
    }
    for (std::size_t b = 0; b < d_bins.size(); ++b) {
        const Value& c = v[BINS + b];
        if (!std::isfinite(c.value)) continue;
        r.bin_distance.push_back(d_bins[b]);
        r.bin_covariance.push_back(c);
        r.bin_model.push_back(r.s.value * disk_covariance(d_bins[b], r.l.value, r.L.value) + v[OFFSET].value);
        const double z = (c.value - r.bin_model.back()) / c.se;
        if (std::isfinite(z)) r.covariance_chi2 += z * z, ++r.covariance_dof;
    }
    r.covariance_dof -= 4;  // s, l, L and the offset
    return r;
}

// A first fit of the covariance over all of max_distance, with few centres: L, for the distances the
// real one needs (four L: past the zero at 2L, for the offset).
double pilot_L(const MeshData& mesh, const std::vector<double>& log_q, SampleSetup setup) {
    setup.centres = std::max<std::size_t>(64, setup.centres / 8);
    const Samples samples = sample_centres(mesh, log_q, setup);
    Setting set;
    set.mean = samples.mean, set.radii = samples.radii;
    set.L_min = mesh.report.mean_edge_length, set.L_max = setup.d_max / 2;
    const std::vector<Part> parts = block_parts(mesh, log_q, samples, mesh.report.bbox_diagonal * 2, mesh.used);
    if (!(parts[0].s2 > 0)) fail(CPC_ERROR_INVALID_PARAMETER, "the texture is constant: nothing to fit");
    const double L = quantities(parts[0], set)[BIG_L];
    if (!(L > 0)) fail(CPC_ERROR_INVALID_PARAMETER, "the covariance of ln Q fits no cascade");
    return L;
}

// Centres and moments away from the boundary where enough of the surface is (a tenth of the graph
// distance's overestimate added).
std::vector<uint8_t> centre_region(const MeshData& mesh, double L) {
    std::vector<uint8_t> interior = interior_vertices(mesh, 1.1 * L);
    double inside = 0;
    for (std::size_t v = 0; v < interior.size(); ++v) inside += interior[v] ? mesh.vertex_areas[v] : 0.0;
    return inside < 0.25 * mesh.report.area ? mesh.used : interior;
}

// The fit with fronts out to four L0 (the zero of the covariance at 2L, and the flat tail beyond it
// that fixes the offset): centres, blocks 2L wide, the weighted covariance fit, the jackknife.
FitResult fit_measured(const MeshData& mesh, const std::vector<double>& log_q, SampleSetup setup, double L0,
                       double max_distance, double law_threshold) {
    const double h = mesh.report.mean_edge_length;
    setup.d_max = std::min(max_distance, std::max(4 * L0, 4 * h));
    setup.interior = centre_region(mesh, L0);
    const Samples samples = sample_centres(mesh, log_q, setup);
    Setting set;
    set.mean = samples.mean, set.radii = samples.radii;
    set.L_min = h, set.L_max = setup.d_max / 2;
    std::vector<Part> parts = block_parts(mesh, log_q, samples, mesh.report.bbox_diagonal * 2, setup.interior);
    const std::vector<double> first = quantities(parts[0], set);
    if (!(first[S] > 0)) fail(CPC_ERROR_INVALID_PARAMETER, "the covariance of ln Q fits no cascade");
    set.tau_lo = std::max(first[SMALL_L], 2 * h), set.tau_hi = first[BIG_L];
    // Blocks 2L wide: centres farther apart than that see no common multiplier.
    const double cell = 2 * first[BIG_L];
    parts = block_parts(mesh, log_q, samples, cell, setup.interior);
    Part total(samples.edges.size() - 1, moment_orders.size() * samples.radii.size());
    for (const Part& p : parts) total.add(p, 1);
    std::vector<double> d_bins = {0.0};
    for (std::size_t b = 0; b + 1 < samples.edges.size(); ++b)
        d_bins.push_back(total.weight[b] > 0 ? total.dist[b] / total.weight[b] : NAN);
    if (parts.size() >= 8) set.weight = point_weights(parts, total);  // fewer blocks: too noisy to weight by
    FitResult r = report(jackknife(parts, total, [&](const Part& p) { return quantities(p, set); }), d_bins, set,
                         law_threshold);
    r.blocks = parts.size(), r.centres = samples.centres.size(), r.block_size = cell;
    r.L_max = set.L_max;
    return r;
}

}  // namespace

FitResult fit_texture(const MeshData& mesh, const std::vector<double>& log_q, const FitOptions& options) {
    std::size_t used = 0;
    for (uint8_t u : mesh.used) used += u;
    if (used < 64) fail(CPC_ERROR_INVALID_PARAMETER, "the texture has " + std::to_string(used) + " used vertices; the fit needs 64 or more");
    const double h = mesh.report.mean_edge_length;
    if (!(options.max_distance > 4 * h))
        fail(CPC_ERROR_INVALID_PARAMETER, "the largest distance measured must exceed four mean edge lengths");
    SampleSetup setup;
    setup.metric = options.metric, setup.centres = options.centres, setup.seed = options.seed;
    setup.threads = options.threads;
    setup.d_min = 0.5 * h, setup.d_max = options.max_distance;
    double L0 = pilot_L(mesh, log_q, setup);
    FitResult r = fit_measured(mesh, log_q, setup, L0, options.max_distance, options.law_threshold);
    // The pilot's few centres may put L short: where the fit presses on the largest L the fronts
    // allow, measure farther (twice at most).
    for (int again = 0; again < 2 && r.L.value > 0.8 * r.L_max && 4 * L0 < options.max_distance; ++again) {
        L0 = std::max(r.L.value, 1.5 * L0);
        r = fit_measured(mesh, log_q, setup, L0, options.max_distance, options.law_threshold);
    }
    r.vertices = used;
    return r;
}

}  // namespace cpc::fit
