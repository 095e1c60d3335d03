// SPDX-License-Identifier: Apache-2.0
// cpc-analyze: the statistics of a texture on a mesh, beside what the model
// predicts.  Reads a PLY with a per-vertex scalar (cpc-bake's lnq or q, or any
// other), and reports the mean and variance of ln Q, E[Q], the moment
// exponents tau(q) from coarse-graining, and the log-correlation against
// geodesic distance, each with a standard error from spatial blocks farther
// apart than 2L (MODEL.md §7); with the model's parameters, the theory beside
// each.  Draws the histogram of ln Q and the covariance against log-distance
// as SVG.  A user of cpc.h only.
//
// Exit codes: 0 done; 1 the input cannot be read or measured (a constant
// texture, a missing property: the message says why); 2 bad flags or model
// values, as cpc-bake's.
#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "json_text.hpp"
#include "model_flags.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Fail {
    std::string what;
    int code = 1;
};
constexpr int kBadFlags = 2;  // bad flags or model values, as cpc-bake's exit code 2
void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Fail{cpc_last_error()};
}

// ---- one vertex property of a mesh file ---------------------------------------

// The values of vertex property `name` of the file `mesh` was loaded from, read by the library.
std::vector<double> vertex_property(cpc_mesh mesh, const std::string& name) {
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    check(cpc_mesh_get_info(mesh, &info));
    std::vector<double> values(info.vertex_count);
    check(cpc_mesh_get_property(mesh, name.c_str(), values.data(), values.size()));
    return values;
}

// The vertices some triangle uses: the texture's.  A vertex in no triangle holds no texture
// (cpc-bake writes ln Q = 0 there), so it must not count, as a scan's stray points do not.
// Both as a list (to sum over) and as a mask (to test a vertex the balls reach).
struct UsedVertices {
    std::vector<uint32_t> list;
    std::vector<uint8_t> mask;
};

UsedVertices used_vertices(cpc_mesh mesh, const cpc_mesh_info& info) {
    std::vector<uint32_t> triangles(3 * info.triangle_count);
    check(cpc_mesh_get_triangles(mesh, triangles.data(), triangles.size()));
    UsedVertices used{{}, std::vector<uint8_t>(info.vertex_count, 0)};
    for (uint32_t v : triangles) used.mask[v] = 1;
    for (uint32_t v = 0; v < info.vertex_count; ++v)
        if (used.mask[v]) used.list.push_back(v);
    return used;
}

// ---- estimates with standard errors from blocks ---------------------------------

struct Estimate {
    double value = NAN, se = NAN;
};

Estimate over_blocks(const std::vector<double>& block_values) {
    Estimate e;
    const size_t b = block_values.size();
    if (b == 0) return e;
    double m = 0;
    for (double x : block_values) m += x;
    m /= double(b);
    e.value = m;
    if (b > 1) {
        double v = 0;
        for (double x : block_values) v += (x - m) * (x - m);
        e.se = std::sqrt(v / double(b - 1) / double(b));
    }
    return e;
}

double ols_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double mx = 0, my = 0;
    for (size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
    mx /= double(x.size()), my /= double(y.size());
    double sxx = 0, sxy = 0;
    for (size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
    return sxy / sxx;
}

// Jackknife over groups: estimate(all but group g) for each g.
template <class F>
Estimate jackknife(size_t groups, F estimate_without) {
    Estimate e;
    e.value = estimate_without(groups);  // groups = "leave none out"
    if (groups < 2) return e;
    std::vector<double> partial(groups);
    double mean = 0;
    for (size_t g = 0; g < groups; ++g) mean += partial[g] = estimate_without(g);
    mean /= double(groups);
    double v = 0;
    for (double x : partial) v += (x - mean) * (x - mean);
    e.se = std::sqrt(v * double(groups - 1) / double(groups));
    return e;
}

// The model line and the first rows of the table: the moments of ln Q and Q beside the theory.
void print_moments(const cpc_theory& theory, double c, const std::string& law, const std::string& pattern,
                   const Estimate& mean_log, const Estimate& var_log, const Estimate& mean_q) {
    std::printf("model: l = %.4g, L = %.4g, c = %g, law %s, pattern %s\n", theory.l, theory.L, c, law.c_str(),
                pattern.c_str());
    std::printf("%-26s %12s %10s %12s\n", "", "measured", "s.e.", "theory");
    std::printf("%-26s %12.4f %10.4f %12.4f\n", "E[ln Q]", mean_log.value, mean_log.se, theory.mean_log_q);
    std::printf("%-26s %12.4f %10.4f %12.4f\n", "Var[ln Q]", var_log.value, var_log.se, theory.var_log_q);
    std::printf("%-26s %12.4f %10.4f %12.4f\n", "E[Q]", mean_q.value, mean_q.se, 1.0);
}

// ---- SVG ----------------------------------------------------------------------

struct Plot {
    double x0, x1, y0, y1;
    std::string title, xlabel, ylabel;
    std::ostringstream body;
    static constexpr double W = 640, H = 420, left = 70, right = 20, top = 40, bottom = 55;
    double px(double x) const { return left + (x - x0) / (x1 - x0) * (W - left - right); }
    double py(double y) const { return H - bottom - (y - y0) / (y1 - y0) * (H - top - bottom); }
    void line(const std::vector<double>& xs, const std::vector<double>& ys, const char* colour, const char* dash = "") {
        body << "<polyline fill='none' stroke='" << colour << "' stroke-width='2' stroke-dasharray='" << dash << "' points='";
        for (size_t i = 0; i < xs.size(); ++i) body << px(xs[i]) << "," << py(ys[i]) << " ";
        body << "'/>\n";
    }
    void point(double x, double y, double err, const char* colour) {
        if (std::isfinite(err))
            body << "<line x1='" << px(x) << "' y1='" << py(y - err) << "' x2='" << px(x) << "' y2='" << py(y + err)
                 << "' stroke='" << colour << "'/>\n";
        body << "<circle cx='" << px(x) << "' cy='" << py(y) << "' r='3.5' fill='" << colour << "'/>\n";
    }
    void bar(double xa, double xb, double y, const char* colour) {
        body << "<rect x='" << px(xa) << "' y='" << py(y) << "' width='" << px(xb) - px(xa) << "' height='"
             << py(y0) - py(y) << "' fill='" << colour << "'/>\n";
    }
    void legend(int row, const char* colour, const std::string& text) {
        const double y = top + 8 + 18 * row;
        body << "<rect x='" << W - 290 << "' y='" << y - 9 << "' width='14' height='4' fill='" << colour << "'/>"
             << "<text x='" << W - 270 << "' y='" << y - 3 << "' font-size='13'>" << text << "</text>\n";
    }
    void save(const std::string& path) const {
        std::ostringstream svg;
        svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
            << "' font-family='sans-serif'>\n<rect width='100%' height='100%' fill='white'/>\n";
        svg << "<text x='" << W / 2 << "' y='24' font-size='16' text-anchor='middle'>" << title << "</text>\n";
        svg << "<line x1='" << left << "' y1='" << H - bottom << "' x2='" << W - right << "' y2='" << H - bottom
            << "' stroke='black'/><line x1='" << left << "' y1='" << top << "' x2='" << left << "' y2='" << H - bottom
            << "' stroke='black'/>\n";
        for (int i = 0; i <= 5; ++i) {
            const double x = x0 + (x1 - x0) * i / 5, y = y0 + (y1 - y0) * i / 5;
            char tx[32], ty[32];
            std::snprintf(tx, sizeof tx, "%.3g", x);
            std::snprintf(ty, sizeof ty, "%.3g", y);
            svg << "<text x='" << px(x) << "' y='" << H - bottom + 18 << "' font-size='12' text-anchor='middle'>" << tx
                << "</text><text x='" << left - 6 << "' y='" << py(y) + 4 << "' font-size='12' text-anchor='end'>" << ty
                << "</text>\n";
        }
        svg << "<text x='" << W / 2 << "' y='" << H - 12 << "' font-size='14' text-anchor='middle'>" << xlabel
            << "</text><text x='18' y='" << H / 2 << "' font-size='14' text-anchor='middle' transform='rotate(-90 18 "
            << H / 2 << ")'>" << ylabel << "</text>\n";
        svg << body.str() << "</svg>\n";
        std::ofstream out(path + ".tmp");
        out << svg.str();
        out.close();
        if (!out || std::rename((path + ".tmp").c_str(), path.c_str()) != 0) {
            std::remove((path + ".tmp").c_str());
            throw Fail{"cannot write " + path};
        }
    }
};

// ---- the run --------------------------------------------------------------------

struct Args {
    std::string path, property = "lnq", metric_name = "fmm";
    std::string histogram_svg, covariance_svg;
    bool values_are_q = false, json = false;
    unsigned samples = 300;
    uint64_t seed = 1;
    model_flags::Model model;  // the model the theory columns follow, flags shared with cpc-bake
    std::vector<std::string> more;
};

void add_flags(CLI::App& app, Args& a) {
    app.add_option("field", a.path, "PLY with a per-vertex scalar (e.g. written by cpc-bake)")->required()->check(CLI::ExistingFile);
    app.add_option("more", a.more,
                   "Further realisations on the same mesh: E[ln Q], Var[ln Q] and E[Q] over all of them, with "
                   "standard errors across realisations (for fields whose L is too large for spatial blocks)")
        ->check(CLI::ExistingFile);
    app.add_option("--property", a.property, "Vertex property holding ln Q (or Q with --q)")->capture_default_str();
    app.add_flag("--q", a.values_are_q, "The property holds Q, not ln Q");
    using namespace model_flags;
    model_flags::add_flags(app, a.model, kWithScales | kWithIntensity | kWithLaw | kWithPattern, "Model: ");
    app.add_option("--metric", a.metric_name, "Distance for the correlations and coarse-graining")
        ->check(CLI::IsMember(model_flags::kMetrics))
        ->capture_default_str();
    app.add_option("--samples", a.samples, "Sample centres for correlations and moments")->capture_default_str();
    app.add_option("--seed", a.seed, "Seed of the sample centres")->capture_default_str();
    app.add_option("--histogram", a.histogram_svg, "Write the histogram of ln Q as SVG");
    app.add_option("--covariance", a.covariance_svg, "Write the covariance against log-distance as SVG");
    app.add_flag("--json", a.json, "Machine-readable results on stdout");
    app.set_version_flag("--version", std::string("cpc-analyze ") + cpc_version_string());
}

// ln Q of `file` (the one `mesh` was loaded from, or another realisation on it), checked.
std::vector<double> read_log_q(cpc_context ctx, cpc_mesh mesh, size_t vertices, const std::string& file, const Args& a) {
    std::vector<double> values;
    if (file == a.path) {
        values = vertex_property(mesh, a.property);
    } else {
        cpc_mesh other = nullptr;
        check(cpc_mesh_load(ctx, file.c_str(), &other));
        try {
            values = vertex_property(other, a.property);
        } catch (const Fail&) {
            cpc_mesh_destroy(&other);
            throw;
        }
        cpc_mesh_destroy(&other);
    }
    if (values.size() != vertices) throw Fail{file + ": property count does not match the vertices"};
    if (a.values_are_q)
        for (double& x : values) {
            if (!(x > 0)) throw Fail{"--q given but a value is not positive"};
            x = std::log(x);
        }
    for (double x : values)
        if (!std::isfinite(x)) throw Fail{file + ": the field holds a non-finite value"};
    // A constant field has no variance to measure: its tau and slopes would be rounding noise.
    if (std::adjacent_find(values.begin(), values.end(), std::not_equal_to<>()) == values.end())
        throw Fail{file + ": the texture is constant: nothing to measure"};
    return values;
}

// Independent realisations: each one's means are one sample.
void analyse_realisations(const std::vector<std::vector<double>>& fields, const std::vector<uint32_t>& used,
                          const cpc_theory& theory, const Args& a) {
    const size_t n = used.size();
    std::vector<double> r_mean, r_q, r_var;
    for (const auto& f : fields) {
        double s = 0, q = 0;
        for (uint32_t v : used) s += f[v], q += std::exp(f[v]);
        r_mean.push_back(s / double(n));
        r_q.push_back(q / double(n));
    }
    const Estimate mean_log = over_blocks(r_mean), mean_q = over_blocks(r_q);
    for (const auto& f : fields) {
        double s = 0;
        for (uint32_t v : used) s += (f[v] - mean_log.value) * (f[v] - mean_log.value);
        r_var.push_back(s / double(n));
    }
    const Estimate var_log = over_blocks(r_var);
    if (a.json) {
        std::cout << nlohmann::json{{"fields", fields.size()},
                                    {"vertices", n},
                                    {"theory", {{"l", theory.l}, {"L", theory.L}, {"mean_log_q", theory.mean_log_q},
                                                {"var_log_q", theory.var_log_q}}},
                                    {"mean_log_q", {{"value", mean_log.value}, {"se", mean_log.se}}},
                                    {"var_log_q", {{"value", var_log.value}, {"se", var_log.se}}},
                                    {"mean_q", {{"value", mean_q.value}, {"se", mean_q.se}, {"theory", 1.0}}}}
                         .dump(2)
                  << std::endl;
    } else {
        std::printf("%zu realisations of %zu vertices; standard errors across realisations\n", fields.size(), n);
        print_moments(theory, a.model.params.c, a.model.law, a.model.pattern, mean_log, var_log, mean_q);
    }
}

// Cubes of side 2L: the spatial blocks, and the moments with standard errors over them.
struct Blocks {
    double cell = 0;
    std::map<std::array<long, 3>, std::vector<uint32_t>> members;
    std::vector<uint32_t> block_of;  // per vertex
    Estimate mean_log, mean_q, var_log;
};

Blocks spatial_blocks(cpc_mesh mesh, const cpc_mesh_info& info, const std::vector<double>& lnq,
                      const std::vector<uint32_t>& used, const cpc_theory& theory) {
    const size_t n = lnq.size();
    Blocks b;
    std::vector<double> xyz(3 * n);
    check(cpc_mesh_get_positions(mesh, CPC_SCALAR_FLOAT64, xyz.data(), xyz.size()));
    b.cell = 2.0 * theory.L;
    for (uint32_t v : used)
        b.members[{long(std::floor((xyz[3 * v] - info.bbox_min[0]) / b.cell)),
                   long(std::floor((xyz[3 * v + 1] - info.bbox_min[1]) / b.cell)),
                   long(std::floor((xyz[3 * v + 2] - info.bbox_min[2]) / b.cell))}]
            .push_back(v);
    b.block_of.resize(n);
    size_t b_index = 0;
    std::vector<double> b_mean, b_q;
    for (const auto& [key, members] : b.members) {
        double s = 0, q = 0;
        for (uint32_t v : members) s += lnq[v], q += std::exp(lnq[v]), b.block_of[v] = uint32_t(b_index);
        b_mean.push_back(s / members.size());
        b_q.push_back(q / members.size());
        ++b_index;
    }
    b.mean_log = over_blocks(b_mean), b.mean_q = over_blocks(b_q);
    std::vector<double> b_var;
    for (const auto& [key, members] : b.members) {
        double s = 0;
        for (uint32_t v : members) s += (lnq[v] - b.mean_log.value) * (lnq[v] - b.mean_log.value);
        b_var.push_back(s / members.size());
    }
    b.var_log = over_blocks(b_var);
    return b;
}

constexpr int kBins = 10;                   // distance bins of the covariance
constexpr double kQs[] = {0.5, 2.0, 3.0};  // the moments tau(q) is measured at

// Sample centres with geodesic balls out to L around each: per centre, covariance sums per
// distance bin and the ball means of Q per radius; the centres grouped by spatial block.
struct Balls {
    double dmin = 0, dmax = 0, radii[5] = {};
    std::vector<uint32_t> centres;
    std::vector<std::vector<double>> cov_sum, cov_count, ball_q;
    std::vector<size_t> group;  // per centre
    size_t groups = 0;
};

Balls sample_balls(cpc_mesh mesh, const std::vector<double>& lnq, const UsedVertices& used,
                   const cpc_theory& theory, const Blocks& blocks, const Args& a) {
    const size_t n = lnq.size();
    const int bins = kBins;
    Balls s;
    std::mt19937_64 rng(a.seed);
    s.centres.resize(std::min<size_t>(a.samples, used.list.size()));
    for (auto& c : s.centres) c = used.list[rng() % used.list.size()];
    const std::vector<uint8_t>& in_use = used.mask;
    s.dmin = 2 * theory.l, s.dmax = theory.L / 2;
    const double radii[] = {theory.l, theory.l * std::pow(theory.L / theory.l, 0.25),
                            theory.l * std::pow(theory.L / theory.l, 0.5), theory.l * std::pow(theory.L / theory.l, 0.75),
                            theory.L};
    std::copy(std::begin(radii), std::end(radii), s.radii);
    const size_t count = s.centres.size();
    s.cov_sum.assign(count, std::vector<double>(bins, 0.0));
    s.cov_count.assign(count, std::vector<double>(bins, 0.0));
    s.ball_q.assign(count, std::vector<double>(5, 0.0));
    std::vector<float> dist(n);
    for (size_t i = 0; i < count; ++i) {
        const uint32_t x = s.centres[i];
        check(cpc_mesh_get_distances(mesh, x, theory.L, model_flags::kMetrics.at(a.metric_name), dist.data(), n));
        std::vector<double> qsum(5, 0.0), qcount(5, 0.0);
        for (uint32_t y = 0; y < n; ++y) {
            const float d = dist[y];
            if (!std::isfinite(d) || !in_use[y]) continue;
            for (int k = 0; k < 5; ++k)
                if (d < radii[k]) qsum[k] += std::exp(lnq[y]), qcount[k] += 1;
            if (d < s.dmin || d >= s.dmax) continue;
            const int bin = std::min(bins - 1, int(std::log(d / s.dmin) / std::log(s.dmax / s.dmin) * bins));
            s.cov_sum[i][bin] += (lnq[x] - blocks.mean_log.value) * (lnq[y] - blocks.mean_log.value);
            s.cov_count[i][bin] += 1;
        }
        for (int k = 0; k < 5; ++k) s.ball_q[i][k] = qcount[k] > 0 ? qsum[k] / qcount[k] : 1.0;
    }
    // Group the centres by spatial block, for jackknife standard errors.
    std::map<uint32_t, size_t> group_of_block;
    s.group.resize(count);
    for (size_t i = 0; i < count; ++i) {
        auto it = group_of_block.emplace(blocks.block_of[s.centres[i]], group_of_block.size()).first;
        s.group[i] = it->second;
    }
    s.groups = group_of_block.size();
    return s;
}

// The exact covariance for the disk (MODEL.md §5), over the bins' distances: the lens
// of two balls of radius r at distance d, integrated against r^-3 from max(l, d/2) to L.
std::vector<double> exact_covariance(const std::vector<double>& bin_x, const cpc_theory& theory, double c) {
    std::vector<double> exact_cov(bin_x.size(), 0.0);
    for (size_t b = 0; b < bin_x.size(); ++b) {
        const double d = std::exp(bin_x[b]), a = std::max(theory.l, d / 2);
        const int steps = 4000;
        for (int i = 0; i < steps; ++i) {  // midpoint rule in ln r
            const double r = a * std::pow(theory.L / a, (i + 0.5) / steps);
            const double lens = 2 * r * r * std::acos(std::min(1.0, d / (2 * r))) -
                                d / 2 * std::sqrt(std::max(0.0, 4 * r * r - d * d));
            exact_cov[b] += lens / (r * r) * std::log(theory.L / a) / steps;
        }
        exact_cov[b] *= c * theory.mean_log_w_squared;
    }
    return exact_cov;
}

// What the balls measure: the covariance against log-distance and tau(q), beside the theory.
struct Correlations {
    bool disk = false;
    std::vector<double> bin_x, exact_cov;  // ln distance per bin; the disk's exact covariance
    Estimate slope;
    double exact_slope = 0;
    std::vector<Estimate> cov_bins, tau_est, tau_theory;
};

// The covariance in each kept bin with each group left out, at [g]; at [groups], none left out.
// Made once for the slope and every bin's jackknife.
std::vector<std::vector<double>> leave_out_covariances(const Balls& s, const std::vector<int>& kept) {
    const size_t bins = kept.size();
    std::vector<double> sum(bins, 0.0), pairs(bins, 0.0);  // the whole sample's
    for (size_t i = 0; i < s.centres.size(); ++i)
        for (size_t j = 0; j < bins; ++j) sum[j] += s.cov_sum[i][kept[j]], pairs[j] += s.cov_count[i][kept[j]];
    std::vector<std::vector<double>> out(s.groups + 1);
    for (size_t without = 0; without <= s.groups; ++without) {
        std::vector<double> c(bins, 0.0), w(bins, 0.0);
        for (size_t i = 0; i < s.centres.size(); ++i)
            if (s.group[i] != without)
                for (size_t j = 0; j < bins; ++j) c[j] += s.cov_sum[i][kept[j]], w[j] += s.cov_count[i][kept[j]];
        // A bin whose pairs all lie in the group left out keeps the whole sample's value.
        for (size_t j = 0; j < bins; ++j) c[j] = w[j] > 0 ? c[j] / w[j] : sum[j] / pairs[j];
        out[without] = std::move(c);
    }
    return out;
}

Correlations correlations(const Balls& s, const cpc_theory& theory, const cpc_params& params) {
    Correlations k;
    // Only the bins that hold pairs: on a mesh whose edges are near 2l the distances come in
    // rings, and an empty bin read as covariance 0 would drag the slope.
    std::vector<int> kept;
    for (int b = 0; b < kBins; ++b) {
        double w = 0;
        for (const auto& counts : s.cov_count) w += counts[b];
        if (w > 0) kept.push_back(b);
    }
    if (kept.size() < 2)
        throw Fail{"fewer than two distance bins between 2l and L/2 hold vertex pairs: the mesh is too coarse for "
                   "these l and L"};
    const size_t bins = kept.size();
    for (int b : kept) k.bin_x.push_back(std::log(s.dmin) + (b + 0.5) / kBins * std::log(s.dmax / s.dmin));
    const std::vector<std::vector<double>> without = leave_out_covariances(s, kept);
    k.slope = jackknife(s.groups, [&](size_t g) { return ols_slope(k.bin_x, without[g]); });
    k.disk = params.pattern == CPC_PATTERN_DISK;
    k.exact_cov = exact_covariance(k.bin_x, theory, params.c);
    k.exact_slope = k.disk ? ols_slope(k.bin_x, k.exact_cov) : theory.log_correlation_slope;
    k.cov_bins.resize(bins);
    for (size_t b = 0; b < bins; ++b) k.cov_bins[b] = jackknife(s.groups, [&](size_t g) { return without[g][b]; });
    std::vector<double> log_r;
    for (double r : s.radii) log_r.push_back(std::log(r));
    for (double q : kQs) {
        auto slope_without = [&](size_t without) {
            std::vector<double> y(5, 0.0);
            double count = 0;
            for (size_t i = 0; i < s.centres.size(); ++i)
                if (s.group[i] != without) {
                    for (int j = 0; j < 5; ++j) y[j] += std::pow(s.ball_q[i][j], q);
                    count += 1;
                }
            for (int j = 0; j < 5; ++j) y[j] = std::log(y[j] / count);
            return -ols_slope(log_r, y);  // E[Q_r^q] ~ (L/r)^tau(q)
        };
        k.tau_est.push_back(jackknife(s.groups, slope_without));
        Estimate t;
        check(cpc_params_get_tau(&params, q, &t.value));
        k.tau_theory.push_back(t);
    }
    return k;
}

void print_results(const Args& a, size_t n, const cpc_theory& theory, const Blocks& blocks, const Correlations& k) {
    const Estimate &mean_log = blocks.mean_log, &var_log = blocks.var_log, &mean_q = blocks.mean_q;
    if (a.json) {
        nlohmann::json j = {{"field", a.path},
                            {"vertices", n},
                            {"blocks", blocks.members.size()},
                            {"theory", {{"l", theory.l}, {"L", theory.L}, {"mean_log_q", theory.mean_log_q},
                                        {"var_log_q", theory.var_log_q},
                                        {"log_correlation_slope", theory.log_correlation_slope}}},
                            {"mean_log_q", {{"value", mean_log.value}, {"se", mean_log.se}}},
                            {"var_log_q", {{"value", var_log.value}, {"se", var_log.se}}},
                            {"mean_q", {{"value", mean_q.value}, {"se", mean_q.se}, {"theory", 1.0}}},
                            {"log_correlation_slope", {{"value", k.slope.value}, {"se", k.slope.se},
                                                       {"theory_over_these_distances", k.exact_slope},
                                                       {"theory_asymptotic", theory.log_correlation_slope}}}};
        for (int q = 0; q < 3; ++q)
            j["tau"][std::to_string(kQs[q])] = {{"value", k.tau_est[q].value}, {"se", k.tau_est[q].se},
                                                {"theory", k.tau_theory[q].value}};
        std::cout << json_text::dump(j) << std::endl;
    } else {
        std::printf("%s: %zu vertices, %zu blocks of %.4g for the standard errors\n", a.path.c_str(), n,
                    blocks.members.size(), blocks.cell);
        print_moments(theory, a.model.params.c, a.model.law, a.model.pattern, mean_log, var_log, mean_q);
        for (int q = 0; q < 3; ++q)
            std::printf("tau(%-4g) (coarse-grained) %12.4f %10.4f %12.4f\n", kQs[q], k.tau_est[q].value,
                        k.tau_est[q].se, k.tau_theory[q].value);
        std::printf("%-26s %12.4f %10.4f %12.4f  (%s; l << d << L: %.4f)\n", "d Cov / d ln(distance)", k.slope.value,
                    k.slope.se, k.exact_slope, k.disk ? "exact over these distances" : "asymptotic",
                    theory.log_correlation_slope);
    }
}

void write_histogram(const std::string& svg, const std::vector<double>& all, const std::vector<uint32_t>& used,
                     const cpc_theory& theory) {
    std::vector<double> lnq;
    for (uint32_t v : used) lnq.push_back(all[v]);
    const size_t n = lnq.size();
    const double lo = *std::min_element(lnq.begin(), lnq.end()), hi = *std::max_element(lnq.begin(), lnq.end());
    const int nb = 60;
    std::vector<double> counts(nb, 0.0);
    for (double x : lnq) counts[std::min(nb - 1, int((x - lo) / (hi - lo + 1e-300) * nb))] += 1;
    const double width = (hi - lo) / nb;
    double top = 0;
    for (double& c : counts) top = std::max(top, c /= double(n) * width);
    Plot p{lo, hi, 0, top * 1.15, "Histogram of ln Q", "ln Q", "density", {}};
    for (int b = 0; b < nb; ++b) p.bar(lo + b * width, lo + (b + 0.95) * width, counts[b], "#7b5ea7");
    std::vector<double> gx, gy;
    for (int i = 0; i <= 200; ++i) {
        const double x = lo + (hi - lo) * i / 200.0;
        gx.push_back(x);
        gy.push_back(std::exp(-(x - theory.mean_log_q) * (x - theory.mean_log_q) / (2 * theory.var_log_q)) /
                     std::sqrt(2 * M_PI * theory.var_log_q));
    }
    p.line(gx, gy, "#e07b39", "6,4");
    p.legend(0, "#7b5ea7", "measured");
    p.legend(1, "#e07b39", "normal, theory mean and variance");
    p.save(svg);
}

void write_covariance(const std::string& svg, const Correlations& k) {
    const size_t bins = k.bin_x.size();
    const std::vector<double>& bin_x = k.bin_x;
    double lo = 1e300, hi = -1e300;
    for (const Estimate& e : k.cov_bins) lo = std::min(lo, e.value - (std::isfinite(e.se) ? e.se : 0)),
                                         hi = std::max(hi, e.value + (std::isfinite(e.se) ? e.se : 0));
    // The theory: the exact disk covariance (or, for other patterns, the asymptotic slope),
    // shifted to the measured level: the field's own mean biases covariances by a constant.
    double mx = 0, my = 0, me = 0;
    for (size_t b = 0; b < bins; ++b) mx += bin_x[b], my += k.cov_bins[b].value, me += k.exact_cov[b];
    mx /= double(bins), my /= double(bins), me /= double(bins);
    std::vector<double> tx, ty;
    for (size_t b = 0; b < bins; ++b) {
        tx.push_back(bin_x[b]);
        ty.push_back(k.disk ? k.exact_cov[b] - me + my : my + k.exact_slope * (bin_x[b] - mx));
    }
    for (double y : ty) lo = std::min(lo, y), hi = std::max(hi, y);
    const double pad = 0.08 * (hi - lo);
    Plot p{bin_x.front() - 0.1, bin_x.back() + 0.1, lo - pad, hi + pad,
           "Covariance of ln Q against log-distance", "ln(distance)", "Cov(ln Q(x), ln Q(y))", {}};
    p.line(tx, ty, "#e07b39", "6,4");
    for (size_t b = 0; b < bins; ++b) p.point(bin_x[b], k.cov_bins[b].value, k.cov_bins[b].se, "#2c6fbb");
    p.legend(0, "#2c6fbb", "measured (jackknife s.e.)");
    p.legend(1, "#e07b39", k.disk ? "theory (MODEL.md 5), shifted" : "slope -pi c E[(ln W)^2]");
    p.save(svg);
}

// Loads the field, measures and reports; throws Fail.
void analyse(cpc_context& ctx, cpc_mesh& mesh, Args& a) {
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.engine = CPC_ENGINE_REFERENCE;
    check(cpc_context_create(&o, &ctx));
    check(cpc_mesh_load(ctx, a.path.c_str(), &mesh));
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    check(cpc_mesh_get_info(mesh, &info));
    std::vector<double> lnq = read_log_q(ctx, mesh, info.vertex_count, a.path, a);
    const UsedVertices used_set = used_vertices(mesh, info);
    const std::vector<uint32_t>& used = used_set.list;

    model_flags::read_units(a.model);
    model_flags::apply(a.model);
    cpc_theory theory;
    cpc_theory_init(&theory);
    if (cpc_params_get_theory(&a.model.params, mesh, &theory) != CPC_SUCCESS)
        throw Fail{cpc_last_error(), kBadFlags};
    if (!a.more.empty()) {
        std::vector<std::vector<double>> fields = {lnq};
        for (const std::string& file : a.more) fields.push_back(read_log_q(ctx, mesh, info.vertex_count, file, a));
        analyse_realisations(fields, used, theory, a);
        return;
    }
    const Blocks blocks = spatial_blocks(mesh, info, lnq, used, theory);
    const Balls balls = sample_balls(mesh, lnq, used_set, theory, blocks, a);
    const Correlations k = correlations(balls, theory, a.model.params);
    print_results(a, used.size(), theory, blocks, k);
    if (!a.histogram_svg.empty()) write_histogram(a.histogram_svg, lnq, used, theory);
    if (!a.covariance_svg.empty()) write_covariance(a.covariance_svg, k);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"cpc-analyze: statistics of a texture on a mesh, beside the compound Poisson cascade theory"};
    Args args;
    add_flags(app, args);
    app.footer("Exit codes: 0 success, 1 input unreadable or not measurable, 2 bad flags or model values.");
    model_flags::refuse_flags_as_values(app);
    if (const int code = model_flags::parse(app, argc, argv, kBadFlags); code >= 0) return code;

    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    int code = 0;
    try {
        analyse(ctx, mesh, args);
    } catch (const Fail& f) {
        std::fprintf(stderr, "cpc-analyze: %s\n", f.what.c_str());
        code = f.code;
    }
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    return code;
}
