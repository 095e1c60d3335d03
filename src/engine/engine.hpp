// SPDX-License-Identifier: Apache-2.0
// The internal interface every synthesis engine implements, so the API, the
// tests and the benchmarks treat the reference and the device engines alike.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/default_init.hpp"
#include "util/kernel_code.hpp"
#include "util/parallel.hpp"

namespace cpc {


struct FieldData {
    // Sum of ln W f(d/r) per vertex, in units of 2^-32 (kFixedPointScale).  resize() leaves them
    // unwritten: every engine writes each one (a device straight into this memory).
    UninitVector<int64_t> sums;
    std::vector<double> log_q;  // ln Q per vertex: sums / scale - K
    const char* engine = "";    // the engine that computed it (static string)
    uint64_t multipliers = 0;
    uint64_t vertex_updates = 0;
    double seconds_setup = 0;
    double seconds_synthesis = 0;  // everything below together, for either engine
    double seconds_upload = 0;     // mesh to the device (0 when already there)
    double seconds_sampling = 0;   // counts and multiplier draws
    double seconds_fronts = 0;     // geodesic fronts and the reduction
    double seconds_readback = 0;   // ln Q back to the host
    int threads = 1;
};

// One of `count` shares of a cascade's multipliers, balanced by expected work
// (share_items in engine/multipliers.hpp): the shares' sums add up, exactly,
// to the whole cascade's, on any devices or processes.
struct WorkShare {
    uint32_t index = 0, count = 1;
};

struct Orientation;  // engine/orientation.hpp

// The features beyond a plain cascade that an engine computes itself; the
// entry point (engine/synthesis.hpp) sends a job needing any other to the
// reference engine, which has them all.
struct EngineSupport {
    bool maps = false;         // Cascade::maps
    bool curvature = false;    // Cascade::curvature
    bool orientation = false;  // synthesise_oriented
};

class Engine {
public:
    virtual ~Engine() = default;
    virtual const char* name() const = 0;
    // What runs the work, for people: "reference CPU engine, 2 threads", "OpenCL: <device>".
    virtual std::string description() const = 0;
    // The multipliers of `share` summed into per-vertex sums and ln Q.
    // Throws cpc::Error (CANCELLED when progress asks to stop).
    virtual FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress,
                                 const WorkShare& share = WorkShare()) = 0;
    // What it runs of this cascade beyond a plain one (none unless it says so).
    virtual EngineSupport supports(const Cascade&) const { return {}; }
    // Oriented patterns, where supports(cascade).orientation; others throw INTERNAL.
    virtual FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                                          const ProgressFn& progress, const WorkShare& share = WorkShare());
};

// The threaded CPU reference engine; threads = 0 means all hardware threads.
std::unique_ptr<Engine> make_reference_engine(int threads);

// Knobs of the OpenCL engine; 0 means the engine's own choice.  The texture
// does not depend on any of them.
struct OpenCLTuning {
    unsigned work_group = 0;       // work-items per group of the table kernels (64)
    unsigned launches = 0;         // launches the dense kernel's work is split into
    unsigned stamp_limit = 0;      // stamps a dense worker's fmm or euclidean fronts count to before
                                   // it clears its marks (2^32 - 1); graph fronts reset their balls
    double delta_edges = 16;       // bucket width of the near-far fronts (the dense kernel's and the
                                   // work-group ones), in mean edge lengths
    unsigned dense_workers = 0;    // work-items of the dense kernel (compute units)
    uint64_t scratch_budget = 0;   // bytes of table scratch per launch (256 MiB)
    bool force_tables = false;     // use the table kernels even on a CPU
    unsigned private_log = 0;      // table kernels: fronts whose table has up to 2^this entries keep it in
                                   // private memory (6 to 10; 6: expected balls up to 24 vertices)
    unsigned group_from_log = 0;   // table kernels: fronts whose table has 2^this entries or more run one
                                   // per work-group (10: expected balls above about 250 vertices)
    unsigned local_log = 0;        // ... in local memory up to 2^this entries (what fits 32 KiB of it)
    bool reference_for_metrics = false;  // on CPU devices run fmm and euclidean on the reference
                                         // engine: the same texture, natively compiled, faster than
                                         // PoCL's build of those kernels
    unsigned table_shrink = 0;     // table kernels: first tables this many octaves smaller (tests: most
                                   // fronts overflow and are rerun, class after class)
    std::string kernel_defines;    // put after the generated #defines: a device feature forced on or
                                   // off, or (tests) a kernel renamed so the driver refuses it
    std::string kernel_dir;        // (mutation checks) the kernels' sources read from this directory
                                   // instead of the copies built into the library
    bool morton_copy = false;      // store the mesh renumbered along the Morton curve (a GPU's copy) even
                                   // where the device reads host memory (there: the mesh's arrays in place)
};

// Several engines as one: share i of their work runs on engine i, on its own
// host thread, and the fixed-point sums are added (the texture of one engine).
std::unique_ptr<Engine> make_multi_engine(std::vector<std::unique_ptr<Engine>> engines);

// The OpenCL engine on device `device_index` (< 0: a GPU if any, else the
// first supported device).  Throws NO_DEVICE, UNSUPPORTED or DEVICE.
std::unique_ptr<Engine> make_opencl_engine(int device_index, const OpenCLTuning& tuning = {});

// ln W f(d/r) is summed as 64-bit integers in units of 2^-32 (see
// kernels/cascade.cl), so the sum is exact and independent of order.
constexpr double kFixedPointScale = 4294967296.0;
inline int64_t to_fixed_point(float contribution) { return kc::cpc_fixed_point(contribution); }

// out.log_q from out.sums, with the cascade's global K subtracted; every path
// from sums to a texture goes through here, so they agree bit for bit.
inline void set_log_q(FieldData& out, const Cascade& cascade) {
    const double K = cascade.normalisation();
    out.log_q.resize(out.sums.size());
    for (std::size_t v = 0; v < out.sums.size(); ++v) out.log_q[v] = double(out.sums[v]) / kFixedPointScale - K;
}

}  // namespace cpc
