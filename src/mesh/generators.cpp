// SPDX-License-Identifier: Apache-2.0
// Generators of the built-in meshes.  Parameter checks live here so every
// caller (API, tests) gets the same messages.
#include "mesh/generators.hpp"

#include <cmath>
#include <map>
#include <unordered_map>
#include <string>

#include "util/error.hpp"
#include "util/philox.hpp"

namespace cpc {
namespace {

void require(bool ok, const std::string& message) {
    if (!ok) fail(CPC_ERROR_INVALID_PARAMETER, message);
}

}  // namespace

MeshData make_icosphere(double radius, uint32_t subdivisions) {
    require(std::isfinite(radius) && radius > 0, "icosphere radius must be finite and > 0");
    require(subdivisions <= 10, "icosphere subdivisions must be at most 10");
    const double g = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<double> p = {-1, g, 0, 1, g, 0, -1, -g, 0, 1, -g, 0, 0, -1, g, 0, 1, g,
                             0, -1, -g, 0, 1, -g, g, 0, -1, g, 0, 1, -g, 0, -1, -g, 0, 1};
    std::vector<uint32_t> t = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,
                               11, 10, 2, 10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8,
                               3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
    auto normalise = [&](std::size_t v) {
        const double n = std::sqrt(p[3 * v] * p[3 * v] + p[3 * v + 1] * p[3 * v + 1] + p[3 * v + 2] * p[3 * v + 2]);
        for (int k = 0; k < 3; ++k) p[3 * v + k] *= radius / n;
    };
    for (std::size_t v = 0; v < 12; ++v) normalise(v);
    for (uint32_t s = 0; s < subdivisions; ++s) {
        std::unordered_map<uint64_t, uint32_t> midpoint;
        midpoint.reserve(t.size() / 2 + 16);  // one midpoint per edge: 3/2 per triangle
        auto mid = [&](uint32_t a, uint32_t b) {
            const uint64_t key = a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a);
            auto it = midpoint.find(key);
            if (it != midpoint.end()) return it->second;
            const uint32_t v = uint32_t(p.size() / 3);
            for (int k = 0; k < 3; ++k) p.push_back(0.5 * (p[3 * a + k] + p[3 * b + k]));
            normalise(v);
            midpoint.emplace(key, v);
            return v;
        };
        std::vector<uint32_t> next;
        next.reserve(4 * t.size());
        for (std::size_t i = 0; i < t.size(); i += 3) {
            const uint32_t a = t[i], b = t[i + 1], c = t[i + 2];
            const uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
            for (uint32_t x : {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca}) next.push_back(x);
        }
        t.swap(next);
    }
    return build_mesh_data(std::move(p), std::move(t), {});
}

MeshData make_torus(double major_radius, double minor_radius, uint32_t segments_u, uint32_t segments_v) {
    require(std::isfinite(major_radius) && std::isfinite(minor_radius) && minor_radius > 0 &&
                major_radius > minor_radius,
            "torus radii must be finite with 0 < minor < major");
    require(segments_u >= 3 && segments_v >= 3, "torus segments must be at least 3 each way");
    require(uint64_t(segments_u) * segments_v <= (1u << 26), "torus has too many segments");
    const double two_pi = 2.0 * std::acos(-1.0);
    std::vector<double> p;
    std::vector<uint32_t> t;
    for (uint32_t i = 0; i < segments_u; ++i) {
        const double u = two_pi * i / segments_u;
        for (uint32_t j = 0; j < segments_v; ++j) {
            const double v = two_pi * j / segments_v;
            const double rho = major_radius + minor_radius * std::cos(v);
            p.insert(p.end(), {rho * std::cos(u), rho * std::sin(u), minor_radius * std::sin(v)});
        }
    }
    auto id = [&](uint32_t i, uint32_t j) { return (i % segments_u) * segments_v + (j % segments_v); };
    for (uint32_t i = 0; i < segments_u; ++i)
        for (uint32_t j = 0; j < segments_v; ++j) {
            const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
            t.insert(t.end(), {a, b, c, a, c, d});
        }
    return build_mesh_data(std::move(p), std::move(t), {});
}

MeshData make_grid(double width, double height, uint32_t nx, uint32_t ny, double jitter,
                   bool random_diagonals, uint64_t seed) {
    require(std::isfinite(width) && std::isfinite(height) && width > 0 && height > 0,
            "grid width and height must be finite and > 0");
    require(nx >= 1 && ny >= 1, "grid needs at least one cell each way");
    require(uint64_t(nx + 1) * (ny + 1) <= (1u << 27), "grid has too many vertices");
    require(jitter >= 0 && jitter <= 0.45, "grid jitter must be in [0, 0.45]");
    const double hx = width / nx, hy = height / ny;
    std::vector<double> p;
    std::vector<double> uv;
    p.reserve(3 * std::size_t(nx + 1) * (ny + 1));
    for (uint32_t j = 0; j <= ny; ++j)
        for (uint32_t i = 0; i <= nx; ++i) {
            double x = i * hx, y = j * hy;
            if (jitter > 0 && i > 0 && i < nx && j > 0 && j < ny) {
                PhiloxStream rng(seed, i, j, 0x6a177e5u);
                x += (2.0 * rng.uniform() - 1.0) * jitter * hx;
                y += (2.0 * rng.uniform() - 1.0) * jitter * hy;
            }
            p.insert(p.end(), {x, y, 0.0});
            uv.insert(uv.end(), {x / width, y / height});
        }
    std::vector<uint32_t> t;
    t.reserve(6 * std::size_t(nx) * ny);
    for (uint32_t j = 0; j < ny; ++j)
        for (uint32_t i = 0; i < nx; ++i) {
            const uint32_t a = j * (nx + 1) + i, b = a + 1, d = a + nx + 1, c = d + 1;
            bool flip = false;
            if (random_diagonals) {
                PhiloxStream rng(seed, i, j, 0xd1a90u);
                flip = rng.uniform() < 0.5;
            }
            if (flip)
                t.insert(t.end(), {a, b, d, b, c, d});
            else
                t.insert(t.end(), {a, b, c, a, c, d});
        }
    return build_mesh_data(std::move(p), std::move(t), std::move(uv));
}

}  // namespace cpc
