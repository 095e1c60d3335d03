// SPDX-License-Identifier: Apache-2.0
#include "mesh/maps.hpp"

#include <algorithm>
#include <cmath>

#include "mesh/differential.hpp"
#include "util/error.hpp"

namespace cpc {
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
