// SPDX-License-Identifier: Apache-2.0
// Percentiles of samples, by linear interpolation between order statistics.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <type_traits>
#include <utility>
#include <vector>

#include "util/parallel.hpp"

namespace cpc {

// The p-th percentile of n samples whose k-th smallest is at(k); at is asked for k = i and then
// k = i + 1, or for k = n - 1 alone.
template <class At>
double percentile_by(std::size_t n, double p, At&& at) {
    if (n == 0) return 0.0;
    const double pos = p / 100.0 * double(n - 1);
    const std::size_t i = std::size_t(std::floor(pos));
    if (i + 1 >= n) return at(n - 1);
    const double w = pos - double(i);
    const double a = at(i);
    return a + w * (at(i + 1) - a);
}

template <class T>
double percentile_of(const std::vector<T>& sorted, double p) {
    return percentile_by(sorted.size(), p, [&](std::size_t k) { return double(sorted[k]); });
}

// An unsigned key per value, ordered as the values are (finite ones; -0 before +0).
template <class T>
auto sort_key(T value) {
    using Key = std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>;
    Key u;
    std::memcpy(&u, &value, sizeof u);
    constexpr Key sign = Key(1) << (8 * sizeof(Key) - 1);
    return (u & sign) ? Key(~u) : Key(u | sign);
}

// The k-th smallest of the samples, on all threads: the samples counted by their keys' top 16
// bits, then those of k's bin alone selected.  The same value as nth_element's.
template <class T>
T select_on_threads(const std::vector<T>& samples, std::size_t k) {
    constexpr int kBins = 1 << 16;
    constexpr int kShift = 8 * int(sizeof(sort_key(T()))) - 16;
    const std::size_t n = samples.size(), parts = std::size_t(resolve_threads(0));
    const std::size_t part = (n + parts - 1) / parts;
    std::vector<std::vector<uint32_t>> counts(parts, std::vector<uint32_t>(kBins, 0));
    const auto each_part = [&](auto&& work) {
        run_chunks(parts, int(parts), ProgressFn(), [&]() {
            return [&](std::size_t c) { work(c, c * part, std::min(n, (c + 1) * part)); };
        });
    };
    each_part([&](std::size_t c, std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) ++counts[c][sort_key(samples[i]) >> kShift];
    });
    std::size_t below = 0, bin = 0;
    for (;; ++bin) {
        std::size_t in_bin = 0;
        for (std::size_t c = 0; c < parts; ++c) in_bin += counts[c][bin];
        if (below + in_bin > k) break;
        below += in_bin;
    }
    std::vector<std::vector<T>> picked(parts);
    each_part([&](std::size_t c, std::size_t begin, std::size_t end) {
        picked[c].reserve(counts[c][bin]);
        for (std::size_t i = begin; i < end; ++i)
            if ((sort_key(samples[i]) >> kShift) == bin) picked[c].push_back(samples[i]);
    });
    std::vector<T> in_bin;
    for (const auto& p : picked) in_bin.insert(in_bin.end(), p.begin(), p.end());
    const auto at = in_bin.begin() + std::ptrdiff_t(k - below);
    std::nth_element(in_bin.begin(), at, in_bin.end());
    return *at;
}

// Percentiles of samples in any order, without sorting them up front (sorting millions of
// samples takes as long as synthesising them): the first few queries select the two order
// statistics they need (linear time, permuting the samples), later ones sort them once; the
// first answers are kept for repeated queries.  The values are percentile_of's on the sorted
// samples.  Queries may come from several threads.
template <class T>
class Percentiles {
public:
    Percentiles() = default;
    explicit Percentiles(std::vector<T> samples) : samples_(std::move(samples)) {}
    Percentiles(const Percentiles& o) {
        std::lock_guard<std::mutex> lock(o.mutex_);
        samples_ = o.samples_;
        sorted_ = o.sorted_;
        selections_ = o.selections_;
        answers_ = o.answers_;
    }
    // While no query runs (a handle being set up).
    Percentiles& operator=(Percentiles&& o) noexcept {
        samples_ = std::move(o.samples_);
        sorted_ = o.sorted_;
        selections_ = o.selections_;
        answers_ = std::move(o.answers_);
        return *this;
    }

    double operator()(double p) const {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& [asked, value] : answers_)  // the same percentile is often asked twice
            if (asked == p) return value;
        const double value = compute(p);
        if (answers_.size() < 8) answers_.emplace_back(p, value);
        return value;
    }

private:
    double compute(double p) const {
        if (!sorted_ && ++selections_ > kSelections) {
            std::sort(samples_.begin(), samples_.end());
            sorted_ = true;
        }
        if (sorted_) return percentile_of(samples_, p);
        if (samples_.size() >= kSelectedOnThreads)
            return percentile_by(samples_.size(), p, [&](std::size_t k) { return double(select_on_threads(samples_, k)); });
        // The k-th smallest by selection; the next one is then the least of those after it.
        std::size_t selected = samples_.size();
        return percentile_by(samples_.size(), p, [&](std::size_t k) {
            const auto at = samples_.begin() + std::ptrdiff_t(k);
            if (k == selected + 1) return double(*std::min_element(at, samples_.end()));
            std::nth_element(samples_.begin(), at, samples_.end());
            selected = k;
            return double(*at);
        });
    }

    static constexpr int kSelections = 4;
    // From this many samples on, a selection runs on all threads (an atlas's covered texels:
    // millions, where nth_element on one thread took some 15 ms a query).
    static constexpr std::size_t kSelectedOnThreads = std::size_t(1) << 18;
    mutable std::mutex mutex_;
    mutable std::vector<T> samples_;
    mutable bool sorted_ = false;
    mutable int selections_ = 0;
    mutable std::vector<std::pair<double, double>> answers_;
};

}  // namespace cpc
