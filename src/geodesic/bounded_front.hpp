// SPDX-License-Identifier: Apache-2.0
// The bounded fronts of every metric behind one interface: graph (Dijkstra
// along edges), fmm (straight lines across triangles with carried sources,
// kernels/metric.cl) and euclidean (walk the surface, measure straight
// lines).  Each reports every vertex with distance < radius exactly once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "geodesic/bounded_dijkstra.hpp"
#include "mesh/mesh_data.hpp"
#include "util/kernel_code.hpp"

namespace cpc {

enum class MetricKind { Graph = 0, Fmm = 1, Euclidean = 2 };

const char* metric_name(MetricKind kind);

class BoundedFront {
public:
    BoundedFront(const MeshData& mesh, MetricKind metric);

    // Calls visit(vertex, distance) for each vertex with distance < radius.
    template <class Visit>
    std::size_t run(uint32_t source, float radius, Visit&& visit) {
        kc::cpc_seeds seeds;
        kc::cpc_seeds_at_vertex(mesh_.positions.data(), source, &seeds);
        return run(seeds, radius, visit);
    }

    // The same from a centre anywhere (kernels/metric.cl: cpc_seeds).
    template <class Visit>
    std::size_t run(const kc::cpc_seeds& seeds, float radius, Visit&& visit) {
        if (metric_ == MetricKind::Graph) return dijkstra_.run_seeds(seeds.vertex, seeds.dist, seeds.count, radius, visit);
        const std::size_t count = metric_ == MetricKind::Fmm ? run_fmm(seeds, radius) : run_euclidean(seeds, radius);
        for (std::size_t i = 0; i < count; ++i) visit(ball_[i], distance_[ball_[i]]);
        return count;
    }

private:
    std::size_t run_fmm(const kc::cpc_seeds& seeds, float radius);
    std::size_t run_euclidean(const kc::cpc_seeds& seeds, float radius);
    uint32_t next_stamp();

    const MeshData& mesh_;
    MetricKind metric_;
    BoundedDijkstra dijkstra_;
    // State of the current front, valid where stamp_[v] == the front's stamp.
    std::vector<uint32_t> stamp_;
    std::vector<float> distance_;
    std::vector<int32_t> flags_;        // fmm: in the near queue, on the far pile, relaxed, two windows
    std::vector<float> chord_;          // fmm: straight-line distance to the centre
    std::vector<double> source_;        // fmm: carried source, 3 per vertex
    std::vector<float> limits_;         // fmm: how far its beam may turn each way, 4 per vertex
    std::vector<float> second_distance_;  // fmm: each vertex's second window (another source's): distance,
    std::vector<double> second_source_;   // source, 3 per vertex,
    std::vector<float> second_limits_;    // and limits, 4 per vertex
    std::vector<uint32_t> near_;        // fmm: the near queue (circular)
    std::vector<uint32_t> far_;         // fmm: the far pile
    std::vector<uint32_t> ball_;        // vertices reached by the current front
    uint32_t stamp_counter_ = 0;
    float fmm_delta_ = 0;               // fmm: the bucket width (cpc_fmm_delta)
};

}  // namespace cpc
