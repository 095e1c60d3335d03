// SPDX-License-Identifier: Apache-2.0
// cpc-bake's pipeline: the mesh loaded, the texture synthesised by the strategy,
// the atlas baked, every output written together (or none) and the run reported.
#pragma once

#include "bake_options.hpp"
#include "bake_run.hpp"

namespace bake_pipeline {

// The OpenCL devices on stdout; the exit code.
int list_devices();

// Checks the outputs, then bakes, writes and reports what `options` ask for; the exit code
// (a failure said on stderr).  The options' parameters receive the maps and directions.
int run(bake_options::Options& options, bake_run::SynthesisStrategy& strategy);

}  // namespace bake_pipeline
