// SPDX-License-Identifier: Apache-2.0
#include "geodesic/bounded_front.hpp"

#include <algorithm>

#include "util/kernel_code.hpp"

namespace cpc {
namespace {

CsrGraph graph_of(const MeshData& m) {
    return {m.row_offsets.data(), m.neighbours.data(), m.edge_lengths.data(), m.vertex_count()};
}

}  // namespace

const char* metric_name(MetricKind kind) {
    switch (kind) {
        case MetricKind::Graph: return "graph";
        case MetricKind::Fmm: return "fmm";
        case MetricKind::Euclidean: return "euclidean";
    }
    return "unknown";
}

BoundedFront::BoundedFront(const MeshData& mesh, MetricKind metric)
    : mesh_(mesh), metric_(metric), dijkstra_(metric == MetricKind::Graph ? graph_of(mesh) : CsrGraph{}) {
    if (metric == MetricKind::Graph) return;
    const std::size_t n = mesh.vertex_count();
    stamp_.assign(n, 0);
    distance_.assign(n, 0.0f);
    ball_.resize(n);
    if (metric == MetricKind::Fmm) {
        flags_.assign(n, 0);
        chord_.resize(n);
        source_.assign(3 * n, 0.0);
        limits_.assign(4 * n, 0.0f);
        second_distance_.assign(n, 0.0f);
        second_source_.assign(3 * n, 0.0);
        second_limits_.assign(4 * n, 0.0f);
        near_.resize(n);
        far_.resize(n);
        fmm_delta_ = kc::cpc_fmm_delta(mesh.whole_report().mean_edge_length);
    }
}

uint32_t BoundedFront::next_stamp() {
    if (stamp_counter_ == UINT32_MAX) {  // wrapped: forget every old front
        std::fill(stamp_.begin(), stamp_.end(), 0u);
        stamp_counter_ = 0;
    }
    return ++stamp_counter_;
}

std::size_t BoundedFront::run_fmm(const kc::cpc_seeds& seeds, float radius) {
    const float* angles = mesh_.corner_angles.data();
    return kc::cpc_fmm_front(mesh_.positions.data(), mesh_.corner_offsets.data(), mesh_.corner_pairs.data(), angles,
                             angles + 4 * std::size_t(mesh_.corner_offsets.back()), kc::uint(mesh_.vertex_count()),
                             &seeds, radius, fmm_delta_, next_stamp(), stamp_.data(), distance_.data(), chord_.data(),
                             flags_.data(), source_.data(), limits_.data(), second_distance_.data(), second_source_.data(),
                             second_limits_.data(), near_.data(), far_.data(), ball_.data());
}

std::size_t BoundedFront::run_euclidean(const kc::cpc_seeds& seeds, float radius) {
    return kc::cpc_euclidean_front(mesh_.positions.data(), mesh_.row_offsets.data(), mesh_.neighbours.data(), 1, &seeds,
                                   radius, next_stamp(), stamp_.data(), distance_.data(), ball_.data());
}

}  // namespace cpc
