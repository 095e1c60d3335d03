// SPDX-License-Identifier: Apache-2.0
#include "io/corner_pairs.hpp"

#include <algorithm>

namespace cpc {
namespace {

// Each vertex's corners in ascending order (a counting sort): its pairs then come out in order
// of their first corner, each vertex's after the one before.
void corners_by_vertex(const MeshData& mesh, std::vector<uint32_t>& start, std::vector<uint32_t>& corners) {
    const std::size_t vertices = mesh.vertex_count();
    start.assign(vertices + 1, 0);
    for (uint32_t v : mesh.triangles) ++start[v + 1];
    for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
    corners.resize(mesh.triangles.size());
    std::vector<uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < mesh.triangles.size(); ++c) corners[next[mesh.triangles[c]]++] = uint32_t(c);
}

}  // namespace

CornerPairs pair_corners(const MeshData& mesh, const std::vector<double>& uv) {
    std::vector<uint32_t> start, by_vertex;
    corners_by_vertex(mesh, start, by_vertex);
    auto same_uv = [&](uint32_t a, uint32_t b) { return uv[2 * a] == uv[2 * b] && uv[2 * a + 1] == uv[2 * b + 1]; };
    CornerPairs pairs;
    pairs.of_corner.resize(mesh.triangles.size());
    pairs.first.reserve(mesh.vertex_count());
    std::vector<uint32_t> sorted, lead, leaders;  // a many-cornered vertex's
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        const uint32_t* begin = by_vertex.data() + start[v];
        const uint32_t* end = by_vertex.data() + start[v + 1];
        const std::size_t base = pairs.first.size();
        if (end - begin <= 32) {  // the usual few corners: each compared with the vertex's pairs so far
            for (const uint32_t* c = begin; c != end; ++c) {
                std::size_t k = base;
                while (k < pairs.first.size() && !same_uv(pairs.first[k], *c)) ++k;
                if (k == pairs.first.size()) pairs.first.push_back(*c);
                pairs.of_corner[*c] = uint32_t(k);
            }
            continue;
        }
        // Many corners (a cone's apex): equal uvs side by side, each run led by its first corner.
        sorted.assign(begin, end);
        std::sort(sorted.begin(), sorted.end(), [&](uint32_t a, uint32_t b) {
            if (uv[2 * a] != uv[2 * b]) return uv[2 * a] < uv[2 * b];
            if (uv[2 * a + 1] != uv[2 * b + 1]) return uv[2 * a + 1] < uv[2 * b + 1];
            return a < b;
        });
        lead.resize(sorted.size());
        leaders.clear();
        for (std::size_t i = 0; i < sorted.size(); ++i) {
            lead[i] = i > 0 && same_uv(sorted[i - 1], sorted[i]) ? lead[i - 1] : sorted[i];
            if (lead[i] == sorted[i]) leaders.push_back(sorted[i]);
        }
        std::sort(leaders.begin(), leaders.end());
        for (std::size_t i = 0; i < sorted.size(); ++i)
            pairs.of_corner[sorted[i]] =
                uint32_t(base + std::size_t(std::lower_bound(leaders.begin(), leaders.end(), lead[i]) - leaders.begin()));
        pairs.first.insert(pairs.first.end(), leaders.begin(), leaders.end());
    }
    return pairs;
}

}  // namespace cpc
