// The multipliers of one work item, as every CPU consumer enumerates them:
// item k is vertex k (centres at vertices) or triangle k (centres on the
// surface), and its multipliers are pure functions of (seed, k, j).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/kernel_code.hpp"

namespace cpc {

inline std::size_t multiplier_items(const MeshData& mesh, const Cascade& cascade) {
    return cascade.surface_centres ? mesh.triangles.size() / 3 : mesh.vertex_count();
}

// Calls visit(seeds, multiplier) for each multiplier of item k; returns their count.
template <class Visit>
uint32_t visit_multipliers(const MeshData& mesh, const Cascade& cascade, uint32_t k, Visit&& visit) {
    const bool surface = cascade.surface_centres;
    const double area = surface ? mesh.triangle_areas[k] : (mesh.used[k] ? mesh.vertex_areas[k] : 0.0);
    if (!(area > 0.0)) return 0;
    const uint32_t count = surface ? cascade.count_in_triangle(k, area) : cascade.count_at(k, area);
    for (uint32_t j = 0; j < count; ++j) {
        kc::cpc_seeds seeds;
        Multiplier m;
        if (surface) {
            double b1, b2;
            m = cascade.multiplier_in_triangle(k, j, b1, b2);
            const uint32_t* t = &mesh.triangles[3 * std::size_t(k)];
            kc::cpc_seeds_in_triangle(mesh.positions.data(), t[0], t[1], t[2], b1, b2, &seeds);
        } else {
            m = cascade.multiplier(k, j);
            kc::cpc_seeds_at_vertex(mesh.positions.data(), k, &seeds);
        }
        visit(seeds, m);
    }
    return count;
}

}  // namespace cpc
