// Percentiles of sorted samples, by linear interpolation between order statistics.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace cpc {

template <class T>
double percentile_of(const std::vector<T>& sorted, double p) {
    if (sorted.empty()) return 0.0;
    const double pos = p / 100.0 * double(sorted.size() - 1);
    const std::size_t i = std::size_t(std::floor(pos));
    if (i + 1 >= sorted.size()) return double(sorted.back());
    const double w = pos - double(i);
    return double(sorted[i]) + w * (double(sorted[i + 1]) - double(sorted[i]));
}

}  // namespace cpc
