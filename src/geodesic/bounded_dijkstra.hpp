// SPDX-License-Identifier: Apache-2.0
// The graph metric: Dijkstra along mesh edges from one source, stopped at a
// radius.  Single-precision distances (the device engine computes the same
// sums in the same order), a binary heap with lazy deletion, and a touched
// list so a search costs only what it reaches, never O(n).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace cpc {

// CSR adjacency: neighbours of v at [offsets[v], offsets[v+1]).
struct CsrGraph {
    const uint32_t* offsets = nullptr;
    const uint32_t* neighbours = nullptr;
    const float* lengths = nullptr;
    std::size_t vertex_count = 0;
};

class BoundedDijkstra {
public:
    explicit BoundedDijkstra(const CsrGraph& graph)
        : graph_(graph), distance_(graph.vertex_count, std::numeric_limits<float>::infinity()) {}

    // Calls visit(vertex, distance) once per vertex with distance < radius, in
    // order of increasing distance.  Returns the number of vertices visited.
    template <class Visit>
    std::size_t run(uint32_t source, float radius, Visit&& visit) {
        const float zero = 0.0f;
        return run_seeds(&source, &zero, 1, radius, visit);
    }

    // The same from several start vertices with initial distances (a centre inside a triangle).
    template <class Visit>
    std::size_t run_seeds(const uint32_t* seeds, const float* seed_dist, std::size_t count, float radius,
                          Visit&& visit) {
        std::size_t visited = 0;
        if (!(radius > 0.0f)) return 0;
        for (std::size_t i = 0; i < count; ++i)
            if (seed_dist[i] < radius) relax(seeds[i], seed_dist[i]);
        while (!heap_.empty()) {
            std::pop_heap(heap_.begin(), heap_.end(), Later());
            const auto [d, v] = heap_.back();
            heap_.pop_back();
            if (d > distance_[v]) continue;  // stale entry
            visit(v, d);
            ++visited;
            for (uint32_t e = graph_.offsets[v]; e < graph_.offsets[v + 1]; ++e) {
                const float nd = d + graph_.lengths[e];
                if (nd < radius) relax(graph_.neighbours[e], nd);
            }
        }
        for (uint32_t v : touched_) distance_[v] = std::numeric_limits<float>::infinity();
        touched_.clear();
        return visited;
    }

private:
    using Entry = std::pair<float, uint32_t>;
    struct Later {
        bool operator()(const Entry& a, const Entry& b) const { return a.first > b.first; }
    };

    void relax(uint32_t v, float d) {
        if (!(d < distance_[v])) return;
        if (distance_[v] == std::numeric_limits<float>::infinity()) touched_.push_back(v);
        distance_[v] = d;
        heap_.emplace_back(d, v);
        std::push_heap(heap_.begin(), heap_.end(), Later());
    }

    CsrGraph graph_;
    std::vector<float> distance_;
    std::vector<uint32_t> touched_;
    std::vector<Entry> heap_;
};

}  // namespace cpc
