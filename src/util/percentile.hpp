// SPDX-License-Identifier: Apache-2.0
// Percentiles of samples, by linear interpolation between order statistics.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <mutex>
#include <utility>
#include <vector>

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
    mutable std::mutex mutex_;
    mutable std::vector<T> samples_;
    mutable bool sorted_ = false;
    mutable int selections_ = 0;
    mutable std::vector<std::pair<double, double>> answers_;
};

}  // namespace cpc
