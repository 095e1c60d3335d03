// SPDX-License-Identifier: Apache-2.0
// The model's flags, one table for every tool that takes them (cpc-bake,
// cpc-bake-mpi, cpc-analyze, cpc-fit): the scales, the intensity, the law and
// its parameters, the pattern, the metric and the centres, with the names the
// flags accept and the cpc.h values they stand for.
#pragma once

#include <cpc.h>

#include <CLI/CLI.hpp>

#include <cstdint>
#include <map>
#include <string>

namespace model_flags {

using Names = std::map<std::string, int32_t>;
extern const Names kLaws, kPatterns, kMetrics, kCentres;

// "a, b, c": a table's names for help texts.
std::string choices(const Names& names);

// Number checks that say what they want (CLI11's print DBL_MAX's 309 digits).
extern const CLI::Validator kPositive, kNonNegative, kAtLeastOne;

// The flags' values.  c and the law parameters are bound to params directly; the
// scales and names reach it through apply().
struct Model {
    cpc_params params;
    std::string law = "lognormal", pattern = "disk", metric = "fmm", centres = "surface";
    double l = 0, L = 0, l_edges = 2.0, L_frac = 0.25;
    bool l_absolute = false, L_absolute = false;  // l, L in mesh units (flags or a preset)
    CLI::Option *opt_l = nullptr, *opt_l_edges = nullptr, *opt_L = nullptr, *opt_L_frac = nullptr;
    Model() { cpc_params_init(&params); }
};

enum Part : unsigned {
    kWithScales = 1,
    kWithIntensity = 2,
    kWithLaw = 4,
    kWithPattern = 8,
    kWithMetric = 16,
    kWithCentres = 32,
    kWithEvery = 63
};

// Adds the flags of the parts given; `prefix` begins each description.
void add_flags(CLI::App& app, Model& model, unsigned parts, const std::string& prefix = "");
// Makes parsing refuse a flag given where a value belongs (CLI11 would take `--preview --json`'s
// `--json` as the preview's file name), as a CLI::ValidationError naming both.
void refuse_flags_as_values(CLI::App& app);
// Parses argv: help and version exit as CLI11 has them (their code returned), any other parse
// error is said and `usage` returned; -1 to go on.
int parse(CLI::App& app, int argc, char** argv, int usage);
// After parsing: the scale flags given decide the units (over a preset's).
void read_units(Model& model);
// The scales with their units and the names' values into model.params.
// The names must be in their tables (the flags check; a preset's are checked by the caller).
void apply(Model& model);

}  // namespace model_flags
