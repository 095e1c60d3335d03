// SPDX-License-Identifier: Apache-2.0
// cpc-bake's run, shared with cpc-bake-mpi: paints a compound Poisson cascade
// texture on a mesh and writes it as a PLY with per-vertex q, lnq and colours,
// and on request as an EXR texture atlas with the mesh's OBJ + MTL and a PNG
// preview.  The flags are read into options, the pipeline does the work.
#include "bake_run.hpp"

#include <cstdarg>
#include <cstdio>

#include "bake_options.hpp"
#include "bake_pipeline.hpp"

namespace bake_run {

namespace {

const char* kProgram = "cpc-bake";  // the strategy's program, set as the run starts

}  // namespace

const char* program() { return kProgram; }

void say(const char* format, ...) {
    std::va_list args;
    va_start(args, format);
    std::fprintf(stderr, "%s: ", kProgram);
    std::vfprintf(stderr, format, args);
    std::fputc('\n', stderr);
    va_end(args);
}

cpc_result LocalSynthesis::synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int channels,
                                      double correlation, cpc_field fields[3], std::string& failure) {
    const cpc_result r = channels == 3 ? cpc_field_synthesize_channels(context, mesh, params, correlation, 3, fields)
                                       : cpc_field_synthesize(context, mesh, params, &fields[0]);
    if (r != CPC_SUCCESS) failure = cpc_last_error();
    return r;
}

int run(int argc, char** argv, SynthesisStrategy& strategy) {
    kProgram = strategy.program();
    bake_options::Options options;
    if (const int code = bake_options::parse(argc, argv, strategy, options); code != bake_options::kGoOn) return code;
    if (options.list_devices) return bake_pipeline::list_devices();
    return bake_pipeline::run(options, strategy);
}

}  // namespace bake_run
