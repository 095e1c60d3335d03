// SPDX-License-Identifier: Apache-2.0
// The CPU reference engine: per multiplier, a bounded Dijkstra from its
// centre, accumulating ln W f(d/r) in fixed point.  Vertices are split into
// chunks handed out dynamically to threads; every multiplier is a pure
// function of (seed, vertex, index), so the split changes nothing.
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "engine/engine.hpp"
#include "engine/multipliers.hpp"
#include "engine/orientation.hpp"
#include "geodesic/bounded_front.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

// One thread's fronts: each multiplier's ball with ln W f(d/r) summed into its vertices.
class FrontWorker {
public:
    FrontWorker(const MeshData& mesh, const Cascade& cascade)
        : cascade_(cascade), front_(mesh, MetricKind(cascade.metric)) {}
    std::size_t add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums) {
        return front_.run(seeds, m.radius, [&](uint32_t v, float d) {
            const float f = pattern_value(cascade_.pattern, d * m.inv_radius);
            sums[v].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
        });
    }

private:
    const Cascade& cascade_;
    BoundedFront front_;
};

class ReferenceEngine final : public Engine {
public:
    explicit ReferenceEngine(int threads) : threads_(threads) {}
    const char* name() const override { return "reference"; }
    std::string description() const override {
        return "reference CPU engine, " + std::to_string(resolve_threads(threads_)) + " threads";
    }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress,
                         const WorkShare& share) override {
        return accumulate_multipliers(mesh, cascade, threads_, progress, share, "reference",
                                      [&]() { return std::make_shared<FrontWorker>(mesh, cascade); });
    }
    // Maps and the curvature density are drawn by the shared CPU enumeration (visit_multipliers).
    EngineSupport supports(const Cascade&) const override { return {true, true, true}; }
    FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                                  const ProgressFn& progress, const WorkShare& share) override {
        return cpc::synthesise_oriented(mesh, cascade, orientation, threads_, progress, share);
    }

private:
    int threads_;
};

}  // namespace

std::unique_ptr<Engine> make_reference_engine(int threads) { return std::make_unique<ReferenceEngine>(threads); }

}  // namespace cpc
