// SPDX-License-Identifier: Apache-2.0
#include "mesh/corner_angles.hpp"

#include <cmath>

namespace cpc {
namespace {

double corner_angle(const std::vector<double>& p, uint32_t u, uint32_t a, uint32_t b) {
    double A[3], B[3];
    for (int k = 0; k < 3; ++k) A[k] = p[3 * size_t(a) + k] - p[3 * size_t(u) + k], B[k] = p[3 * size_t(b) + k] - p[3 * size_t(u) + k];
    const double cx = A[1] * B[2] - A[2] * B[1], cy = A[2] * B[0] - A[0] * B[2], cz = A[0] * B[1] - A[1] * B[0];
    return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), A[0] * B[0] + A[1] * B[1] + A[2] * B[2]);
}

// Lays u's corners out in one fan: the fan angles of each corner's two edges into
// out[4c], out[4c + 1], and returns the fan's signed angle (0: not one fan).
float lay_out_fan(const std::vector<double>& p, uint32_t u, uint32_t begin, uint32_t end, const uint32_t* pairs,
                  float* out) {
    const uint32_t count = end - begin;
    if (count == 0) return 0.0f;
    // Fans hold a few corners: linear searches beat hashing.
    auto with_first = [&](uint32_t v) {
        for (uint32_t c = begin; c < end; ++c)
            if (pairs[2 * c] == v) return c;
        return end;
    };
    uint32_t start = begin, starts = 0;
    for (uint32_t c = begin; c < end; ++c) {
        uint32_t firsts = 0, seconds = 0, ends_here = 0;
        for (uint32_t d = begin; d < end; ++d) {
            firsts += pairs[2 * d] == pairs[2 * c];
            seconds += pairs[2 * d + 1] == pairs[2 * c + 1];
            ends_here += pairs[2 * d + 1] == pairs[2 * c];
        }
        if (firsts > 1 || seconds > 1) return 0.0f;  // an edge in two triangles the same way
        // An open fan starts at the corner whose first edge no corner ends with; a closed one anywhere.
        if (!ends_here) start = c, ++starts;
    }
    if (starts > 1) return 0.0f;
    double angle = 0.0;
    uint32_t c = start, laid = 0;
    for (;;) {
        out[4 * size_t(c)] = float(angle);
        angle += corner_angle(p, u, pairs[2 * c], pairs[2 * c + 1]);
        out[4 * size_t(c) + 1] = float(angle);
        ++laid;
        const uint32_t next = with_first(pairs[2 * c + 1]);
        if (next == end || next == start) break;
        c = next;
        if (laid > count) return 0.0f;
    }
    if (laid != count) return 0.0f;  // more than one fan: a non-manifold vertex
    return starts ? -float(angle) : float(angle);
}

// The corner of v whose other corners are (first, second), or UINT32_MAX.
uint32_t find_corner(const std::vector<uint32_t>& offsets, const std::vector<uint32_t>& pairs, uint32_t v,
                     uint32_t first, uint32_t second) {
    for (uint32_t c = offsets[v]; c < offsets[v + 1]; ++c)
        if (pairs[2 * size_t(c)] == first && pairs[2 * size_t(c) + 1] == second) return c;
    return UINT32_MAX;
}

}  // namespace

std::vector<float> corner_angles(const std::vector<double>& positions, const std::vector<uint32_t>& corner_offsets,
                                 const std::vector<uint32_t>& corner_pairs) {
    const size_t n = corner_offsets.empty() ? 0 : corner_offsets.size() - 1;
    const size_t corners = n ? corner_offsets[n] : 0;
    std::vector<float> out(4 * corners + n, 0.0f);
    for (size_t u = 0; u < n; ++u)
        out[4 * corners + u] = lay_out_fan(positions, uint32_t(u), corner_offsets[u], corner_offsets[u + 1],
                                           corner_pairs.data(), out.data());
    // The same triangle seen from its other corners: (u, a, b) is (b, u, a) at b and (a, b, u) at a.
    for (size_t u = 0; u < n; ++u)
        for (uint32_t c = corner_offsets[u]; c < corner_offsets[u + 1]; ++c) {
            const uint32_t a = corner_pairs[2 * size_t(c)], b = corner_pairs[2 * size_t(c) + 1];
            const uint32_t at_b = find_corner(corner_offsets, corner_pairs, b, uint32_t(u), a);
            const uint32_t at_a = find_corner(corner_offsets, corner_pairs, a, b, uint32_t(u));
            out[4 * size_t(c) + 2] = at_b == UINT32_MAX ? 0.0f : out[4 * size_t(at_b)];
            out[4 * size_t(c) + 3] = at_a == UINT32_MAX ? 0.0f : out[4 * size_t(at_a) + 1];
        }
    return out;
}

}  // namespace cpc
