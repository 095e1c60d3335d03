// SPDX-License-Identifier: Apache-2.0
// Percentiles without an up-front sort: the same values as interpolating
// between the sorted samples' order statistics, whatever the query order,
// the sample count or the thread asking.
#include <catch2/catch.hpp>

#include <algorithm>
#include <thread>
#include <vector>

#include "util/percentile.hpp"

namespace {

// Many repeated values, in no particular order.
std::vector<float> samples(size_t n) {
    std::vector<float> s(n);
    for (size_t k = 0; k < n; ++k) s[k] = float((k * 7919u) % 13u) * 0.5f - 2.0f + (k % 5 == 0 ? 0.125f * float(k) : 0.0f);
    return s;
}

const double kQueries[] = {50.0, 0.0, 100.0, 99.0, 1.0, 37.5, 62.25, 99.999, 0.001, 50.0, 12.0, 88.0};

}  // namespace

TEST_CASE("percentiles select or sort to the sorted samples' interpolated order statistics", "[percentile]") {
    for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(3), size_t(10), size_t(1001)}) {
        std::vector<float> sorted = samples(n);
        std::sort(sorted.begin(), sorted.end());
        const cpc::Percentiles<float> percentiles(samples(n));
        INFO(n << " samples");
        for (double p : kQueries) {  // more queries than are answered by selection
            INFO("percentile " << p);
            CHECK(percentiles(p) == cpc::percentile_of(sorted, p));
        }
        const cpc::Percentiles<float> copy(percentiles);  // sorted by now, and still the same
        for (double p : kQueries) CHECK(copy(p) == cpc::percentile_of(sorted, p));
    }
}

TEST_CASE("percentiles may be asked for from several threads at once", "[percentile]") {
    std::vector<float> sorted = samples(20000);
    std::sort(sorted.begin(), sorted.end());
    const cpc::Percentiles<float> percentiles(samples(20000));
    std::vector<int> wrong(4, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            for (int k = 0; k < 25; ++k) {
                const double p = double((k * 37 + t * 11) % 101);
                wrong[size_t(t)] += percentiles(p) != cpc::percentile_of(sorted, p);
            }
        });
    for (std::thread& th : threads) th.join();
    for (int w : wrong) CHECK(w == 0);
}
