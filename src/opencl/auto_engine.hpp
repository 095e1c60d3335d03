// SPDX-License-Identifier: Apache-2.0
// The `auto` engine: a device engine beside the reference, each synthesis on
// the one that figures measured on this machine say is faster for its metric
// and its size.  The engines give the same texture bit for bit, so the choice
// changes only the time.  The figures come from a quick probe on two small
// spheres, kept in the program cache folder (opencl/program.hpp) so that a
// machine probes once per device, driver, thread count and library version.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <utility>

#include "engine/engine.hpp"

namespace cpc {

// Seconds of a warm synthesis as fixed + per_update * vertex updates.
struct SpeedLine {
    double fixed = 0, per_update = 0;
    double seconds(double updates) const { return fixed + per_update * updates; }
};

// Per metric (MetricKind: graph, fmm, euclidean), the device's and the reference's lines: round
// patterns at [metric], oriented ones at [kOrientedLines + metric] (zero where not measured yet, or
// where the device has none: the round line stands in).
constexpr int kOrientedLines = 3;
struct SpeedFigures {
    std::array<SpeedLine, 6> device, reference;
    std::string source;  // "measured", "cached" or "given"
};

// Both round lines of every metric from warm syntheses of the default workload on two icospheres.
SpeedFigures measure_speed(Engine& device, Engine& reference);

// The device's and the reference's oriented lines of `metric` (anisotropy 4 along an axis); zero
// where the device does not support oriented patterns.
std::pair<SpeedLine, SpeedLine> measure_oriented(Engine& device, Engine& reference, int metric);

// The figures of this pair from the cache, else the round lines measured and stored there.
SpeedFigures cached_speed(Engine& device, Engine& reference);

// The auto engine over the two with these figures.
std::unique_ptr<Engine> make_auto_engine(std::unique_ptr<Engine> device, std::unique_ptr<Engine> reference,
                                         const SpeedFigures& figures);

// The auto engine over the two with their cached or measured figures; an oriented line not known yet
// is measured at the first oriented job of its metric and kept in the cache.
std::unique_ptr<Engine> make_measuring_auto_engine(std::unique_ptr<Engine> device, std::unique_ptr<Engine> reference);

// make_measuring_auto_engine of `device` beside a reference engine of `threads`.
std::unique_ptr<Engine> make_auto_engine(std::unique_ptr<Engine> device, int threads);

}  // namespace cpc
