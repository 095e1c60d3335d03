// SPDX-License-Identifier: Apache-2.0
// The multipliers of one work item, as every CPU consumer enumerates them:
// item k is vertex k (centres at vertices) or triangle k (centres on the
// surface), and its multipliers are pure functions of (seed, k, j).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "engine/engine.hpp"
#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/kernel_code.hpp"
#include "util/timing.hpp"

namespace cpc {

inline std::size_t multiplier_items(const MeshData& mesh, const Cascade& cascade) {
    return cascade.surface_centres ? mesh.triangles.size() / 3 : mesh.vertex_count();
}

// The area whose multipliers item k draws here: 0 where it draws none (an
// unused vertex, a degenerate triangle, an item another block owns).
inline double item_area(const MeshData& mesh, const Cascade& cascade, uint32_t k) {
    if (cascade.surface_centres) return mesh.owns_triangle(k) ? mesh.triangle_areas[k] : 0.0;
    return mesh.used[k] && mesh.owns_vertex(k) ? mesh.vertex_areas[k] : 0.0;
}

// The items [begin, end) of a share: contiguous runs of equal expected work
// (vertex updates, pi c ln(L/l) per unit area over the area of a vertex, plus
// one per multiplier), the same split wherever it is computed.
inline std::pair<std::size_t, std::size_t> share_items(const MeshData& mesh, const Cascade& cascade,
                                                       const WorkShare& share) {
    const std::size_t items = multiplier_items(mesh, cascade);
    if (share.count <= 1) return {0, items};
    const double per_vertex = std::max(mesh.report.area / double(std::max<std::size_t>(1, mesh.vertex_count())), 1e-300);
    std::vector<double> prefix(items + 1, 0.0);
    for (std::size_t k = 0; k < items; ++k) {
        const double area = item_area(mesh, cascade, uint32_t(k));
        double w = 0;
        if (area > 0) {
            const LocalParameters p = !cascade.maps ? LocalParameters{cascade.c, cascade.l, cascade.L, cascade.law}
                                      : cascade.surface_centres ? cascade.in_triangle(uint32_t(k))
                                                                : cascade.at_vertex(uint32_t(k));
            w = area * (3.14159265358979 * p.c * std::log(p.L / p.l) / per_vertex + p.density());
        }
        prefix[k + 1] = prefix[k] + w;
    }
    const auto boundary = [&](uint32_t i) -> std::size_t {
        if (i == 0) return 0;
        if (i >= share.count) return items;
        const double target = prefix[items] * double(i) / double(share.count);
        return std::size_t(std::lower_bound(prefix.begin() + 1, prefix.end(), target) - prefix.begin());
    };
    return {boundary(share.index), boundary(share.index + 1)};
}

// Calls visit(seeds, multiplier) for each multiplier of item k (the
// candidates the curvature-adapted density keeps); returns their count.
template <class Visit>
uint32_t visit_multipliers(const MeshData& mesh, const Cascade& cascade, uint32_t k, Visit&& visit) {
    const bool surface = cascade.surface_centres;
    const double area = item_area(mesh, cascade, k);
    if (!(area > 0.0)) return 0;
    const uint32_t key = surface ? mesh.triangle_key(k) : mesh.vertex_key(k);
    const uint32_t count = surface ? cascade.count_in_triangle(k, area, key) : cascade.count_at(k, area, key);
    uint32_t kept = 0;
    for (uint32_t j = 0; j < count; ++j) {
        kc::cpc_seeds seeds;
        Multiplier m;
        if (surface) {
            double b1, b2;
            m = cascade.multiplier_in_triangle(k, j, b1, b2, key);
            const uint32_t* t = &mesh.triangles[3 * std::size_t(k)];
            kc::cpc_seeds_in_triangle(mesh.positions.data(), t[0], t[1], t[2], b1, b2, &seeds);
        } else {
            m = cascade.multiplier(k, j, key);
            kc::cpc_seeds_at_vertex(mesh.positions.data(), k, &seeds);
        }
        if (!cascade.keeps(k, j, m, key)) continue;
        visit(seeds, m);
        ++kept;
    }
    return kept;
}

// Every multiplier of the cascade summed into per-vertex ln Q on `threads`
// CPU threads.  make_worker() runs once per thread and returns a pointer to
// an object whose add(seeds, multiplier, sums) adds one multiplier's
// contributions (in fixed point) and returns the vertices it reached.  The
// sums are exact, so the texture is the same for any thread count.
template <class MakeWorker>
FieldData accumulate_multipliers(const MeshData& mesh, const Cascade& cascade, int threads, const ProgressFn& progress,
                                 const WorkShare& share, const char* engine, MakeWorker&& make_worker) {
    const auto t0 = Clock::now();
    const std::size_t n = mesh.vertex_count();
    std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[n]());
    threads = resolve_threads(threads);
    // Many more chunks than threads for balance; small enough to report progress.
    const std::pair<std::size_t, std::size_t> range = share_items(mesh, cascade, share);
    const std::size_t first = range.first, items = range.second - range.first;
    const std::size_t chunk = std::max<std::size_t>(64, std::min<std::size_t>(4096, items / (64 * threads) + 1));
    const std::size_t chunks = (items + chunk - 1) / chunk;
    std::atomic<uint64_t> multipliers{0}, updates{0};
    FieldData out;
    out.engine = engine;
    out.threads = threads;
    out.seconds_setup = seconds_since(t0);
    const auto t1 = Clock::now();
    run_chunks(chunks, threads, progress, [&]() {
        return [&, worker = make_worker()](std::size_t c) {
            uint64_t my_multipliers = 0, my_updates = 0;
            const uint32_t begin = uint32_t(first + c * chunk), end = uint32_t(first + std::min(items, (c + 1) * chunk));
            for (uint32_t k = begin; k < end; ++k)
                my_multipliers += visit_multipliers(mesh, cascade, k, [&](const kc::cpc_seeds& seeds, const Multiplier& m) {
                    my_updates += worker->add(seeds, m, sums.get());
                });
            multipliers += my_multipliers;
            updates += my_updates;
        };
    });
    out.sums.resize(n);
    for (std::size_t v = 0; v < n; ++v) out.sums[v] = sums[v].load();
    set_log_q(out, cascade);
    out.multipliers = multipliers;
    out.vertex_updates = updates;
    out.seconds_synthesis = seconds_since(t1);
    out.seconds_fronts = out.seconds_synthesis;
    return out;
}

}  // namespace cpc
