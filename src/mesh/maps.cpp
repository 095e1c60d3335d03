// SPDX-License-Identifier: Apache-2.0
#include "mesh/maps.hpp"

#include <algorithm>
#include <cmath>

#include "util/error.hpp"

namespace cpc {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

const std::vector<double>& vertex_property(const MeshData& mesh, const std::string& name) {
    const auto it = mesh.vertex_properties.find(name);
    if (it == mesh.vertex_properties.end()) {
        std::string known;
        for (const auto& kv : mesh.vertex_properties) known += (known.empty() ? "" : ", ") + kv.first;
        fail(CPC_ERROR_INVALID_PARAMETER, "the mesh has no per-vertex property '" + name + "' (it has: " +
                                              (known.empty() ? std::string("none") : known) + ")");
    }
    return it->second;
}

namespace {

// One triangle's corners: the edge opposite each, the cotangent and the angle there.
struct Corners {
    double e[3][3];  // e[i]: the edge opposite corner i, from corner i+1 to i+2
    double cot[3], angle[3], len2[3];
    bool obtuse = false;
};

Corners corners_of(const MeshData& mesh, std::size_t t) {
    Corners g;
    const uint32_t* c = &mesh.triangles[3 * t];
    auto at = [&](uint32_t v, int k) { return mesh.positions[3 * std::size_t(v) + std::size_t(k)]; };
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) g.e[i][k] = at(c[(i + 2) % 3], k) - at(c[(i + 1) % 3], k);
    const double twice_area = 2.0 * mesh.triangle_areas[t];
    for (int i = 0; i < 3; ++i) {
        const double* a = g.e[(i + 1) % 3];
        const double* b = g.e[(i + 2) % 3];
        const double dot = -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
        g.cot[i] = dot / twice_area;
        g.angle[i] = std::atan2(twice_area, dot);
        g.len2[i] = g.e[i][0] * g.e[i][0] + g.e[i][1] * g.e[i][1] + g.e[i][2] * g.e[i][2];
        g.obtuse |= dot < 0;
    }
    return g;
}

// Mixed Voronoi areas (Meyer et al. 2003): a third of the area would bias
// vertices of unusual valence.
std::vector<double> mixed_areas(const MeshData& mesh) {
    std::vector<double> area(mesh.vertex_count(), 0.0);
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const uint32_t* c = &mesh.triangles[3 * t];
        const Corners g = corners_of(mesh, t);
        for (int i = 0; i < 3; ++i) {
            if (g.obtuse)
                area[c[i]] += mesh.triangle_areas[t] * (g.cot[i] < 0 ? 0.5 : 0.25);
            else  // the Voronoi part: the two edges at corner i, each with the cot of the angle it faces
                area[c[i]] += (g.len2[(i + 1) % 3] * g.cot[(i + 1) % 3] + g.len2[(i + 2) % 3] * g.cot[(i + 2) % 3]) / 8.0;
        }
    }
    return area;
}

}  // namespace

std::vector<double> mean_curvature(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const std::vector<double> area = mixed_areas(mesh);
    std::vector<double> laplacian(3 * n, 0.0), normal(3 * n, 0.0);
    auto at = [&](uint32_t v, int k) { return mesh.positions[3 * std::size_t(v) + std::size_t(k)]; };
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const uint32_t* c = &mesh.triangles[3 * t];
        const Corners g = corners_of(mesh, t);
        double face_normal[3];
        for (int k = 0; k < 3; ++k)
            face_normal[k] = g.e[2][(k + 1) % 3] * g.e[0][(k + 2) % 3] - g.e[2][(k + 2) % 3] * g.e[0][(k + 1) % 3];
        for (int i = 0; i < 3; ++i) {
            // The cot of the angle at corner i weighs the edge it faces.
            const uint32_t p = c[(i + 1) % 3], q = c[(i + 2) % 3];
            for (int k = 0; k < 3; ++k) {
                const double d = at(q, k) - at(p, k);
                laplacian[3 * std::size_t(p) + std::size_t(k)] += 0.5 * g.cot[i] * d;
                laplacian[3 * std::size_t(q) + std::size_t(k)] -= 0.5 * g.cot[i] * d;
            }
        }
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) normal[3 * std::size_t(c[i]) + std::size_t(k)] += face_normal[k];
    }
    // The Laplacian of the positions is -2 H n per unit area.
    std::vector<double> h(n, 0.0);
    for (std::size_t v = 0; v < n; ++v) {
        if (!(area[v] > 0)) continue;
        const double* l = &laplacian[3 * v];
        const double* nv = &normal[3 * v];
        const double nn = std::sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
        const double magnitude = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) / (2.0 * area[v]);
        const double along = nn > 0 ? (l[0] * nv[0] + l[1] * nv[1] + l[2] * nv[2]) / nn : 0.0;
        h[v] = along > 0 ? -magnitude : magnitude;
    }
    return h;
}

std::vector<double> gaussian_curvature(const MeshData& mesh) {
    const std::size_t n = mesh.vertex_count();
    const std::vector<double> area = mixed_areas(mesh);
    std::vector<double> angles(n, 0.0);
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        if (!(mesh.triangle_areas[t] > 0)) continue;
        const Corners g = corners_of(mesh, t);
        for (int i = 0; i < 3; ++i) angles[mesh.triangles[3 * t + std::size_t(i)]] += g.angle[i];
    }
    std::vector<double> K(n, 0.0);
    for (std::size_t v = 0; v < n; ++v) {
        // A closed fan has as many triangles as neighbours; anywhere else the
        // angle defect measures the boundary's bending, not the surface's.
        const uint32_t fan = mesh.corner_offsets[v + 1] - mesh.corner_offsets[v];
        const uint32_t ring = mesh.row_offsets[v + 1] - mesh.row_offsets[v];
        if (area[v] > 0 && fan == ring) K[v] = (2.0 * kPi - angles[v]) / area[v];
    }
    return K;
}

std::vector<double> make_map(const MeshData& mesh, const MapSpec& spec) {
    if (!std::isfinite(spec.low) || !std::isfinite(spec.high))
        fail(CPC_ERROR_INVALID_PARAMETER, "map low and high must be finite");
    const std::size_t n = mesh.vertex_count();
    std::vector<double> raw(n, 0.0);
    switch (spec.source) {
        case MapSource::Height:
            if (spec.axis < 0 || spec.axis > 2) fail(CPC_ERROR_INVALID_PARAMETER, "map axis must be 0 (x), 1 (y) or 2 (z)");
            for (std::size_t v = 0; v < n; ++v) raw[v] = mesh.positions[3 * v + std::size_t(spec.axis)];
            break;
        case MapSource::Distance:
            for (double x : spec.point)
                if (!std::isfinite(x)) fail(CPC_ERROR_INVALID_PARAMETER, "map point must be finite");
            for (std::size_t v = 0; v < n; ++v)
                raw[v] = std::hypot(mesh.positions[3 * v] - spec.point[0], mesh.positions[3 * v + 1] - spec.point[1],
                                    mesh.positions[3 * v + 2] - spec.point[2]);
            break;
        case MapSource::Property: {
            raw = vertex_property(mesh, spec.property);
            for (std::size_t v = 0; v < n; ++v)
                if (mesh.used[v] && !std::isfinite(raw[v]))
                    fail(CPC_ERROR_INVALID_PARAMETER, "property '" + spec.property + "' is not finite at vertex " +
                                                          std::to_string(v));
            break;
        }
        case MapSource::Curvature: raw = mean_curvature(mesh); break;
        default: fail(CPC_ERROR_INVALID_PARAMETER, "unknown map source");
    }
    // The distance map starts at the point itself, not at the nearest vertex.
    double lo = spec.source == MapSource::Distance ? 0.0 : INFINITY, hi = -INFINITY;
    for (std::size_t v = 0; v < n; ++v)
        if (mesh.used[v]) lo = std::min(lo, raw[v]), hi = std::max(hi, raw[v]);
    std::vector<double> map(n);
    for (std::size_t v = 0; v < n; ++v) {
        const double t = hi > lo ? std::clamp((raw[v] - lo) / (hi - lo), 0.0, 1.0) : 0.0;
        map[v] = spec.low + (spec.high - spec.low) * t;
    }
    return map;
}

}  // namespace cpc
