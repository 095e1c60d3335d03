// SPDX-License-Identifier: Apache-2.0
// Several engines as one texture: engine i runs share i of the multipliers on
// its own host thread and the fixed-point sums are added, so the texture is
// the one any single engine gives, bit for bit.
#include <atomic>
#include <exception>
#include <thread>

#include "engine/engine.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

class MultiEngine final : public Engine {
public:
    explicit MultiEngine(std::vector<std::unique_ptr<Engine>> engines) : engines_(std::move(engines)) {
        if (engines_.empty()) fail(CPC_ERROR_INVALID_PARAMETER, "a multi-device engine needs at least one engine");
    }
    const char* name() const override { return engines_.front()->name(); }
    std::string description() const override {
        std::string text = std::to_string(engines_.size()) + " devices:";
        for (std::size_t i = 0; i < engines_.size(); ++i)
            text += (i ? "; " : " ") + std::string("[") + std::to_string(i) + "] " + engines_[i]->description();
        return text;
    }

    // What every one of its engines supports.
    EngineSupport supports(const Cascade& cascade) const override {
        EngineSupport all{true, true, true};
        for (const auto& e : engines_) {
            const EngineSupport s = e->supports(cascade);
            all.maps &= s.maps, all.curvature &= s.curvature, all.orientation &= s.orientation;
        }
        return all;
    }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress,
                         const WorkShare& share) override {
        return combine(cascade, progress, share, [&](Engine& e, const ProgressFn& mine, const WorkShare& piece) {
            return e.synthesise(mesh, cascade, mine, piece);
        });
    }

    FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                                  const ProgressFn& progress, const WorkShare& share) override {
        return combine(cascade, progress, share, [&](Engine& e, const ProgressFn& mine, const WorkShare& piece) {
            return e.synthesise_oriented(mesh, cascade, orientation, mine, piece);
        });
    }

private:
    template <class Run>
    FieldData combine(const Cascade& cascade, const ProgressFn& progress, const WorkShare& share, Run&& run_one) {
        // Share `share` of the caller is cut again into one piece per engine: share.count *
        // engines pieces in all, so the pieces of every share tile the work exactly once.
        const uint32_t k = uint32_t(engines_.size());
        std::vector<FieldData> parts(k);
        std::vector<std::exception_ptr> errors(k);
        std::atomic<bool> cancelled{false};
        const auto run = [&](uint32_t i) {
            try {
                const ProgressFn mine = i == 0 && progress ? ProgressFn([&](double f) {
                    if (progress(f)) cancelled = true;
                    return cancelled.load();
                })
                                                           : ProgressFn([&](double) { return cancelled.load(); });
                parts[i] = run_one(*engines_[i], mine, WorkShare{share.index * k + i, share.count * k});
            } catch (...) {
                errors[i] = std::current_exception();
                cancelled = true;  // the others stop at their next progress report
            }
        };
        std::vector<std::thread> threads;
        for (uint32_t i = 1; i < k; ++i) threads.emplace_back(run, i);
        run(0);
        for (std::thread& t : threads) t.join();
        // A real failure outranks the cancellations it caused in the others.
        for (uint32_t i = 0; i < k; ++i)
            if (errors[i]) {
                try {
                    std::rethrow_exception(errors[i]);
                } catch (const Error& e) {
                    if (e.code() != CPC_ERROR_CANCELLED) throw;
                }
            }
        for (uint32_t i = 0; i < k; ++i)
            if (errors[i]) std::rethrow_exception(errors[i]);
        FieldData out = std::move(parts[0]);
        for (uint32_t i = 1; i < k; ++i) {
            const FieldData& p = parts[i];
            for (std::size_t v = 0; v < out.sums.size(); ++v) out.sums[v] += p.sums[v];
            out.multipliers += p.multipliers;
            out.vertex_updates += p.vertex_updates;
            // The engines ran side by side: the slowest one's phases are the texture's.
            out.seconds_setup = std::max(out.seconds_setup, p.seconds_setup);
            out.seconds_synthesis = std::max(out.seconds_synthesis, p.seconds_synthesis);
            out.seconds_upload = std::max(out.seconds_upload, p.seconds_upload);
            out.seconds_sampling = std::max(out.seconds_sampling, p.seconds_sampling);
            out.seconds_fronts = std::max(out.seconds_fronts, p.seconds_fronts);
            out.seconds_readback = std::max(out.seconds_readback, p.seconds_readback);
            out.threads += p.threads;
        }
        set_log_q(out, cascade);
        out.engine = name();
        return out;
    }

    std::vector<std::unique_ptr<Engine>> engines_;
};

}  // namespace

std::unique_ptr<Engine> make_multi_engine(std::vector<std::unique_ptr<Engine>> engines) {
    return std::make_unique<MultiEngine>(std::move(engines));
}

}  // namespace cpc
