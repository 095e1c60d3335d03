// The CPU reference engine: per multiplier, a bounded Dijkstra from its
// centre, accumulating ln W f(d/r) in fixed point.  Vertices are split into
// chunks handed out dynamically to threads; every multiplier is a pure
// function of (seed, vertex, index), so the split changes nothing.
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "engine/engine.hpp"
#include "geodesic/bounded_front.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

class ReferenceEngine final : public Engine {
public:
    explicit ReferenceEngine(int threads) : threads_(threads) {}
    const char* name() const override { return "reference"; }
    std::string description() const override {
        const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
        return "reference CPU engine, " + std::to_string(threads_ > 0 ? threads_ : hw) + " threads";
    }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress) override {
        const auto t0 = Clock::now();
        const std::size_t n = mesh.vertex_count();
        std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[n]());
        const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
        const int threads = threads_ > 0 ? threads_ : hw;
        // Many more chunks than threads for balance; small enough to report progress.
        // Work items: vertices, or triangles when centres lie on the surface.
        const std::size_t items = cascade.surface_centres ? mesh.triangles.size() / 3 : n;
        const std::size_t chunk = std::max<std::size_t>(64, std::min<std::size_t>(4096, items / (64 * threads) + 1));
        const std::size_t chunks = (items + chunk - 1) / chunk;
        std::atomic<std::size_t> next{0}, done{0};
        std::atomic<bool> stop{false};
        std::atomic<uint64_t> multipliers{0}, updates{0};
        std::exception_ptr failure;
        std::mutex failure_mutex;
        FieldData out;
        out.engine = "reference";
        out.threads = threads;
        out.seconds_setup = seconds_since(t0);
        const auto t1 = Clock::now();

        std::atomic<int> finished{0};
        double reported = -1.0;
        auto report = [&]() {
            const double fraction = double(done.load()) / double(chunks);
            if (progress && !stop && fraction - reported >= 0.005 && fraction < 1.0) {
                reported = fraction;
                if (progress(fraction)) stop = true;
            }
        };
        auto work = [&](bool reports) {
            try {
                BoundedFront front(mesh, MetricKind(cascade.metric));
                uint64_t my_multipliers = 0, my_updates = 0;
                for (;;) {
                    if (stop.load(std::memory_order_relaxed)) break;
                    const std::size_t c = next.fetch_add(1);
                    if (c >= chunks) break;
                    const uint32_t begin = uint32_t(c * chunk), end = uint32_t(std::min(items, (c + 1) * chunk));
                    for (uint32_t k = begin; k < end; ++k) {
                        const bool surface = cascade.surface_centres;
                        const double area = surface ? mesh.triangle_areas[k] : (mesh.used[k] ? mesh.vertex_areas[k] : 0.0);
                        if (!(area > 0.0)) continue;
                        const uint32_t count = surface ? cascade.count_in_triangle(k, area) : cascade.count_at(k, area);
                        for (uint32_t j = 0; j < count; ++j) {
                            kc::cpc_seeds seeds;
                            Multiplier m;
                            if (surface) {
                                double b1, b2;
                                m = cascade.multiplier_in_triangle(k, j, b1, b2);
                                const uint32_t* t = &mesh.triangles[3 * size_t(k)];
                                kc::cpc_seeds_in_triangle(mesh.positions.data(), t[0], t[1], t[2], b1, b2, &seeds);
                            } else {
                                m = cascade.multiplier(k, j);
                                kc::cpc_seeds_at_vertex(mesh.positions.data(), k, &seeds);
                            }
                            my_updates += front.run(seeds, m.radius, [&](uint32_t v, float d) {
                                const float f = pattern_value(cascade.pattern, d * m.inv_radius);
                                sums[v].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
                            });
                        }
                        my_multipliers += count;
                    }
                    done.fetch_add(1);
                    if (reports) report();
                }
                multipliers += my_multipliers;
                updates += my_updates;
            } catch (...) {
                std::lock_guard<std::mutex> lock(failure_mutex);
                if (!failure) failure = std::current_exception();
                stop = true;
            }
            ++finished;
        };

        std::vector<std::thread> pool;
        for (int t = 1; t < threads; ++t) pool.emplace_back(work, false);
        work(true);  // the calling thread is worker 0 and owns the progress callback
        while (finished.load() < threads) {  // keep reporting while the others finish
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            report();
        }
        for (std::thread& t : pool) t.join();
        if (failure) std::rethrow_exception(failure);
        if (stop) fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");
        if (progress && progress(1.0)) fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");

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
