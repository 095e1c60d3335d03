// SPDX-License-Identifier: Apache-2.0
// Oriented patterns (the seed's "take a vector field on the surface into
// account"): each multiplier's pattern becomes an ellipse of the disk's area,
// its long axis along a tangent direction field at its centre, measured in
// the surface through local tangent coordinates carried along the front (a
// discrete exponential map, Schmidt, Grimm and Wyvill 2006).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "engine/engine.hpp"
#include "mesh/mesh_data.hpp"

namespace cpc {

struct Orientation {
    std::vector<double> directions;  // unit tangent direction at each vertex, 3 per vertex
    std::vector<double> normals;     // unit area-weighted normal at each vertex (0 where none), 3 per vertex
    double anisotropy = 1;           // long axis over short axis, >= 1; axes r sqrt(a) and r / sqrt(a)
};

// From per-vertex vectors (3 per vertex) or, when `vectors` is empty, a
// global axis, each projected on the vertex's tangent plane and normalised;
// where that leaves nothing (the vector along the normal), a tangent
// direction is taken from the vertex's first edge.  Throws INVALID_PARAMETER
// (anisotropy below 1 or not finite, a non-finite vector, wrong sizes).
std::shared_ptr<const Orientation> make_orientation(const MeshData& mesh, const std::vector<double>& vectors,
                                                    const std::array<double, 3>& axis, double anisotropy);

// The texture with oriented patterns, on the CPU with `threads` threads
// (0: all); the same multipliers as the round texture, and the same for any
// thread count.  Anisotropy 1 gives the round texture bit for bit.  Throws
// CANCELLED when progress asks.
FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                              int threads, const ProgressFn& progress,
                              const WorkShare& share = WorkShare());

// A vertex the front of a multiplier reached, with its tangent coordinates
// about the centre: along the direction there (e1) and across it (e2 = n x e1).
struct TangentPoint {
    uint32_t vertex;
    float distance;  // the front's distance
    double along, across;
};

// One multiplier's oriented pattern at a time: its own front and scratch, so
// one per thread.  Keeps references to the mesh and the orientation.
class OrientedFootprint {
public:
    OrientedFootprint(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation);
    ~OrientedFootprint();
    OrientedFootprint(const OrientedFootprint&) = delete;
    OrientedFootprint& operator=(const OrientedFootprint&) = delete;

    // Adds ln W f(rho) of one multiplier, in fixed point, into sums[v] of each
    // vertex with rho < 1; returns their count.
    std::size_t add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums);

    // The discrete exponential map about the centre out to front distance
    // `radius`, in order of increasing distance (ties by vertex index).  Valid
    // until the next call.
    const std::vector<TangentPoint>& map(const kc::cpc_seeds& seeds, float radius);

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace cpc
