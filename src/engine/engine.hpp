// The internal interface every synthesis engine implements, so the API, the
// tests and the benchmarks treat the reference and the device engines alike.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/kernel_code.hpp"

namespace cpc {

// Returns true to cancel; called from the thread that called synthesise.
using ProgressFn = std::function<bool(double fraction)>;

struct FieldData {
    std::vector<double> log_q;  // ln Q per vertex, K subtracted
    uint64_t multipliers = 0;
    uint64_t vertex_updates = 0;
    double seconds_setup = 0;
    double seconds_synthesis = 0;
    int threads = 1;
};

class Engine {
public:
    virtual ~Engine() = default;
    virtual const char* name() const = 0;
    // Throws cpc::Error (CANCELLED when progress asks to stop).
    virtual FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress) = 0;
};

// The threaded CPU reference engine; threads = 0 means all hardware threads.
std::unique_ptr<Engine> make_reference_engine(int threads);

// ln W f(d/r) is summed as 64-bit integers in units of 2^-32 (see
// kernels/cascade.cl), so the sum is exact and independent of order.
constexpr double kFixedPointScale = 4294967296.0;
inline int64_t to_fixed_point(float contribution) { return kc::cpc_fixed_point(contribution); }

}  // namespace cpc
