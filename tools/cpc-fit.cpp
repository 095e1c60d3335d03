// SPDX-License-Identifier: Apache-2.0
// cpc-fit: the cascade that made a texture.  Reads a per-vertex scalar of a
// mesh (cpc-bake's lnq or q, or any PLY vertex property) or a grey image (an
// EXR channel, an 8- or 16-bit PNG) and reports the law, c, l, L and the law's
// parameters with standard errors (cpc_mesh_fit), and writes them as a preset that
// cpc-bake --preset reads.  With --fit-exponent, the values are a monotone
// map of Q (ln Q = a ln(value) + b) and a is fitted too.  A user of cpc.h only.
//
// Exit codes: 0 done; 1 the input cannot be read or fitted (the message says
// why); 2 the preset cannot be written; CLI11's codes for bad options.
#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "json_text.hpp"
#include "model_flags.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace {

struct Fail {
    std::string what;
    int code = 1;
};
void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Fail{cpc_last_error()};
}

bool is_image(const std::string& path) {
    std::string s = path;
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    auto ends = [&](const char* e) { return s.size() >= 4 && s.compare(s.size() - 4, 4, e) == 0; };
    return ends(".png") || ends(".exr");
}

struct Input {
    cpc_mesh mesh = nullptr;
    std::vector<double> values;
};

Input read_input(cpc_context ctx, const std::string& path, const std::string& property, const std::string& channel,
                 bool srgb) {
    Input in;
    std::string name = property;
    if (is_image(path)) {
        cpc_image_read_options o;
        cpc_image_read_options_init(&o);
        o.channel = channel.empty() ? nullptr : channel.c_str();
        o.srgb = srgb;
        check(cpc_mesh_create_from_image(ctx, path.c_str(), &o, &in.mesh));
        name = "value";
    } else {
        check(cpc_mesh_load(ctx, path.c_str(), &in.mesh));
    }
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    check(cpc_mesh_get_info(in.mesh, &info));
    in.values.resize(info.vertex_count);
    check(cpc_mesh_get_property(in.mesh, name.c_str(), in.values.data(), in.values.size()));
    return in;
}

// P(chi2 >= x) on k degrees of freedom, in closed form for integer k: e^-h sum h^e / Gamma(e + 1)
// over e = 0, 1, .. (k even) or erfc(sqrt h) plus the sum over e = 1/2, 3/2, .. (k odd), h = x / 2.
double chi2_survival(double x, int k) {
    if (k <= 0 || !(x > 0)) return 1;
    const double h = 0.5 * x;
    const bool odd = k % 2 == 1;
    double e = odd ? 0.5 : 0, term = std::exp(-h) * (odd ? 2 * std::sqrt(h / std::acos(-1.0)) : 1);
    double sum = odd ? std::erfc(std::sqrt(h)) : 0;
    for (int i = 0; i < k / 2; ++i, e += 1) sum += term, term *= h / (e + 1);
    return std::min(1.0, sum);
}

// Where the standard errors cannot be taken at their word: a covariance chi2 no model with these
// errors would give (p below 1e-6); so few blocks that the jackknife's own error is large (its
// relative error is about 1 / sqrt(2 (blocks - 1))); l or L with no spread over the leave-outs (the
// fit pressed on a bound).  Not tau's chi2: one realisation's tau(q) comes out low, so a good fit's
// is large too.
constexpr double kImplausibleP = 1e-6;
constexpr std::size_t kFewBlocks = 16;

std::vector<std::string> fit_warnings(const cpc_fit_report& r) {
    std::vector<std::string> w;
    char text[320];
    if (r.covariance_dof > 0 && chi2_survival(r.covariance_chi2, r.covariance_dof) < kImplausibleP) {
        std::snprintf(text, sizeof text,
                      "covariance chi2 %.4g on %d degrees of freedom (p < 1e-6): the disk cascade does not describe "
                      "this covariance within its standard errors",
                      r.covariance_chi2, r.covariance_dof);
        w.push_back(text);
    }
    if (r.blocks < kFewBlocks) {
        std::snprintf(text, sizeof text,
                      "only %zu blocks of %.4g for the jackknife (%zu or more wanted): its standard errors are "
                      "uncertain by about %.0f%% themselves; a larger mesh (or a smaller L) gives more",
                      r.blocks, r.block_size, kFewBlocks,
                      100 / std::sqrt(2.0 * double(std::max<std::size_t>(r.blocks, 2) - 1)));
        w.push_back(text);
    }
    for (const auto& [name, v] : {std::make_pair("l", r.l), std::make_pair("L", r.L)})
        if (!(v.se > 1e-9 * std::fabs(v.value))) {
            std::snprintf(text, sizeof text,
                          "%s = %.4g has a standard error of %.3g: every leave-out fit gives the same, so it sits on "
                          "a bound of the fit (the scales the mesh and the fronts can show), not at a measured value",
                          name, v.value, v.se);
            w.push_back(text);
        }
    return w;
}

nlohmann::json value(const cpc_fit_value& v) { return {{"value", v.value}, {"se", v.se}}; }

const char* law_name(int32_t law) { return law == CPC_LAW_LOGPOISSON ? "logpoisson" : "lognormal"; }

nlohmann::json report_json(const cpc_fit_report& r, const cpc_fit_value& a, const std::string& path,
                           const std::vector<std::string>& warnings) {
    nlohmann::json j = {{"input", path},
                        {"law", law_name(r.law)},
                        {"why", r.reason},
                        {"law_z", r.law_z},
                        {"c_mean_log_w_squared", value(r.c_mean_log_w_squared)},
                        {"l", value(r.l)},
                        {"L", value(r.L)},
                        {"c", value(r.c)},
                        {"mean_q", value(r.mean_q)},
                        {"mean_log_q", value(r.mean_log_q)},
                        {"var_log_q", value(r.var_log_q)},
                        {"third_cumulant", value(r.third_cumulant)},
                        {"third_cumulant_lognormal", r.third_cumulant_lognormal},
                        {"log_offset", r.log_offset},
                        {"exponent", value(a)},
                        {"goodness",
                         {{"covariance_chi2", r.covariance_chi2}, {"covariance_dof", r.covariance_dof},
                          {"tau_chi2", r.tau_chi2}, {"tau_dof", r.tau_dof}}},
                        {"vertices", r.vertices},
                        {"centres", r.centres},
                        {"blocks", r.blocks},
                        {"block_size", r.block_size},
                        {"warnings", warnings}};
    if (r.law == CPC_LAW_LOGPOISSON)
        j["lp_lambda"] = value(r.lp_lambda), j["lp_beta"] = value(r.lp_beta);
    else
        j["sigma"] = value(r.sigma);
    for (int k = 0; k < CPC_FIT_MOMENTS; ++k)
        j["tau"].push_back({{"q", r.tau_q[k]}, {"value", r.tau[k].value}, {"se", r.tau[k].se}, {"model", r.tau_model[k]}});
    for (int b = 0; b < r.bins; ++b)
        j["covariance"].push_back({{"distance", r.bin_distance[b]}, {"value", r.bin_covariance[b].value},
                                   {"se", r.bin_covariance[b].se}, {"model", r.bin_model[b]}});
    return j;
}

void print_report(const cpc_fit_report& r, const cpc_fit_value& a, const std::string& path) {
    std::printf("%s: %zu vertices, %zu centres, %zu blocks of %.4g for the standard errors\n", path.c_str(), r.vertices,
                r.centres, r.blocks, r.block_size);
    std::printf("law: %s (%s)\n", law_name(r.law), r.reason);
    std::printf("%-28s %12s %10s\n", "", "fitted", "s.e.");
    auto row = [](const char* name, const cpc_fit_value& v) { std::printf("%-28s %12.5g %10.3g\n", name, v.value, v.se); };
    row("c E[(ln W)^2]", r.c_mean_log_w_squared);
    row("l", r.l);
    row("L", r.L);
    row("c", r.c);
    if (r.law == CPC_LAW_LOGPOISSON) {
        row("lambda", r.lp_lambda);
        row("beta", r.lp_beta);
    } else {
        row("sigma", r.sigma);
    }
    row("E[Q] (values as given)", r.mean_q);
    row("E[ln Q] (E[Q] = 1)", r.mean_log_q);
    row("Var[ln Q]", r.var_log_q);
    std::printf("%-28s %12.5g %10.3g  log-normal: %.5g\n", "third cumulant of ln Q", r.third_cumulant.value,
                r.third_cumulant.se, r.third_cumulant_lognormal);
    std::printf("ln Q = %.5g (+- %.3g) ln(value) %+.5g (E[Q] = 1)\n", a.value, a.se, r.log_offset);
    for (int k = 0; k < CPC_FIT_MOMENTS; ++k)
        std::printf("tau(%-3g) coarse-grained       %12.4f %10.3g  model: %.4f\n", r.tau_q[k], r.tau[k].value,
                    r.tau[k].se, r.tau_model[k]);
    std::printf("goodness of fit: covariance chi2 %.1f on %d degrees of freedom, tau chi2 %.1f on %d orders\n",
                r.covariance_chi2, r.covariance_dof, r.tau_chi2, r.tau_dof);
    for (const std::string& w : fit_warnings(r)) std::printf("warning: %s\n", w.c_str());
}

// The preset cpc-bake --preset reads: L as a fraction of the target's
// bounding-box diagonal (the input's, unless another mesh is named) and l in
// the target's mean edge lengths, so that L/l stays the fitted one.
nlohmann::json preset_json(const cpc_fit_report& r, const cpc_mesh_info& input, const cpc_mesh_info& target,
                           const std::string& metric) {
    const double L_frac = r.L.value / input.bbox_diagonal, ratio = r.L.value / r.l.value;
    nlohmann::json j = {{"law", law_name(r.law)},
                        {"c", r.c.value},
                        {"pattern", "disk"},
                        {"metric", metric},
                        {"L_frac", L_frac},
                        {"l_edges", L_frac * target.bbox_diagonal / ratio / target.mean_edge_length}};
    if (r.law == CPC_LAW_LOGPOISSON)
        j["lp_lambda"] = r.lp_lambda.value, j["lp_beta"] = r.lp_beta.value;
    else
        j["sigma"] = r.sigma.value;
    return j;
}

// ln Q = a ln(value) + b with c E[(ln W)^2] held at s: the covariance of ln(value) gives s / a^2
// (l and L unchanged), so a = sqrt(s / its slope), and the fit is redone on a ln(value).
cpc_fit_value fit_exponent(const Input& in, cpc_fit_options options, double s, cpc_fit_report& report) {
    const cpc_fit_value slope = report.c_mean_log_w_squared;
    const double a = std::sqrt(s / slope.value);
    std::vector<double> x(in.values.size());
    for (std::size_t v = 0; v < x.size(); ++v)  // unused vertices' values are ignored, whatever they hold
        x[v] = a * (options.quantity == CPC_QUANTITY_Q ? std::log(in.values[v]) : in.values[v]);
    options.quantity = CPC_QUANTITY_LNQ;
    cpc_fit_report_init(&report);
    check(cpc_mesh_fit(in.mesh, x.data(), x.size(), &options, &report));
    return {a, 0.5 * a * slope.se / slope.value};
}

void write_atomic(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    std::ofstream out(tmp);
    out << text;
    out.close();
    if (!out || std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw Fail{"cannot write " + path, 2};
    }
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"cpc-fit: the compound Poisson cascade that made a texture, as a report and a cpc-bake preset"};
    std::string path, property = "lnq", channel, metric_name = "fmm", preset_out, preset_mesh;
    bool values_are_q = false, srgb = false, json = false;
    double exponent_s = 0;
    cpc_fit_options options;
    cpc_fit_options_init(&options);
    app.set_version_flag("--version", std::string("cpc-fit ") + cpc_version_string());
    app.add_option("input", path, "PLY (or other mesh) with a per-vertex scalar, or a grey image (.png, .exr)")
        ->required()
        ->check(CLI::ExistingFile);
    app.add_option("--property", property, "Mesh: the vertex property holding ln Q (or Q with --q)")->capture_default_str();
    app.add_flag("--q", values_are_q, "Mesh: the property holds Q, not ln Q (images always hold Q-like values)");
    app.add_option("--channel", channel, "EXR: the channel read (default Y, else the first)");
    app.add_flag("--srgb", srgb, "PNG: decode sRGB to linear light first");
    app.add_option("--metric", metric_name, "Surface distance")
        ->check(CLI::IsMember(model_flags::kMetrics))
        ->capture_default_str();
    app.add_option("--samples", options.samples, "Sample centres")->check(CLI::Range(16u, 100000u))->capture_default_str();
    app.add_option("--seed", options.seed, "Seed of the sample centres")->capture_default_str();
    app.add_option("--max-distance", options.max_distance, "Farthest distance measured, in bounding-box diagonals")
        ->check(CLI::Range(1e-6, 1.0))
        ->capture_default_str();
    app.add_option("--law-threshold", options.law_threshold,
                   "Standard errors the third cumulant must lie off the log-normal's for log-Poisson")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--fit-exponent", exponent_s,
                   "Values a monotone map of Q: fit a of ln Q = a ln(value) + b, holding c E[(ln W)^2] at this")
        ->check(CLI::Range(1e-6, 1e3));
    app.add_option("--threads", options.threads, "Worker threads (0 = all)")->check(CLI::NonNegativeNumber);
    app.add_option("--preset-out", preset_out, "Write the fitted model as a cpc-bake preset (JSON)");
    app.add_option("--preset-mesh", preset_mesh, "Express the preset's l for this mesh (default: the input)")
        ->check(CLI::ExistingFile);
    app.add_flag("--json", json, "Machine-readable report on stdout");
    model_flags::refuse_flags_as_values(app);
    CLI11_PARSE(app, argc, argv);

    cpc_context ctx = nullptr;
    cpc_mesh target = nullptr;
    Input in;
    int status = 0;
    try {
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = CPC_ENGINE_REFERENCE;
        check(cpc_context_create(&o, &ctx));
        in = read_input(ctx, path, property, channel, srgb);
        options.quantity = values_are_q || is_image(path) ? CPC_QUANTITY_Q : CPC_QUANTITY_LNQ;
        options.metric = model_flags::kMetrics.at(metric_name);
        cpc_fit_report report;
        cpc_fit_report_init(&report);
        check(cpc_mesh_fit(in.mesh, in.values.data(), in.values.size(), &options, &report));
        const cpc_fit_value a = exponent_s > 0 ? fit_exponent(in, options, exponent_s, report) : cpc_fit_value{1, 0};
        if (json) {
            const std::vector<std::string> warnings = fit_warnings(report);
            std::cout << json_text::dump(report_json(report, a, path, warnings)) << std::endl;
            for (const std::string& w : warnings) std::fprintf(stderr, "cpc-fit: warning: %s\n", w.c_str());
        } else {
            print_report(report, a, path);
        }
        if (!preset_out.empty()) {
            cpc_mesh_info info, target_info;
            cpc_mesh_info_init(&info);
            check(cpc_mesh_get_info(in.mesh, &info));
            target_info = info;
            if (!preset_mesh.empty()) {
                check(cpc_mesh_load(ctx, preset_mesh.c_str(), &target));
                check(cpc_mesh_get_info(target, &target_info));
            }
            write_atomic(preset_out, preset_json(report, info, target_info, metric_name).dump(2) + "\n");
        }
    } catch (const Fail& f) {
        std::fprintf(stderr, "cpc-fit: %s\n", f.what.c_str());
        status = f.code;
    }
    cpc_mesh_destroy(&target);
    cpc_mesh_destroy(&in.mesh);
    cpc_context_destroy(&ctx);
    return status;
}
