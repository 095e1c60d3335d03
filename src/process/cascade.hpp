// The compound Poisson cascade as a random object (MODEL.md §1-2, §4): the
// resolved parameters, the normalisation K, and the multipliers themselves.
// Multiplier j at vertex k is a pure function of (seed, k, j), and the count
// at vertex k of (seed, k): the process is the same on any thread count,
// device or chunking.  Knows areas and scales, no mesh type.
#pragma once

#include <cstdint>

#include "process/law.hpp"
#include "process/pattern.hpp"

namespace cpc {

struct Multiplier {
    float radius;      // r in [l, L]
    float inv_radius;  // 1 / r, rounded once
    float log_w;       // ln W
};

struct Cascade {
    double l = 0, L = 0, c = 1;
    Law law;
    PatternKind pattern = PatternKind::Disk;
    int metric = 0;  // MetricKind (geodesic/bounded_front.hpp): the process does not measure
    bool surface_centres = false;  // centres uniform on triangles, else at vertices
    uint64_t seed = 1;

    // Throws INVALID_PARAMETER naming the offending value.
    void validate() const;
    // Expected multipliers per unit area: c (l^-2 - L^-2) / 2.
    double density() const;
    // K = 2 pi c ln(L/l) int_0^1 (M(f(rho)) - 1) rho drho.
    double normalisation() const;
    // Predicted plane moments (MODEL.md §5): E[ln Q] and Var[ln Q].
    double plane_mean_log() const;
    double plane_var_log() const;

    // N_k ~ Poisson(density * area_k) for vertex k.
    uint32_t count_at(uint32_t vertex, double area) const;
    // The j-th multiplier of vertex k.
    Multiplier multiplier(uint32_t vertex, uint32_t index) const;
    // Centres on the surface: the count of a triangle, and its j-th multiplier
    // with barycentric coordinates (b1, b2) of its centre.
    uint32_t count_in_triangle(uint32_t triangle, double area) const;
    Multiplier multiplier_in_triangle(uint32_t triangle, uint32_t index, double& b1, double& b2) const;
};


}  // namespace cpc
