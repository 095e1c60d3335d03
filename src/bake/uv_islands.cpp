// SPDX-License-Identifier: Apache-2.0
#include "bake/uv_islands.hpp"

#include <algorithm>
#include <limits>

#include "util/union_find.hpp"

namespace cpc::bake {
namespace {

struct Half {
    uint64_t key;
    uint32_t corner, next;  // corners at the edge's two ends
};

class Joins {
public:
    Joins(const MeshData& mesh, const std::vector<double>& corner_uvs) : mesh_(mesh), uv_(corner_uvs) {}

    // Whether two triangles' halves of one mesh edge join them in uv: the same uvs at both ends,
    // and the triangles on the two sides of the edge.  Both on one side is a fold, one lying over
    // the other (a mirrored half meeting its original on the mirror line, a projection over a
    // silhouette): there the uvs part, whatever the winding.
    bool operator()(const Half& x, const Half& y) const {
        const uint32_t y_at_start = vertex(y.corner) == vertex(x.corner) ? y.corner : y.next;
        const uint32_t y_at_end = y_at_start == y.corner ? y.next : y.corner;
        if (!same_uv(x.corner, y_at_start) || !same_uv(x.next, y_at_end)) return false;
        const int sx = side(x.corner, x.next, third(x.corner, x.next));
        return sx == 0 || sx != side(x.corner, x.next, third(y.corner, y.next));
    }

private:
    uint32_t vertex(uint32_t c) const { return mesh_.triangles[c]; }
    bool same_uv(uint32_t c, uint32_t d) const { return uv_[2 * c] == uv_[2 * d] && uv_[2 * c + 1] == uv_[2 * d + 1]; }
    // The corner of c's triangle that is neither c nor d.
    static uint32_t third(uint32_t c, uint32_t d) { return 3 * (c / 3) + (3 - c % 3 - d % 3); }
    // Which side of the uv line from corner a to corner b corner c's uv lies on.
    int side(uint32_t a, uint32_t b, uint32_t c) const {
        const double s = (uv_[2 * b] - uv_[2 * a]) * (uv_[2 * c + 1] - uv_[2 * a + 1]) -
                         (uv_[2 * b + 1] - uv_[2 * a + 1]) * (uv_[2 * c] - uv_[2 * a]);
        return (s > 0) - (s < 0);
    }

    const MeshData& mesh_;
    const std::vector<double>& uv_;
};

}  // namespace

std::vector<uint32_t> uv_islands(const MeshData& mesh, const std::vector<double>& corner_uvs) {
    const std::size_t faces = mesh.triangles.size() / 3;
    std::vector<Half> half;
    half.reserve(3 * faces);
    for (uint32_t t = 0; t < faces; ++t)
        for (uint32_t k = 0; k < 3; ++k) {
            const uint32_t a = mesh.triangles[3 * t + k], b = mesh.triangles[3 * t + (k + 1) % 3];
            if (a != b) half.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), 3 * t + k, 3 * t + (k + 1) % 3});
        }
    std::sort(half.begin(), half.end(),
              [](const Half& x, const Half& y) { return x.key != y.key ? x.key < y.key : x.corner < y.corner; });
    const Joins joined(mesh, corner_uvs);
    UnionFind sets(faces);
    for (std::size_t i = 0; i < half.size();) {
        std::size_t j = i;
        while (j < half.size() && half[j].key == half[i].key) ++j;
        for (std::size_t p = i; p < j; ++p)
            for (std::size_t q = p + 1; q < j; ++q)
                if (joined(half[p], half[q])) sets.unite(half[p].corner / 3, half[q].corner / 3);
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
