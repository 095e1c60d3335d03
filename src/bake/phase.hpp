// SPDX-License-Identifier: Apache-2.0
// The share of a long computation that one of its loops does, reported to
// the caller's progress callback, which may cancel there.
#pragma once

#include <cstddef>

#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc::bake {

// Fractions f of this phase reach the callback as from + f (to - from).
// Only the thread that started the work reports (run_chunks relays its
// workers' progress to that thread).  Without a callback nothing is called.
class Phase {
public:
    Phase() = default;
    Phase(const ProgressFn& progress, double from, double to) : progress_(progress ? &progress : nullptr), from_(from), to_(to) {}

    // Throws cpc::Error CANCELLED when the callback asks to stop.
    void report(double fraction) const {
        if (progress_ && (*progress_)(from_ + fraction * (to_ - from_)))
            fail(CPC_ERROR_CANCELLED, "atlas cancelled by the progress callback");
    }

    // Reports item i of n every `stride` items: the check for a per-item loop.
    void every(std::size_t i, std::size_t n, std::size_t stride) const {
        if (progress_ && i % stride == 0) report(double(i) / double(n));
    }

    // The sub-share [from, to) of this phase.
    Phase part(double from, double to) const {
        Phase p = *this;
        // The end exactly: from_ + (to_ - from_) may round past to_, above the next phase's start.
        p.from_ = from >= 1.0 ? to_ : from_ + from * (to_ - from_);
        p.to_ = to >= 1.0 ? to_ : from_ + to * (to_ - from_);
        return p;
    }

    // For run_chunks, which stops its threads and throws CANCELLED itself.
    // How often it reports depends on the threads' timing; the callback hears
    // only `steps` fixed milestones, so that its calls are the same on every run.
    ProgressFn relay(int steps) const {
        if (!progress_) return {};
        const ProgressFn* progress = progress_;
        const double from = from_, span = to_ - from_;
        return [progress, from, span, steps, passed = 0](double f) mutable {
            while (passed < steps && f >= double(passed + 1) / steps) {
                ++passed;
                if ((*progress)(from + span * passed / steps)) return true;
            }
            return false;
        };
    }

private:
    const ProgressFn* progress_ = nullptr;
    double from_ = 0, to_ = 1;
};

}  // namespace cpc::bake
