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
#include "geodesic/bounded_front.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

class ReferenceEngine final : public Engine {
public:
    explicit ReferenceEngine(int threads) : threads_(threads) {}
    const char* name() const override { return "reference"; }
    std::string description() const override {
        return "reference CPU engine, " + std::to_string(resolve_threads(threads_)) + " threads";
    }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress) override {
        const auto t0 = Clock::now();
        const std::size_t n = mesh.vertex_count();
        std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[n]());
        const int threads = resolve_threads(threads_);
        // Many more chunks than threads for balance; small enough to report progress.
        const std::size_t items = multiplier_items(mesh, cascade);
        const std::size_t chunk = std::max<std::size_t>(64, std::min<std::size_t>(4096, items / (64 * threads) + 1));
        const std::size_t chunks = (items + chunk - 1) / chunk;
        std::atomic<uint64_t> multipliers{0}, updates{0};
        FieldData out;
        out.engine = "reference";
        out.threads = threads;
        out.seconds_setup = seconds_since(t0);
        const auto t1 = Clock::now();

        run_chunks(chunks, threads, progress, [&]() {
            return [&, front = std::make_shared<BoundedFront>(mesh, MetricKind(cascade.metric))](std::size_t c) {
                uint64_t my_multipliers = 0, my_updates = 0;
                const uint32_t begin = uint32_t(c * chunk), end = uint32_t(std::min(items, (c + 1) * chunk));
                for (uint32_t k = begin; k < end; ++k)
                    my_multipliers += visit_multipliers(mesh, cascade, k, [&](const kc::cpc_seeds& seeds, const Multiplier& m) {
                        my_updates += front->run(seeds, m.radius, [&](uint32_t v, float d) {
                            const float f = pattern_value(cascade.pattern, d * m.inv_radius);
                            sums[v].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
                        });
                    });
                multipliers += my_multipliers;
                updates += my_updates;
            };
        });

        const double K = cascade.normalisation();
        out.log_q.resize(n);
        for (std::size_t v = 0; v < n; ++v) out.log_q[v] = double(sums[v].load()) / kFixedPointScale - K;
        out.multipliers = multipliers;
        out.vertex_updates = updates;
        out.seconds_synthesis = seconds_since(t1);
        out.seconds_fronts = out.seconds_synthesis;
        return out;
    }

private:
    int threads_;
};

}  // namespace

std::unique_ptr<Engine> make_reference_engine(int threads) { return std::make_unique<ReferenceEngine>(threads); }

}  // namespace cpc
