// SPDX-License-Identifier: Apache-2.0
#include "mesh/blocks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "util/error.hpp"

namespace cpc {
namespace {

// Splits ids[begin, end) into `count` blocks numbered from `first`: cut across the longest
// side of their bounding box where the area on each side matches the blocks it gets.
void bisect(const MeshData& mesh, std::vector<uint32_t>& ids, std::size_t begin, std::size_t end, uint32_t first,
            uint32_t count, std::vector<uint32_t>& owner) {
    if (count == 1 || end - begin <= 1) {
        for (std::size_t i = begin; i < end; ++i) owner[ids[i]] = first;
        return;
    }
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<double>::infinity(), hi[k] = -lo[k];
    for (std::size_t i = begin; i < end; ++i)
        for (int k = 0; k < 3; ++k) {
            const double x = mesh.positions[3 * std::size_t(ids[i]) + k];
            lo[k] = std::min(lo[k], x);
            hi[k] = std::max(hi[k], x);
        }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    std::sort(ids.begin() + std::ptrdiff_t(begin), ids.begin() + std::ptrdiff_t(end), [&](uint32_t a, uint32_t b) {
        const double xa = mesh.positions[3 * std::size_t(a) + axis], xb = mesh.positions[3 * std::size_t(b) + axis];
        return xa < xb || (xa == xb && a < b);
    });
    const uint32_t left = count / 2;
    double total = 0;
    for (std::size_t i = begin; i < end; ++i) total += mesh.vertex_areas[ids[i]];
    const double target = total * double(left) / double(count);
    std::size_t cut = begin;
    double sum = 0;
    while (cut < end && sum < target) sum += mesh.vertex_areas[ids[cut++]];
    // Every block gets at least one vertex where there are enough.
    cut = std::clamp(cut, begin + std::min<std::size_t>(left, end - begin - 1), end - std::min<std::size_t>(count - left, end - begin - 1));
    bisect(mesh, ids, begin, cut, first, left, owner);
    bisect(mesh, ids, cut, end, first + left, count - left, owner);
}

}  // namespace

std::vector<uint32_t> assign_blocks(const MeshData& mesh, uint32_t count) {
    if (count == 0) fail(CPC_ERROR_INVALID_PARAMETER, "a mesh is cut into at least one block");
    const std::size_t n = mesh.vertex_count();
    std::vector<uint32_t> ids(n), owner(n, 0);
    std::iota(ids.begin(), ids.end(), 0u);
    bisect(mesh, ids, 0, n, 0, count, owner);
    return owner;
}

MeshData extract_block(const MeshData& mesh, const std::vector<uint32_t>& owner, uint32_t count, uint32_t index,
                       double halo) {
    if (mesh.block) fail(CPC_ERROR_INVALID_PARAMETER, "a block cannot be cut into blocks again");
    if (index >= count)
        fail(CPC_ERROR_INVALID_PARAMETER,
             "block index " + std::to_string(index) + " is not below the block count " + std::to_string(count));
    if (!std::isfinite(halo) || halo < 0) fail(CPC_ERROR_INVALID_PARAMETER, "the halo must be finite and >= 0");
    const std::size_t n = mesh.vertex_count(), t = mesh.triangles.size() / 3;
    // The owned region: the owned vertices and the corners of the owned triangles, whose
    // centres lie between them.
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<double>::infinity(), hi[k] = -lo[k];
    const auto grow = [&](uint32_t v) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], mesh.positions[3 * std::size_t(v) + k]);
            hi[k] = std::max(hi[k], mesh.positions[3 * std::size_t(v) + k]);
        }
    };
    for (std::size_t v = 0; v < n; ++v)
        if (owner[v] == index) grow(uint32_t(v));
    for (std::size_t i = 0; i < t; ++i)
        if (owner[mesh.triangles[3 * i]] == index)
            for (int c = 0; c < 3; ++c) grow(mesh.triangles[3 * i + c]);
    // Kept: every vertex inside the region grown by the halo (a front of reach at most the
    // halo never leaves it: surface distances are at least straight ones), and the corners
    // of every triangle touching one, so each kept inner vertex has its whole one-ring.
    std::vector<uint8_t> inside(n, 0), kept(n, 0);
    for (std::size_t v = 0; v < n; ++v) {
        bool in = owner[v] == index;
        if (!in) {
            in = true;
            for (int k = 0; k < 3; ++k) {
                const double x = mesh.positions[3 * v + k];
                in &= x >= lo[k] - halo && x <= hi[k] + halo;
            }
        }
        inside[v] = kept[v] = in;
    }
    std::vector<uint32_t> triangles_kept;
    for (std::size_t i = 0; i < t; ++i) {
        const uint32_t* c = &mesh.triangles[3 * i];
        if (inside[c[0]] || inside[c[1]] || inside[c[2]]) {
            triangles_kept.push_back(uint32_t(i));
            for (int k = 0; k < 3; ++k) kept[c[k]] = 1;
        }
    }
    auto origin = std::make_shared<BlockOrigin>();
    origin->index = index;
    origin->count = count;
    origin->halo = halo;
    origin->whole = mesh.report;
    std::vector<uint32_t> local(n, UINT32_MAX);
    for (std::size_t v = 0; v < n; ++v)
        if (kept[v]) {
            local[v] = uint32_t(origin->global_vertex.size());
            origin->global_vertex.push_back(uint32_t(v));
            origin->owner.push_back(owner[v]);
            origin->frontier.push_back(inside[v] ? 0 : 1);
        }
    const std::size_t m = origin->global_vertex.size();
    std::vector<double> positions(3 * m), uvs(mesh.uvs.empty() ? 0 : 2 * m);
    for (std::size_t i = 0; i < m; ++i) {
        const std::size_t g = origin->global_vertex[i];
        for (int k = 0; k < 3; ++k) positions[3 * i + k] = mesh.positions[3 * g + k];
        if (!uvs.empty()) uvs[2 * i] = mesh.uvs[2 * g], uvs[2 * i + 1] = mesh.uvs[2 * g + 1];
    }
    std::vector<uint32_t> triangles(3 * triangles_kept.size());
    std::vector<double> corner_uvs(mesh.corner_uvs.empty() ? 0 : 6 * triangles_kept.size());
    for (std::size_t j = 0; j < triangles_kept.size(); ++j) {
        const std::size_t g = triangles_kept[j];
        for (int k = 0; k < 3; ++k) triangles[3 * j + k] = local[mesh.triangles[3 * g + k]];
        for (int k = 0; k < 6 && !corner_uvs.empty(); ++k) corner_uvs[6 * j + k] = mesh.corner_uvs[6 * g + k];
        origin->owned_triangle.push_back(owner[mesh.triangles[3 * g]] == index ? 1 : 0);
    }
    origin->global_triangle = std::move(triangles_kept);
    MeshData block = build_mesh_data(std::move(positions), std::move(triangles), std::move(uvs), std::move(corner_uvs));
    for (const auto& [name, values] : mesh.vertex_properties) {
        std::vector<double>& mine = block.vertex_properties[name];
        mine.resize(m);
        for (std::size_t i = 0; i < m; ++i) mine[i] = values[origin->global_vertex[i]];
    }
    block.block = std::move(origin);
    return block;
}

}  // namespace cpc
