// SPDX-License-Identifier: Apache-2.0
// cpc-bake's run, from its flags to its outputs and summary: the options
// (bake_options), the pipeline (bake_pipeline) and the report (bake_report).
// What differs in cpc-bake-mpi (its flags, who reads the mesh, how the texture is
// synthesised, what the summary adds) is a synthesis strategy; each program's main picks one.
#pragma once

#include <cpc.h>

#include <CLI/CLI.hpp>

#include <string>

#include "bake_report.hpp"

namespace bake_run {

// Exit codes, stable for scripts.
enum Exit { kOk = 0, kFailure = 1, kUsage = 2, kInput = 3, kOutput = 4, kCancelled = 5 };

class SynthesisStrategy {
public:
    virtual ~SynthesisStrategy() = default;
    virtual const char* program() const = 0;  // the name messages and --version start with
    virtual bool root() const { return true; }  // this process writes the outputs and the summary
    virtual void add_flags(CLI::App&) {}
    // Why these flags are refused (exit 2), or "".
    virtual std::string refusal(int /*channels*/) const { return ""; }
    virtual bool holds_mesh() const { return true; }  // this process reads the mesh
    // The texture's `channels` fields into fields[0..channels-1] (the caller owns them); on
    // failure `failure` says what failed.
    virtual cpc_result synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int channels,
                                  double correlation, cpc_field fields[3], std::string& failure) = 0;
    virtual void amend(cpc_field_report&) const {}     // the work as the summary counts it
    virtual void describe(bake_report::Facts&) const {}  // the summary's additions
};

// One process, the library's own synthesis.
class LocalSynthesis : public SynthesisStrategy {
public:
    const char* program() const override { return "cpc-bake"; }
    cpc_result synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int channels,
                          double correlation, cpc_field fields[3], std::string& failure) override;
};

// The running program's name (the strategy's), which messages start with.
const char* program();

// A message on stderr, prefixed with the program's name.
void say(const char* format, ...) __attribute__((format(printf, 1, 2)));

// Parses the flags, bakes and reports; the process's exit code.
int run(int argc, char** argv, SynthesisStrategy& strategy);

}  // namespace bake_run
