// SPDX-License-Identifier: Apache-2.0
// Chunks of work handed out dynamically to a pool of threads, the calling
// thread among them.  Results must not depend on which thread runs a chunk:
// callers accumulate in exact (integer) arithmetic.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "util/error.hpp"

namespace cpc {

// Returns true to cancel; called from the thread that started the work.
using ProgressFn = std::function<bool(double fraction)>;

inline int resolve_threads(int threads) {
    return threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
}

// Runs worker(chunk) for every chunk in [0, chunks) on `threads` threads.
// make_worker() is called once on each thread and returns its worker, so a
// thread keeps its own scratch state.  Progress is reported from the calling
// thread; cancelling throws Error(CANCELLED) once the threads have stopped.
// The first exception of any thread is rethrown.
template <class MakeWorker>
void run_chunks(std::size_t chunks, int threads, const ProgressFn& progress, MakeWorker&& make_worker) {
    std::atomic<std::size_t> next{0}, done{0};
    std::atomic<bool> stop{false};
    std::atomic<int> finished{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    double reported = -1.0;
    auto report = [&]() {
        const double fraction = chunks ? double(done.load()) / double(chunks) : 1.0;
        if (progress && !stop && fraction - reported >= 0.005 && fraction < 1.0) {
            reported = fraction;
            if (progress(fraction)) stop = true;
        }
    };
    auto run = [&](bool reports) {
        try {
            auto worker = make_worker();
            for (;;) {
                if (stop.load(std::memory_order_relaxed)) break;
                const std::size_t c = next.fetch_add(1);
                if (c >= chunks) break;
                worker(c);
                done.fetch_add(1);
                if (reports) report();
            }
        } catch (...) {
            std::lock_guard<std::mutex> lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            stop = true;
        }
        ++finished;
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(run, false);
    run(true);
    while (finished.load() < threads) {  // keep reporting while the others finish
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        report();
    }
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    if (stop || (progress && progress(1.0))) fail(CPC_ERROR_CANCELLED, "cancelled by the progress callback");
}

}  // namespace cpc
