// SPDX-License-Identifier: Apache-2.0
#include "bake/uv_islands.hpp"

#include <algorithm>
#include <limits>

#include "util/union_find.hpp"

namespace cpc::bake {
std::vector<uint32_t> uv_islands(const MeshData& mesh, const std::vector<double>& corner_uvs) {
    const std::size_t faces = mesh.triangles.size() / 3;
    struct Half {
        uint64_t key;
        uint32_t corner, next;  // corners at the edge's two ends
    };
    std::vector<Half> half;
    half.reserve(3 * faces);
    for (uint32_t t = 0; t < faces; ++t)
        for (uint32_t k = 0; k < 3; ++k) {
            const uint32_t a = mesh.triangles[3 * t + k], b = mesh.triangles[3 * t + (k + 1) % 3];
            if (a != b) half.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), 3 * t + k, 3 * t + (k + 1) % 3});
        }
    std::sort(half.begin(), half.end(),
              [](const Half& x, const Half& y) { return x.key != y.key ? x.key < y.key : x.corner < y.corner; });
    const auto same_uv = [&](uint32_t c, uint32_t d) {
        return corner_uvs[2 * c] == corner_uvs[2 * d] && corner_uvs[2 * c + 1] == corner_uvs[2 * d + 1];
    };
    const auto vertex = [&](uint32_t c) { return mesh.triangles[c]; };
    UnionFind sets(faces);
    for (std::size_t i = 0; i < half.size();) {
        std::size_t j = i;
        while (j < half.size() && half[j].key == half[i].key) ++j;
        for (std::size_t p = i; p < j; ++p)
            for (std::size_t q = p + 1; q < j; ++q) {
                const Half &x = half[p], &y = half[q];
                // y's corner at x's start vertex, and at its end.
                const uint32_t y_at_start = vertex(y.corner) == vertex(x.corner) ? y.corner : y.next;
                const uint32_t y_at_end = y_at_start == y.corner ? y.next : y.corner;
                if (!same_uv(x.corner, y_at_start) || !same_uv(x.next, y_at_end)) continue;
                sets.unite(x.corner / 3, y.corner / 3);
            }
        i = j;
    }
    std::vector<uint32_t> island(faces), number(faces, std::numeric_limits<uint32_t>::max());
    uint32_t count = 0;
    for (uint32_t t = 0; t < faces; ++t) {
        const uint32_t root = sets.find(t);
        if (number[root] == std::numeric_limits<uint32_t>::max()) number[root] = count++;
        island[t] = number[root];
    }
    return island;
}

}  // namespace cpc::bake
