// SPDX-License-Identifier: Apache-2.0
// The compound Poisson cascade as a random object (MODEL.md §1-2, §4): the
// resolved parameters, the normalisation K, and the multipliers themselves.
// Multiplier j at vertex k is a pure function of (seed, k, j), and the count
// at vertex k of (seed, k): the process is the same on any thread count,
// device or chunking.  Knows areas and scales, no mesh type.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "process/law.hpp"
#include "process/pattern.hpp"

namespace cpc {

struct Multiplier {
    float radius;      // r in [l, L]
    float inv_radius;  // 1 / r, rounded once
    float log_w;       // ln W
};

// Factors of the parameters that vary over the surface (the seed's
// inhomogeneity maps): per vertex, and per triangle the mean of its corners'.
// An empty vector leaves that parameter uniform.  The law factor scales the
// log-normal sigma.
struct ParameterMaps {
    std::vector<double> c, law, l, L;                 // per vertex
    std::vector<double> c_tri, law_tri, l_tri, L_tri;  // per triangle
};

// Gaussian curvature for the curvature-adapted density (the seed's "local
// curvature may adapt the multiplier density"): per vertex, and per
// triangle the mean of its corners'.
struct CurvatureDensity {
    std::vector<double> vertex, triangle;
};

// The parameters in force at one vertex or triangle.
struct LocalParameters {
    double c, l, L;
    Law law;
    double density() const { return c * (1.0 / (l * l) - 1.0 / (L * L)) / 2.0; }
};

struct Cascade {
    double l = 0, L = 0, c = 1;
    Law law;
    PatternKind pattern = PatternKind::Disk;
    int metric = 0;  // MetricKind (geodesic/bounded_front.hpp): the process does not measure
    bool surface_centres = false;  // centres uniform on triangles, else at vertices
    uint64_t seed = 1;
    std::shared_ptr<const ParameterMaps> maps;  // null: the parameters are the same everywhere
    // Non-null: the density at scale r is multiplied by the plane's ball area
    // over the curved one's (cpc_curvature_density_factor), so every point is
    // covered at every scale as on the plane.  Drawn as candidates at the
    // factor's bound over [l, L], each kept with probability factor / bound.
    std::shared_ptr<const CurvatureDensity> curvature;

    // Throws INVALID_PARAMETER naming the offending value (of a map, its vertex).
    void validate() const;
    // The parameters at vertex k, or in triangle t.
    LocalParameters at_vertex(uint32_t k) const;
    LocalParameters in_triangle(uint32_t t) const;
    // K with the parameters at each of n vertices (normalisation() without maps).
    std::vector<double> normalisations(std::size_t n) const;
    // Expected multipliers per unit area: c (l^-2 - L^-2) / 2.
    double density() const;
    // K = 2 pi c ln(L/l) int_0^1 (M(f(rho)) - 1) rho drho.
    double normalisation() const;
    // Predicted plane moments (MODEL.md §5): E[ln Q] and Var[ln Q].
    double plane_mean_log() const;
    double plane_var_log() const;

    // The density factor's largest value over [l, L] where the curvature is K
    // (it is monotone in r), and its mean over the scale law: the candidates'
    // and the kept multipliers' densities over the plain one.
    static double curvature_bound(double K, double l, double L);
    static double curvature_mean(double K, double l, double L);
    // Whether candidate `index` of item k (a triangle with surface centres,
    // else a vertex), drawn by `key`, is kept; always true without curvature.
    bool keeps(uint32_t item, uint32_t index, const Multiplier& m, uint32_t key) const;

    // N_k ~ Poisson(density * area_k) for vertex k (candidates, with curvature),
    // drawn by `key` (the vertex's index in the whole mesh when the mesh is a
    // block of one).
    uint32_t count_at(uint32_t vertex, double area, uint32_t key) const;
    uint32_t count_at(uint32_t vertex, double area) const { return count_at(vertex, area, vertex); }
    // The j-th multiplier of vertex k.
    Multiplier multiplier(uint32_t vertex, uint32_t index, uint32_t key) const;
    Multiplier multiplier(uint32_t vertex, uint32_t index) const { return multiplier(vertex, index, vertex); }
    // Centres on the surface: the count of a triangle, and its j-th multiplier
    // with barycentric coordinates (b1, b2) of its centre.
    uint32_t count_in_triangle(uint32_t triangle, double area, uint32_t key) const;
    uint32_t count_in_triangle(uint32_t triangle, double area) const { return count_in_triangle(triangle, area, triangle); }
    Multiplier multiplier_in_triangle(uint32_t triangle, uint32_t index, double& b1, double& b2, uint32_t key) const;
    Multiplier multiplier_in_triangle(uint32_t triangle, uint32_t index, double& b1, double& b2) const {
        return multiplier_in_triangle(triangle, index, b1, b2, triangle);
    }
};


}  // namespace cpc
