// SPDX-License-Identifier: Apache-2.0
// Chunks of work handed out dynamically to a pool of threads, the calling
// thread among them.  Results must not depend on which thread runs a chunk:
// callers accumulate in exact (integer) arithmetic.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>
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
    int finished = 0;  // threads done, under finish_mutex
    std::mutex finish_mutex;
    std::condition_variable finish_signal;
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
        {
            std::lock_guard<std::mutex> lock(finish_mutex);
            ++finished;
        }
        finish_signal.notify_one();
    };
    // 0 first, so every run reports its start and its end (and may be cancelled before any work),
    // however few chunks the calling thread gets to report between them.
    report();
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) {
        try {
            pool.emplace_back(run, false);
        } catch (const std::system_error&) {  // no thread to be had: the ones started share the work
            break;
        }
    }
    threads = int(pool.size()) + 1;
    run(true);
    // Reporting every 5 ms while the others finish, woken as the last one does (a sleep of 5 ms
    // at a time kept a short call's caller waiting up to 5 ms past its end).
    std::unique_lock<std::mutex> lock(finish_mutex);
    while (finished < threads) {
        finish_signal.wait_for(lock, std::chrono::milliseconds(5));
        lock.unlock();
        report();
        lock.lock();
    }
    lock.unlock();
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    if (stop || (progress && progress(1.0))) fail(CPC_ERROR_CANCELLED, "cancelled by the progress callback");
}

// run_chunks whose chunks each make a Result, handed to consume(k, result) in order of k, under a
// lock, as soon as the chunks before it have been: the output streams out between the chunks'
// work, not after it.  A chunk starts only within 2 * threads of the next one to consume, so
// however the threads are scheduled, no more than that many results wait in memory.
// make_worker() returns a thread's worker, Result(k).  consume returns false to stop: no more
// chunks are made or consumed (as after an exception in either, which is rethrown).
template <class Result, class MakeWorker, class Consume>
void run_in_order(std::size_t chunks, int threads, MakeWorker&& make_worker, Consume&& consume) {
    const std::size_t window = 2 * std::size_t(std::max(threads, 1));
    std::vector<Result> waiting(chunks);
    std::vector<char> done(chunks, 0);
    std::size_t next = 0;
    bool stopped = false;
    std::mutex order;
    std::condition_variable advanced;
    const auto stop = [&]() {
        const std::lock_guard<std::mutex> lock(order);
        stopped = true;
        advanced.notify_all();
    };
    run_chunks(chunks, threads, ProgressFn(), [&]() {
        return [&, worker = make_worker()](std::size_t k) mutable {
            {
                std::unique_lock<std::mutex> lock(order);
                advanced.wait(lock, [&] { return stopped || k < next + window; });
                if (stopped) return;
            }
            try {
                Result result = worker(k);
                std::unique_lock<std::mutex> lock(order);
                waiting[k] = std::move(result);
                done[k] = 1;
                while (!stopped && next < chunks && done[next]) {
                    const std::size_t ready = next++;
                    if (!consume(ready, static_cast<const Result&>(waiting[ready]))) stopped = true;
                    waiting[ready] = Result();  // its memory freed
                }
                advanced.notify_all();
            } catch (...) {
                stop();
                throw;
            }
        };
    });
}

// A fixed team of threads, the calling one among them, for many short rounds of
// work (too short to start threads for each): run(job) calls job(member) for
// every member in [0, size()) and returns once all have; the helpers wait
// between rounds.  The first exception of a round is rethrown by run.
class Team {
public:
    explicit Team(int threads) {
        for (int m = 1; m < threads; ++m) helpers_.emplace_back([this, m] { serve(m); });
    }
    Team(const Team&) = delete;
    Team& operator=(const Team&) = delete;
    ~Team() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            closing_ = true;
        }
        start_.notify_all();
        for (std::thread& t : helpers_) t.join();
    }

    int size() const { return int(helpers_.size()) + 1; }

    template <class Job>
    void run(Job&& job) {
        if (helpers_.empty()) return job(0);
        {
            std::lock_guard<std::mutex> lock(mutex_);
            job_ = std::function<void(int)>(std::ref(job));
            busy_ = int(helpers_.size());
            failure_ = nullptr;
            ++round_;
        }
        start_.notify_all();
        std::exception_ptr own;
        try {
            job(0);
        } catch (...) {
            own = std::current_exception();
        }
        std::unique_lock<std::mutex> lock(mutex_);
        done_.wait(lock, [&] { return busy_ == 0; });
        job_ = nullptr;
        if (own) std::rethrow_exception(own);
        if (failure_) std::rethrow_exception(failure_);
    }

private:
    void serve(int member) {
        unsigned long seen = 0;
        for (;;) {
            std::function<void(int)> job;
            {
                std::unique_lock<std::mutex> lock(mutex_);
                start_.wait(lock, [&] { return closing_ || round_ != seen; });
                if (closing_) return;
                seen = round_;
                job = job_;
            }
            std::exception_ptr failure;
            try {
                job(member);
            } catch (...) {
                failure = std::current_exception();
            }
            std::lock_guard<std::mutex> lock(mutex_);
            if (failure && !failure_) failure_ = failure;
            if (--busy_ == 0) done_.notify_one();
        }
    }

    std::mutex mutex_;
    std::condition_variable start_, done_;
    std::function<void(int)> job_;
    std::exception_ptr failure_;
    unsigned long round_ = 0;
    int busy_ = 0;
    bool closing_ = false;
    std::vector<std::thread> helpers_;  // last: started once the members they use exist
};

}  // namespace cpc
