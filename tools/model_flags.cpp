// SPDX-License-Identifier: Apache-2.0
#include "model_flags.hpp"

#include <cmath>
#include <cstdlib>

namespace model_flags {

const Names kLaws = {{"lognormal", CPC_LAW_LOGNORMAL},
                     {"logpoisson", CPC_LAW_LOGPOISSON},
                     {"gamma", CPC_LAW_GAMMA},
                     {"uniform", CPC_LAW_UNIFORM},
                     {"twopoint", CPC_LAW_TWOPOINT}};
const Names kPatterns = {
    {"disk", CPC_PATTERN_DISK}, {"cone", CPC_PATTERN_CONE}, {"smooth", CPC_PATTERN_SMOOTH}, {"gaussian", CPC_PATTERN_GAUSSIAN}};
const Names kMetrics = {{"graph", CPC_METRIC_GRAPH}, {"fmm", CPC_METRIC_FMM}, {"euclidean", CPC_METRIC_EUCLIDEAN}};
const Names kCentres = {{"surface", CPC_CENTRES_SURFACE}, {"vertex", CPC_CENTRES_VERTEX}};

std::string choices(const Names& names) {
    std::string s;
    for (const auto& kv : names) s += (s.empty() ? "" : ", ") + kv.first;
    return s;
}

namespace {

CLI::Validator number_check(const char* name, const char* wanted, bool (*ok)(double)) {
    return CLI::Validator(
        [wanted, ok](std::string& text) -> std::string {
            char* end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            if (text.empty() || *end != '\0' || !std::isfinite(x) || !ok(x))
                return std::string("expected ") + wanted + ", got " + text;
            return "";
        },
        name);
}

}  // namespace

const CLI::Validator kPositive = number_check("POSITIVE", "a positive number", [](double x) { return x > 0; });
const CLI::Validator kNonNegative = number_check("NONNEGATIVE", "a number >= 0", [](double x) { return x >= 0; });
const CLI::Validator kAtLeastOne =
    number_check("COUNT", "a number >= 1", [](double x) { return x >= 1 && x < 1.8e19; });

void refuse_flags_as_values(CLI::App& app) {
    app.parse_complete_callback([&app] {
        for (const CLI::Option* opt : app.get_options()) {
            if (opt->get_type_size() == 0) continue;  // a flag takes no value
            for (const std::string& value : opt->results())
                if (value.size() > 1 && value[0] == '-' && app.get_option_no_throw(value.substr(0, value.find('='))))
                    throw CLI::ValidationError(opt->get_name(), "expected a value, got the flag '" + value +
                                                                    "' (for a file of that name, write ./" + value + ")");
        }
    });
}

void add_flags(CLI::App& app, Model& m, unsigned parts, const std::string& prefix) {
    cpc_params& p = m.params;
    if (parts & kWithScales) {
        m.opt_l = app.add_option("--l", m.l, prefix + "Smallest scale l, absolute (mesh units)")->check(kPositive);
        m.opt_l_edges = app.add_option("--l-edges", m.l_edges, prefix + "Smallest scale l in mean edge lengths")
                            ->check(kPositive)
                            ->capture_default_str();
        m.opt_L = app.add_option("--L", m.L, prefix + "Largest scale L, absolute (mesh units)")->check(kPositive);
        m.opt_L_frac = app.add_option("--L-frac", m.L_frac, prefix + "Largest scale L as a fraction of the bounding-box diagonal")
                           ->check(kPositive)
                           ->capture_default_str();
        m.opt_l->excludes(m.opt_l_edges);
        m.opt_L->excludes(m.opt_L_frac);
    }
    if (parts & kWithIntensity)
        app.add_option("--c", p.c, prefix + "Intensity c of the multiplier process")->check(kPositive)->capture_default_str();
    if (parts & kWithLaw) {
        app.add_option("--law", m.law, prefix + "Multiplier law: " + choices(kLaws))
            ->check(CLI::IsMember(kLaws))
            ->capture_default_str();
        app.add_option("--sigma", p.sigma, prefix + "Log-normal: standard deviation of ln W")->capture_default_str();
        app.add_option("--lp-lambda", p.lp_lambda, prefix + "Log-Poisson: lambda")->capture_default_str();
        app.add_option("--lp-beta", p.lp_beta, prefix + "Log-Poisson: beta in (0,1)")->capture_default_str();
        app.add_option("--gamma-k", p.gamma_k, prefix + "Gamma: shape k")->capture_default_str();
        app.add_option("--uniform-a", p.uniform_a, prefix + "Uniform: half-width a in (0,1)")->capture_default_str();
        app.add_option("--w1", p.tp_w1, prefix + "Two-point: low value w1 < 1")->capture_default_str();
        app.add_option("--w2", p.tp_w2, prefix + "Two-point: high value w2 > 1")->capture_default_str();
    }
    if (parts & kWithPattern)
        app.add_option("--pattern", m.pattern, prefix + "Pattern f(d/r): " + choices(kPatterns))
            ->check(CLI::IsMember(kPatterns))
            ->capture_default_str();
    if (parts & kWithMetric)
        app.add_option("--metric", m.metric, prefix + "Surface distance: " + choices(kMetrics))
            ->check(CLI::IsMember(kMetrics))
            ->capture_default_str();
    if (parts & kWithCentres)
        app.add_option("--centres", m.centres,
                       prefix + "Multiplier centres: surface (uniform on triangles) or vertex (the seed's)")
            ->check(CLI::IsMember(kCentres))
            ->capture_default_str();
}

int parse(CLI::App& app, int argc, char** argv, int usage) {
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return usage;
    }
    return -1;
}

void read_units(Model& m) {
    if (!m.opt_l) return;
    if (m.opt_l->count()) m.l_absolute = true;
    if (m.opt_l_edges->count()) m.l_absolute = false;
    if (m.opt_L->count()) m.L_absolute = true;
    if (m.opt_L_frac->count()) m.L_absolute = false;
}

void apply(Model& m) {
    cpc_params& p = m.params;
    p.l = m.l_absolute ? m.l : m.l_edges;
    p.l_unit = m.l_absolute ? CPC_UNIT_ABSOLUTE : CPC_UNIT_MEAN_EDGE;
    p.L = m.L_absolute ? m.L : m.L_frac;
    p.L_unit = m.L_absolute ? CPC_UNIT_ABSOLUTE : CPC_UNIT_BBOX_DIAGONAL;
    p.law = kLaws.at(m.law);
    p.pattern = kPatterns.at(m.pattern);
    p.metric = kMetrics.at(m.metric);
    p.centres = kCentres.at(m.centres);
}

}  // namespace model_flags
