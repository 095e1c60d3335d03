// SPDX-License-Identifier: Apache-2.0
// Oriented patterns.  The host's part: the direction field, projected on the
// tangent planes, and per multiplier a bounded front out to the long
// semi-axis.  The exponential map and the ellipse's radius are
// kernels/orientation.cl, the code the device engine runs.  Sums are fixed
// point, as in the reference engine, so the texture is the same for any
// thread count.
#include "engine/orientation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "engine/multipliers.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/differential.hpp"
#include "util/error.hpp"
#include "util/orientation_code.hpp"
#include "util/parallel.hpp"
#include "util/vec3.hpp"

namespace cpc {
namespace {

kc::cpc_v3 v3(Vec3 a) { return {a.x, a.y, a.z}; }

// The kernel's tangent direction (a minus its component along unit n, normalised; false where
// almost nothing is left), on Vec3.
bool tangent_direction(Vec3 a, Vec3 n, Vec3& out) {
    kc::cpc_v3 t;
    if (!kc::cpc_tangent_direction(v3(a), v3(n), &t)) return false;
    out = Vec3{t.x, t.y, t.z};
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
        : mesh(m), orientation(o), pattern(c.pattern), front(m, MetricKind(c.metric)), dist(m.vertex_count(), 0.0f),
          slot(m.vertex_count(), 0), done(m.vertex_count(), 0) {
        check_orientation(m, o);
        sqrt_anisotropy = std::sqrt(o.anisotropy);
        map_mesh = {m.positions.data(), m.row_offsets.data(), m.neighbours.data(), m.edge_lengths.data(), 1u,
                    o.directions.data(), o.normals.data()};
    }

    // The front out to `radius`, its ball sorted, and tangent coordinates for each (slot i for ball[i]).
    void exponential_map(const kc::cpc_seeds& seeds, float radius);

    const MeshData& mesh;
    const Orientation& orientation;
    PatternKind pattern;
    double sqrt_anisotropy = 1;
    BoundedFront front;
    kc::cpc_map_mesh map_mesh{};
    kc::cpc_map_state map_state{};
    std::vector<uint32_t> ball;
    std::vector<float> dist;            // the front's distance, per vertex of the ball
    std::vector<double> coords, axes;   // per slot: along and across; the centre's axes carried there
    std::vector<uint32_t> slot, done;   // per vertex: its slot, and done[v] == current once processed
    uint32_t current = 0;
    std::vector<TangentPoint> points;   // map()'s answer
};

void OrientedFootprint::State::exponential_map(const kc::cpc_seeds& seeds, float radius) {
    ball.clear();
    front.run(seeds, radius, [&](uint32_t v, float d) {
        ball.push_back(v);
        dist[v] = d;
    });
    const auto size = kc::uint(ball.size());
    kc::cpc_map_sort(ball.data(), size, dist.data(), 1u, nullptr);
    if (++current == 0) {  // wrapped: forget every old mark
        std::fill(done.begin(), done.end(), 0u);
        current = 1;
    }
    if (coords.size() < 2 * std::size_t(size)) {
        coords.resize(2 * std::size_t(size));
        axes.resize(6 * std::size_t(size));
    }
    map_state = {coords.data(), axes.data(), slot.data(), done.data()};
    kc::cpc_exponential_map(&seeds, ball.data(), size, current, &map_mesh, &map_state);
}

OrientedFootprint::OrientedFootprint(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation)
    : state_(std::make_unique<State>(mesh, cascade, orientation)) {}

OrientedFootprint::~OrientedFootprint() = default;

const std::vector<TangentPoint>& OrientedFootprint::map(const kc::cpc_seeds& seeds, float radius) {
    State& s = *state_;
    s.exponential_map(seeds, radius);
    s.points.resize(s.ball.size());
    for (std::size_t i = 0; i < s.ball.size(); ++i)
        s.points[i] = {s.ball[i], s.dist[s.ball[i]], s.coords[2 * i], s.coords[2 * i + 1]};
    return s.points;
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
    std::size_t reached = 0;
    for (kc::uint i = 0; i < s.ball.size(); ++i) {
        const double rho = kc::cpc_ellipse_rho(&s.map_state, i, s.orientation.anisotropy, m.inv_radius);
        if (!(rho < 1.0)) continue;
        const float f = pattern_value(s.pattern, float(rho));
        sums[s.ball[i]].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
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
