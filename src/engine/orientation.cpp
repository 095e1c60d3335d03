// SPDX-License-Identifier: Apache-2.0
// Oriented patterns.  Per multiplier: a bounded front out to the long
// semi-axis, then tangent coordinates of the vertices it reached by a discrete
// exponential map (each vertex steps from its processed neighbours along its
// edges, the steps expressed in the centre's frame after the minimal rotation
// of each neighbour's tangent plane onto the centre's), then the pattern of
// the ellipse's radius.  Sums are fixed point, as in the reference engine, so
// the texture is the same for any thread count.
#include "engine/orientation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "engine/multipliers.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/differential.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"
#include "util/vec3.hpp"

namespace cpc {
namespace {

// a minus its component along unit n, normalised; false where (relative to
// a) almost nothing is left, so the direction would be noise.
bool tangent_direction(Vec3 a, Vec3 n, Vec3& out) {
    const Vec3 t = a - dot(a, n) * n;
    const double len = norm(t), scale = norm(a);
    if (!(len > 1e-6 * scale) || !(len > 0)) return false;
    out = (1.0 / len) * t;
    return true;
}

// The vertex's first edge that says something on its tangent plane, else any tangent.
Vec3 fallback_tangent(const MeshData& mesh, uint32_t v, Vec3 n) {
    const Vec3 p = load(mesh.positions, v);
    Vec3 t;
    for (uint32_t e = mesh.row_offsets[v]; e < mesh.row_offsets[v + 1]; ++e)
        if (tangent_direction(load(mesh.positions, mesh.neighbours[e]) - p, n, t)) return t;
    return any_perpendicular(n);
}

// The minimal rotation taking unit `from` onto unit `to`, applied to x
// (identity when they are opposite, where no rotation is minimal).
Vec3 rotate_between(Vec3 from, Vec3 to, Vec3 x) {
    const double c = dot(from, to);
    if (!(c > -1.0 + 1e-9)) return x;
    const Vec3 k = cross(from, to);
    return c * x + cross(k, x) + (dot(k, x) / (1.0 + c)) * k;
}

void check_anisotropy(double anisotropy) {
    if (!std::isfinite(anisotropy) || !(anisotropy >= 1.0))
        fail(CPC_ERROR_INVALID_PARAMETER,
             "anisotropy must be finite and at least 1, got " + std::to_string(anisotropy));
}

void check_orientation(const MeshData& mesh, const Orientation& orientation) {
    check_anisotropy(orientation.anisotropy);
    const std::size_t values = 3 * mesh.vertex_count();
    if (orientation.directions.size() != values || orientation.normals.size() != values)
        fail(CPC_ERROR_INVALID_PARAMETER, "the orientation does not have 3 values per vertex of the mesh");
}

}  // namespace

std::shared_ptr<const Orientation> make_orientation(const MeshData& mesh, const std::vector<double>& vectors,
                                                    const std::array<double, 3>& axis, double anisotropy) {
    check_anisotropy(anisotropy);
    const std::size_t n = mesh.vertex_count();
    if (!vectors.empty() && vectors.size() != 3 * n)
        fail(CPC_ERROR_INVALID_PARAMETER, "orientation has " + std::to_string(vectors.size()) +
                                              " values, expected 3 per vertex (" + std::to_string(3 * n) + ")");
    const Vec3 global{axis[0], axis[1], axis[2]};
    if (vectors.empty() && !finite(global)) fail(CPC_ERROR_INVALID_PARAMETER, "orientation_axis is not finite");
    if (vectors.empty() && anisotropy > 1.0 && !(dot(global, global) > 0))
        fail(CPC_ERROR_INVALID_PARAMETER, "orientation_axis is (0, 0, 0): oriented patterns need a direction");

    auto out = std::make_shared<Orientation>();
    out->anisotropy = anisotropy;
    out->normals = vertex_normals(mesh);
    out->directions.resize(3 * n);
    for (uint32_t v = 0; v < n; ++v) {
        const Vec3 a = vectors.empty() ? global : load(vectors, v);
        if (!finite(a))
            fail(CPC_ERROR_INVALID_PARAMETER, "orientation vector of vertex " + std::to_string(v) + " is not finite");
        const Vec3 normal = load(out->normals, v);
        Vec3 d;
        if (!(dot(normal, normal) > 0)) {  // in no triangle: never a centre nor reached, any unit vector
            const double len = norm(a);
            d = len > 0 ? (1.0 / len) * a : Vec3{1, 0, 0};
        } else if (!tangent_direction(a, normal, d)) {
            d = fallback_tangent(mesh, v, normal);
        }
        store(out->directions, v, d);
    }
    return out;
}

struct OrientedFootprint::State {
    State(const MeshData& m, const Cascade& c, const Orientation& o)
        : mesh(m), orientation(o), pattern(c.pattern), front(m, MetricKind(c.metric)),
          stamp(m.vertex_count(), 0), slot(m.vertex_count(), 0) {
        check_orientation(m, o);
        sqrt_anisotropy = std::sqrt(o.anisotropy);
    }

    // The centre's frame: normal and direction interpolated from the seeds.
    void centre_frame(const kc::cpc_seeds& seeds);
    // Tangent coordinates of the vertices at front distance < radius into `points`.
    void exponential_map(const kc::cpc_seeds& seeds, float radius);
    // The step from processed neighbour w (at slot s) to v, in the centre's frame.
    void step(uint32_t s, Vec3 edge, double& a, double& b) const;

    const MeshData& mesh;
    const Orientation& orientation;
    PatternKind pattern;
    double sqrt_anisotropy = 1;
    BoundedFront front;
    Vec3 centre, normal, e1, e2;
    std::vector<TangentPoint> points;
    // Per processed vertex (by slot): the centre's axes rotated into its tangent plane.
    std::vector<Vec3> axis1, axis2;
    std::vector<uint32_t> stamp;  // stamp[v] == current: v processed, at slot[v]
    std::vector<uint32_t> slot;
    uint32_t current = 0;
};

void OrientedFootprint::State::centre_frame(const kc::cpc_seeds& seeds) {
    centre = load(seeds.centre);
    double weight[3] = {1, 0, 0};
    if (seeds.count == 3) {  // barycentric coordinates of the centre in its triangle
        const Vec3 p0 = load(mesh.positions, seeds.vertex[0]);
        const Vec3 a = load(mesh.positions, seeds.vertex[1]) - p0, b = load(mesh.positions, seeds.vertex[2]) - p0;
        const Vec3 q = centre - p0;
        const double d00 = dot(a, a), d01 = dot(a, b), d11 = dot(b, b), d20 = dot(q, a), d21 = dot(q, b);
        const double det = d00 * d11 - d01 * d01;
        if (det > 0) {
            weight[1] = std::max(0.0, (d11 * d20 - d01 * d21) / det);
            weight[2] = std::max(0.0, (d00 * d21 - d01 * d20) / det);
            weight[0] = std::max(0.0, 1.0 - weight[1] - weight[2]);
        }
    }
    // Directions are axes of an ellipse, their sign free: align them with the heaviest seed's.
    int heaviest = 0;
    for (uint32_t i = 1; i < seeds.count; ++i)
        if (weight[i] > weight[heaviest]) heaviest = int(i);
    const Vec3 reference = load(orientation.directions, seeds.vertex[heaviest]);
    Vec3 n, d;
    for (uint32_t i = 0; i < seeds.count; ++i) {
        const Vec3 di = load(orientation.directions, seeds.vertex[i]);
        n = n + weight[i] * load(orientation.normals, seeds.vertex[i]);
        d = d + (dot(di, reference) < 0 ? -weight[i] : weight[i]) * di;
    }
    const double len = norm(n);
    normal = len > 0 ? (1.0 / len) * n : any_perpendicular(reference);
    if (!tangent_direction(d, normal, e1) && !tangent_direction(reference, normal, e1)) e1 = any_perpendicular(normal);
    e2 = cross(normal, e1);
}

void OrientedFootprint::State::step(uint32_t s, Vec3 edge, double& a, double& b) const {
    const double along = dot(edge, axis1[s]), across = dot(edge, axis2[s]);
    // The projection on w's tangent plane keeps the edge's length, so
    // coordinates measure along the surface.
    const double projected = std::sqrt(along * along + across * across);
    const double scale = projected > 0 ? norm(edge) / projected : 0.0;
    a = scale * along;
    b = scale * across;
}

void OrientedFootprint::State::exponential_map(const kc::cpc_seeds& seeds, float radius) {
    centre_frame(seeds);
    points.clear();
    front.run(seeds, radius, [&](uint32_t v, float d) { points.push_back({v, d, 0.0, 0.0}); });
    // Order by distance, ties by vertex: the map then depends on nothing but the front's distances.
    std::sort(points.begin(), points.end(), [](const TangentPoint& x, const TangentPoint& y) {
        return x.distance < y.distance || (x.distance == y.distance && x.vertex < y.vertex);
    });
    if (++current == 0) {  // wrapped: forget every old stamp
        std::fill(stamp.begin(), stamp.end(), 0u);
        current = 1;
    }
    axis1.resize(points.size());
    axis2.resize(points.size());
    for (uint32_t s = 0; s < points.size(); ++s) {
        TangentPoint& pt = points[s];
        const uint32_t v = pt.vertex;
        const Vec3 p = load(mesh.positions, v);
        bool seed = false;
        for (uint32_t i = 0; i < seeds.count; ++i) seed = seed || seeds.vertex[i] == v;
        double a = 0, b = 0, total = 0;
        if (!seed) {  // steps from the processed neighbours, weighted by 1 / |edge|
            for (uint32_t e = mesh.row_offsets[v]; e < mesh.row_offsets[v + 1]; ++e) {
                const uint32_t w = mesh.neighbours[e];
                if (stamp[w] != current || !(mesh.edge_lengths[e] > 0)) continue;
                const uint32_t ws = slot[w];
                double da, db;
                step(ws, p - load(mesh.positions, w), da, db);
                const double weight = 1.0 / mesh.edge_lengths[e];
                a += weight * (points[ws].along + da);
                b += weight * (points[ws].across + db);
                total += weight;
            }
        }
        if (total > 0) {
            pt.along = a / total;
            pt.across = b / total;
        } else {  // a seed, or nothing processed beside it: straight onto the centre's plane
            const Vec3 q = p - centre;
            pt.along = dot(q, e1);
            pt.across = dot(q, e2);
        }
        // The centre's axes carried into v's tangent plane, for the steps out of v.
        const Vec3 nv = load(orientation.normals, v);
        axis1[s] = dot(nv, nv) > 0 ? rotate_between(normal, nv, e1) : e1;
        axis2[s] = dot(nv, nv) > 0 ? rotate_between(normal, nv, e2) : e2;
        stamp[v] = current;
        slot[v] = s;
    }
}

OrientedFootprint::OrientedFootprint(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation)
    : state_(std::make_unique<State>(mesh, cascade, orientation)) {}

OrientedFootprint::~OrientedFootprint() = default;

const std::vector<TangentPoint>& OrientedFootprint::map(const kc::cpc_seeds& seeds, float radius) {
    state_->exponential_map(seeds, radius);
    return state_->points;
}

std::size_t OrientedFootprint::add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums) {
    State& s = *state_;
    if (s.orientation.anisotropy == 1.0) {  // a disk: the round texture's own sum, bit for bit
        return s.front.run(seeds, m.radius, [&](uint32_t v, float d) {
            const float f = pattern_value(s.pattern, d * m.inv_radius);
            sums[v].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
        });
    }
    s.exponential_map(seeds, float(double(m.radius) * s.sqrt_anisotropy));
    const double a = s.orientation.anisotropy;
    std::size_t reached = 0;
    for (const TangentPoint& pt : s.points) {
        const double rho = std::sqrt(pt.along * pt.along / a + pt.across * pt.across * a) * double(m.inv_radius);
        if (!(rho < 1.0)) continue;
        const float f = pattern_value(s.pattern, float(rho));
        sums[pt.vertex].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
        ++reached;
    }
    return reached;
}

FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                              int threads, const ProgressFn& progress, const WorkShare& share) {
    check_orientation(mesh, orientation);  // before any thread starts
    // The ellipse keeps the disk's area, so K is the round texture's.
    return accumulate_multipliers(mesh, cascade, threads, progress, share, "oriented",
                                  [&]() { return std::make_shared<OrientedFootprint>(mesh, cascade, orientation); });
}

}  // namespace cpc
