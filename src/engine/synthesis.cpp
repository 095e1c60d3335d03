// SPDX-License-Identifier: Apache-2.0
// The synthesis entry point: preparation (maps, curvature density, limits,
// orientation) and routing between the context's engine and the reference.
#include "engine/synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "engine/multipliers.hpp"
#include "mesh/curve.hpp"
#include "mesh/differential.hpp"
#include "mesh/maps.hpp"
#include "util/error.hpp"

namespace cpc {

FieldData Engine::synthesise_oriented(const MeshData&, const Cascade&, const Orientation&, const ProgressFn&,
                                      const WorkShare&) {
    fail(CPC_ERROR_INTERNAL, std::string("the ") + name() + " engine was given oriented patterns it does not support");
}

namespace {

// Per-vertex values and, per triangle, the mean of its corners'.
void corner_means(const MeshData& mesh, const std::vector<double>& vertex, std::vector<double>& triangle) {
    triangle.resize(mesh.triangles.size() / 3);
    for (std::size_t i = 0; i < triangle.size(); ++i) {
        const uint32_t* c = &mesh.triangles[3 * i];
        triangle[i] = (vertex[c[0]] + vertex[c[1]] + vertex[c[2]]) / 3.0;
    }
}

// The caller's maps, copied, with each triangle's factor the mean of its corners'.
std::shared_ptr<const ParameterMaps> read_maps(const SynthesisInputs& in, const MeshData& mesh) {
    if (!in.c_map && !in.sigma_map && !in.l_map && !in.L_map) return nullptr;
    const std::size_t n = mesh.vertex_count();
    if (in.map_length != n)
        fail(CPC_ERROR_INVALID_PARAMETER, "params.map_length is " + std::to_string(in.map_length) +
                                              " but the mesh has " + std::to_string(n) + " vertices");
    auto maps = std::make_shared<ParameterMaps>();
    const std::pair<const double*, std::pair<std::vector<double>*, std::vector<double>*>> all[] = {
        {in.c_map, {&maps->c, &maps->c_tri}},
        {in.sigma_map, {&maps->law, &maps->law_tri}},
        {in.l_map, {&maps->l, &maps->l_tri}},
        {in.L_map, {&maps->L, &maps->L_tri}}};
    for (const auto& entry : all) {
        if (!entry.first) continue;
        entry.second.first->assign(entry.first, entry.first + n);
        corner_means(mesh, *entry.second.first, *entry.second.second);
    }
    return maps;
}

// Per-vertex Gaussian curvature, and each triangle's corners' mean, for the curvature-adapted density.
std::shared_ptr<const CurvatureDensity> read_curvature(const SynthesisInputs& in, const MeshData& mesh) {
    if (in.curvature_density != 0 && in.curvature_density != 1)
        fail(CPC_ERROR_INVALID_PARAMETER,
             "params.curvature_density must be 0 or 1, not " + std::to_string(in.curvature_density));
    if (!in.curvature_density) return nullptr;
    auto curvature = std::make_shared<CurvatureDensity>();
    curvature->vertex = gaussian_curvature(mesh);
    corner_means(mesh, curvature->vertex, curvature->triangle);
    return curvature;
}

// Expected multipliers: the density, local where maps say so and adapted to the curvature if asked,
// times the areas that carry it.
double expected_multipliers(const Cascade& cascade, const MeshData& mesh) {
    if (!cascade.maps && !cascade.curvature && !mesh.block) return cascade.density() * mesh.report.area;
    const CurvatureDensity* curvature = cascade.curvature.get();
    double sum = 0;
    const std::size_t items = multiplier_items(mesh, cascade);
    for (std::size_t k = 0; k < items; ++k) {
        const double area = item_area(mesh, cascade, uint32_t(k));
        if (!(area > 0)) continue;
        const LocalParameters p = cascade.surface_centres ? cascade.in_triangle(uint32_t(k)) : cascade.at_vertex(uint32_t(k));
        const double K = !curvature ? 0.0 : cascade.surface_centres ? curvature->triangle[k] : curvature->vertex[k];
        const double factor = curvature ? Cascade::curvature_mean(K, p.l, p.L) : 1.0;
        sum += (cascade.maps ? p.density() : cascade.density()) * factor * area;
    }
    return sum;
}

// A count in a message: "4.5e+09", not 4500000000.000000.
std::string readable(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", x);
    return text;
}

// Expected vertex updates: each used vertex is covered by pi c ln(L / l) multipliers on the
// plane (density c / r^3 per unit area and radius, each covering pi r^2), with its local
// parameters where maps vary them.
double expected_vertex_updates(const Cascade& cascade, const MeshData& mesh) {
    const double pi = 3.14159265358979323846;
    double sum = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        if (!mesh.used[v]) continue;
        if (!cascade.maps) {
            sum += 1;
            continue;
        }
        const LocalParameters p = cascade.at_vertex(uint32_t(v));
        sum += p.c / cascade.c * std::log(p.L / p.l) / std::log(cascade.L / cascade.l);
    }
    return sum * pi * cascade.c * std::log(cascade.L / cascade.l);
}

void check_limits(const SynthesisJob& job, const SynthesisInputs& in, const MeshData& mesh, double work) {
    if (!(job.expected * work <= double(in.max_multipliers)))
        fail(CPC_ERROR_TOO_MUCH_WORK, "expected " + readable(job.expected * work) + " multipliers, above the limit of " +
                                          readable(double(in.max_multipliers)) +
                                          " (raise l or params.max_multipliers)");
    const double updates = expected_vertex_updates(job.cascade, mesh) * work;
    if (!(updates <= double(in.max_vertex_updates)))
        fail(CPC_ERROR_TOO_MUCH_WORK, "expected " + readable(updates) + " vertex updates, above the limit of " +
                                          readable(double(in.max_vertex_updates)) +
                                          " (lower c or L / l, or raise params.max_vertex_updates)");
}

std::shared_ptr<const Orientation> read_orientation(const SynthesisInputs& in, const MeshData& mesh) {
    if (in.anisotropy == 1.0 && !in.orientation) return nullptr;
    if (in.orientation && in.map_length != mesh.vertex_count())
        fail(CPC_ERROR_INVALID_PARAMETER, "params.map_length is " + std::to_string(in.map_length) +
                                              " but the mesh has " + std::to_string(mesh.vertex_count()) + " vertices");
    const std::vector<double> vectors =
        in.orientation ? std::vector<double>(in.orientation, in.orientation + 3 * mesh.vertex_count()) : std::vector<double>();
    return make_orientation(mesh, vectors, in.axis, in.anisotropy);
}

}  // namespace

Cascade with_maps(Cascade cascade, const SynthesisInputs& inputs, const MeshData& mesh) {
    cascade.maps = read_maps(inputs, mesh);
    cascade.validate();
    return cascade;
}

double pattern_reach(const Cascade& cascade, double anisotropy, const MeshData& mesh) {
    double L = cascade.L;
    if (cascade.maps && !cascade.maps->L.empty()) {
        double largest = 0;
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
            if (mesh.used[v]) largest = std::max(largest, cascade.maps->L[v]);
        L *= largest;
    }
    return (anisotropy > 1.0 ? std::sqrt(anisotropy) : 1.0) * L;
}

SynthesisJob prepare_synthesis(const MeshData& mesh, const Cascade& resolved, const SynthesisInputs& inputs,
                               double work) {
    SynthesisJob job;
    job.cascade = with_maps(resolved, inputs, mesh);
    job.cascade.curvature = read_curvature(inputs, mesh);
    if (mesh.block) {
        const double r = pattern_reach(job.cascade, inputs.anisotropy, mesh);
        if (mesh.block->halo < r)
            fail(CPC_ERROR_INVALID_PARAMETER,
                 "the block's halo " + std::to_string(mesh.block->halo) + " is narrower than the patterns' reach " +
                     std::to_string(r) + ": fronts would leave the block (cut it with a halo >= the reach)");
    }
    job.expected = expected_multipliers(job.cascade, mesh);
    check_limits(job, inputs, mesh, work);
    job.progress = inputs.progress;
    job.orientation = read_orientation(inputs, mesh);
    return job;
}

bool engine_supports(const Engine& engine, const SynthesisJob& job) {
    const EngineSupport s = engine.supports(job.cascade);
    return (!job.cascade.maps || s.maps) && (!job.cascade.curvature || s.curvature) &&
           (!job.orientation || s.orientation);
}

FieldData run_synthesis(Engine& engine, int threads, const MeshData& mesh, const SynthesisJob& job,
                        const Cascade& cascade, const ProgressFn& progress, const WorkShare& share) {
    // What the engine lacks the reference has; the texture is the one any engine would give.
    std::unique_ptr<Engine> reference;
    if (!engine_supports(engine, job)) reference = make_reference_engine(threads);
    Engine& runner = reference ? *reference : engine;
    release_build_pages(mesh);  // its buffers take those pages
    FieldData result = job.orientation ? runner.synthesise_oriented(mesh, cascade, *job.orientation, progress, share)
                                       : runner.synthesise(mesh, cascade, progress, share);
    if (mesh.block)  // the halo is checked beforehand; this catches a metric that outran it
        for (std::size_t v = 0; v < result.sums.size(); ++v)
            if (mesh.block->frontier[v] && result.sums[v] != 0)
                fail(CPC_ERROR_INTERNAL, "a front reached the edge of the block's halo (vertex " +
                                             std::to_string(mesh.block->global_vertex[v]) +
                                             " of the whole mesh): cut the blocks with a wider halo");
    localise_normalisation(result, cascade);
    return result;
}

void localise_normalisation(FieldData& result, const Cascade& cascade) {
    if (cascade.maps) {  // keeps E[Q] = 1 with the local parameters
        const double K = cascade.normalisation();
        const std::vector<double> local = cascade.normalisations(result.log_q.size());
        for (std::size_t v = 0; v < result.log_q.size(); ++v) result.log_q[v] += K - local[v];
    }
}

}  // namespace cpc
