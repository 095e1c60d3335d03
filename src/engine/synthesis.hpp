// SPDX-License-Identifier: Apache-2.0
// The one way into a synthesis: the caller's choices prepared into a job
// (maps averaged onto triangles, the curvature density, the work limits, the
// orientation field), then routed to the engine when it says it supports the
// job, else to the reference paths, which support everything.  Every engine
// gives the same texture bit for bit, so routing changes only the speed.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "engine/engine.hpp"
#include "engine/orientation.hpp"

namespace cpc {

// What a synthesis takes beyond the resolved cascade, as plain arrays: the
// API's translation of cpc_params.  Pointers are the caller's, read during
// prepare_synthesis only.
struct SynthesisInputs {
    std::size_t map_length = 0;  // values in each map below
    const double* c_map = nullptr;
    const double* sigma_map = nullptr;
    const double* l_map = nullptr;
    const double* L_map = nullptr;
    int curvature_density = 0;            // 0 or 1
    double anisotropy = 1.0;              // >= 1; 1 and no orientation: round patterns
    const double* orientation = nullptr;  // 3 per vertex, or null for the axis
    std::array<double, 3> axis{{1.0, 0.0, 0.0}};
    uint64_t max_multipliers = uint64_t(1) << 31;
    uint64_t max_vertex_updates = uint64_t(1) << 30;
    ProgressFn progress;
};

// A job ready to run: the cascade with its maps and curvature density, the
// expected multipliers of one texture, and the orientation field (null: round).
struct SynthesisJob {
    Cascade cascade;
    double expected = 0;
    std::shared_ptr<const Orientation> orientation;
    ProgressFn progress;
};

// `cascade` (resolved scales, law, pattern, metric, seed) with the inputs' maps, checked.
Cascade with_maps(Cascade cascade, const SynthesisInputs& inputs, const MeshData& mesh);

// The job, checked: a block's halo against the patterns' reach, the expected
// multipliers and vertex updates of `work` textures against the limits.
// Throws INVALID_PARAMETER or TOO_MUCH_WORK naming the problem.
SynthesisJob prepare_synthesis(const MeshData& mesh, const Cascade& resolved, const SynthesisInputs& inputs,
                               double work);

// How far a pattern reaches from its centre: the largest L, longer along an ellipse's axis.
double pattern_reach(const Cascade& cascade, double anisotropy, const MeshData& mesh);

// Whether `engine` runs `job` itself: its maps, curvature density and orientation all supported.
bool engine_supports(const Engine& engine, const SynthesisJob& job);

// One cascade (or one share of it) of the job: on `engine` where it supports
// it, else on the reference engine with `threads` threads; a block's frontier
// checked, and ln Q with the local K where maps vary it.  `cascade` is the
// job's or one channel's copy of it.
FieldData run_synthesis(Engine& engine, int threads, const MeshData& mesh, const SynthesisJob& job,
                        const Cascade& cascade, const ProgressFn& progress, const WorkShare& share = WorkShare());

// ln Q from the engines (the global K subtracted) with the local K where maps vary it.
void localise_normalisation(FieldData& result, const Cascade& cascade);

}  // namespace cpc
