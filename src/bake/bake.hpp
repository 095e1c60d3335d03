// SPDX-License-Identifier: Apache-2.0
// Textures into atlas texels.  Two ways: interpolate a field's vertex values
// across each triangle (the seed's texture, as a renderer would show it), or
// evaluate ln Q at every texel's own surface point from the fronts
// themselves, so patterns smaller than a triangle stay round and sharp.
// Then gutters: each chart is dilated so filtered sampling never reaches
// the background.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bake/texel_map.hpp"
#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/default_init.hpp"
#include "util/kernel_code.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {

enum TexelState : uint8_t { kBackground = 0, kGutter = 1, kCovered = 2 };

struct BakedImage {
    int width = 0, height = 0;
    // Texel-sized: first written by the bakes' threads, in parallel, rather than zeroed first.
    UninitVector<float> log_q;    // per texel, rows top to bottom; finite everywhere
    UninitVector<uint8_t> state;  // TexelState per texel
    std::size_t covered = 0, gutter = 0;
    double background_log_q = 0;  // mean ln Q of the covered texels, given to the background
};

// ln Q of the vertices (one per mesh vertex) interpolated at each covered texel, on `threads`
// threads (0: every core; each texel on its own, the same image on any count).
BakedImage bake_vertex_values(const MeshData& mesh, const TexelMap& map, const std::vector<double>& vertex_log_q,
                              int threads = 1);

// Sums ln W f(d/r) of single multipliers into the covered texels of a map,
// in 2^-32 fixed point like the engines, with d measured at the texel's own
// surface point: from the front's distances at the triangle's corners
// through the triangle's unfolded virtual source (fmm), along straight
// lines to the centre (euclidean), or through the nearest corner (graph).
class TexelAccumulator {
public:
    // map and lists (list_texels of map) are kept by reference.
    TexelAccumulator(const MeshData& mesh, const TexelMap& map, const TexelLists& lists, int metric,
                     PatternKind pattern);
    ~TexelAccumulator();
    // Adds one multiplier into sums (one per covered texel, in lists.texels order).
    // Returns the texels it reached.
    std::size_t add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums);

private:
    struct State;
    State* state_;
};

// Every multiplier of the cascade evaluated at the texels: ln Q = sum - K.
// Deterministic for any thread count.  Throws CANCELLED when progress asks.
BakedImage bake_texels(const MeshData& mesh, const TexelMap& map, const Cascade& cascade, int threads,
                       const ProgressFn& progress);

// Fills up to `gutter` texels around the covered ones, ring by ring, each
// with the mean of its already filled 8-neighbours; the rest gets the mean
// of the covered texels.  The same image on any number of threads (0: all).
void dilate(BakedImage& image, int gutter, int threads = 0);

}  // namespace cpc::bake
