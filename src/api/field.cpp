// SPDX-License-Identifier: Apache-2.0
// cpc_params, cpc_field_synthesize and cpc_field_*: from parameters to a texture.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "api/boundary.hpp"
#include "engine/orientation.hpp"
#include "engine/synthesis.hpp"
#include "io/atomic_file.hpp"
#include "io/colormap.hpp"
#include "io/ply_writer.hpp"
#include "mesh/differential.hpp"
#include "util/percentile.hpp"

namespace {

cpc_params default_params() {
    cpc_params p{};
    p.size = sizeof(p);
    p.l = 2.0;
    p.l_unit = CPC_UNIT_MEAN_EDGE;
    p.L = 0.25;
    p.L_unit = CPC_UNIT_BBOX_DIAGONAL;
    p.c = 1.0;
    p.law = CPC_LAW_LOGNORMAL;
    p.sigma = 0.4;
    p.lp_lambda = 1.0;
    p.lp_beta = 0.7;
    p.gamma_k = 4.0;
    p.uniform_a = 0.5;
    p.tp_w1 = 0.5;
    p.tp_w2 = 1.5;
    p.pattern = CPC_PATTERN_DISK;
    p.metric = CPC_METRIC_FMM;
    p.seed = 1;
    p.max_multipliers = uint64_t(1) << 31;
    p.max_vertex_updates = uint64_t(1) << 30;
    p.centres = CPC_CENTRES_SURFACE;
    p.anisotropy = 1.0;
    p.orientation_axis[0] = 1.0;
    return p;
}

double resolve_scale(double value, int32_t unit, const cpc::MeshReport& mesh, const char* what) {
    switch (unit) {
        case CPC_UNIT_ABSOLUTE: return value;
        case CPC_UNIT_MEAN_EDGE: return value * mesh.mean_edge_length;
        case CPC_UNIT_BBOX_DIAGONAL: return value * mesh.bbox_diagonal;
    }
    cpc::fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " unit " + std::to_string(unit) + " is unknown");
}

cpc::Cascade resolve_cascade(const cpc_params& p, const cpc::MeshReport& mesh) {
    cpc::Cascade c;
    if (!std::isfinite(p.l) || p.l <= 0) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "l must be finite and > 0");
    if (!std::isfinite(p.L) || p.L <= 0) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "L must be finite and > 0");
    c.l = resolve_scale(p.l, p.l_unit, mesh, "l");
    c.L = resolve_scale(p.L, p.L_unit, mesh, "L");
    c.c = p.c;
    if (p.law < CPC_LAW_LOGNORMAL || p.law > CPC_LAW_TWOPOINT)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "law " + std::to_string(p.law) + " is unknown");
    c.law.kind = cpc::LawKind(p.law);
    c.law.sigma = p.sigma;
    c.law.lp_lambda = p.lp_lambda;
    c.law.lp_beta = p.lp_beta;
    c.law.gamma_k = p.gamma_k;
    c.law.uniform_a = p.uniform_a;
    c.law.tp_w1 = p.tp_w1;
    c.law.tp_w2 = p.tp_w2;
    if (p.pattern < CPC_PATTERN_DISK || p.pattern > CPC_PATTERN_GAUSSIAN)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "pattern " + std::to_string(p.pattern) + " is unknown");
    c.pattern = cpc::PatternKind(p.pattern);
    if (p.metric < CPC_METRIC_GRAPH || p.metric > CPC_METRIC_EUCLIDEAN)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "metric " + std::to_string(p.metric) + " is unknown");
    c.metric = p.metric;
    if (p.centres != CPC_CENTRES_VERTEX && p.centres != CPC_CENTRES_SURFACE)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "centres " + std::to_string(p.centres) + " is unknown");
    c.surface_centres = p.centres == CPC_CENTRES_SURFACE;
    c.seed = p.seed;
    c.validate();
    return c;
}

// The rest of the parameters as the synthesis entry point takes them.
cpc::SynthesisInputs synthesis_inputs(const cpc_params& p) {
    cpc::SynthesisInputs in;
    in.map_length = p.map_length;
    in.c_map = p.c_map, in.sigma_map = p.sigma_map, in.l_map = p.l_map, in.L_map = p.L_map;
    in.curvature_density = p.curvature_density;
    in.anisotropy = p.anisotropy;
    in.orientation = p.orientation;
    in.axis = {p.orientation_axis[0], p.orientation_axis[1], p.orientation_axis[2]};
    in.max_multipliers = p.max_multipliers;
    in.max_vertex_updates = p.max_vertex_updates;
    if (p.progress) {
        const cpc_progress_callback callback = p.progress;
        void* user = p.progress_user;
        in.progress = [callback, user](double f) { return callback(user, f) != 0; };
    }
    return in;
}

using Prepared = cpc::SynthesisJob;

// `work` counts textures' worth of multipliers the call will draw, for the limit (scales
// against the whole mesh for a block).
Prepared prepare(const cpc_params& p, const cpc::MeshData& data, double work) {
    return cpc::prepare_synthesis(data, resolve_cascade(p, data.whole_report()), synthesis_inputs(p), work);
}

// One cascade (or one share of it) through the entry point, one synthesis at a time per context.
cpc::FieldData run_cascade(cpc_context context, const cpc::MeshData& data, const Prepared& job,
                           const cpc::Cascade& cascade, const cpc::ProgressFn& progress,
                           const cpc::WorkShare& share = cpc::WorkShare()) {
    std::lock_guard<std::mutex> lock(context->synthesis_mutex);
    return cpc::run_synthesis(*context->engine, context->options.threads, data, job, cascade, progress, share);
}

// Channel i's own seed: a different Philox key, far from any small seed a user picks.
uint64_t channel_seed(uint64_t seed, size_t channel) {
    return seed ^ (0x9E3779B97F4A7C15ull * (uint64_t(channel) + 1));
}

// What made a texture: its parameters, counts and timings.
cpc_field_report field_report(const Prepared& job, const cpc::FieldData& result,
                              std::chrono::steady_clock::time_point t0) {
    const cpc::Cascade& cascade = job.cascade;
    cpc_field_report r{};
    r.size = sizeof(r);
    r.l = cascade.l;
    r.L = cascade.L;
    r.c = cascade.c;
    r.K = cascade.normalisation();
    r.expected_multipliers = job.expected;
    r.multipliers = result.multipliers;
    r.vertex_updates = result.vertex_updates;
    r.seconds_setup = result.seconds_setup;
    r.seconds_synthesis = result.seconds_synthesis;
    r.engine = result.engine;
    r.seconds_upload = result.seconds_upload;
    r.seconds_sampling = result.seconds_sampling;
    r.seconds_fronts = result.seconds_fronts;
    r.seconds_readback = result.seconds_readback;
    r.threads = result.threads;
    r.seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

std::unique_ptr<cpc_field_s> make_field(cpc_mesh mesh, std::vector<cpc::Cascade> parts, const Prepared& job,
                                        cpc::FieldData result, std::chrono::steady_clock::time_point t0) {
    const cpc::MeshData& data = *mesh->data;
    auto f = std::make_unique<cpc_field_s>();
    f->mesh = mesh->data;
    f->parts = std::move(parts);
    f->oriented = job.orientation != nullptr;
    f->report = field_report(job, result, t0);
    f->log_q = std::move(result.log_q);
    std::vector<double> used;
    used.reserve(f->log_q.size());
    for (size_t v = 0; v < f->log_q.size(); ++v)
        if (data.used[v]) used.push_back(f->log_q[v]);
    f->percentiles = cpc::Percentiles<double>(std::move(used));
    return f;
}

const cpc_field_stats kEmptyStats = {sizeof(cpc_field_stats), 0, 0, 0, 0};

void require_quantity(int32_t quantity) {
    if (quantity != CPC_QUANTITY_LNQ && quantity != CPC_QUANTITY_Q)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "quantity must be CPC_QUANTITY_LNQ or CPC_QUANTITY_Q");
}


cpc_displace_options default_displace_options() {
    cpc_displace_options o{};
    o.size = sizeof(o);
    o.quantity = CPC_QUANTITY_LNQ;
    return o;
}

// t per vertex: the quantity from 0 at its minimum over the used vertices to 1 at its maximum.
std::vector<double> displacement_heights(const cpc_field_s& field, int32_t quantity) {
    const cpc::MeshData& mesh = *field.mesh;
    auto value = [&](double log_q) { return quantity == CPC_QUANTITY_Q ? std::exp(log_q) : log_q; };
    double lo = INFINITY, hi = -INFINITY;
    for (size_t v = 0; v < field.log_q.size(); ++v)
        if (mesh.used[v]) lo = std::min(lo, value(field.log_q[v])), hi = std::max(hi, value(field.log_q[v]));
    std::vector<double> t(field.log_q.size(), 0.0);
    if (hi > lo)
        for (size_t v = 0; v < t.size(); ++v)
            if (mesh.used[v]) t[v] = (value(field.log_q[v]) - lo) / (hi - lo);
    return t;
}

// The mesh with vertex v moved by amount * t[v] along its unit normal; the rest as it was.
cpc::MeshData displaced_mesh(const cpc::MeshData& mesh, const std::vector<double>& t, double amount) {
    const std::vector<double> normals = cpc::vertex_normals(mesh);
    std::vector<double> positions = mesh.positions;
    for (size_t i = 0; i < positions.size(); ++i) positions[i] += amount * t[i / 3] * normals[i];
    cpc::MeshData moved = cpc::build_mesh_data(std::move(positions), mesh.triangles, mesh.uvs, mesh.corner_uvs);
    moved.vertex_properties = mesh.vertex_properties;
    return moved;
}

}  // namespace

extern "C" {

cpc_result cpc_params_init(cpc_params* params) {
    return cpc::api::init_struct(params, default_params(), "params");
}

cpc_result cpc_field_synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, cpc_field* field) {
    CPC_BEGIN
    const auto t0 = std::chrono::steady_clock::now();
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(field, "field");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    const Prepared job = prepare(p, *mesh->data, 1.0);
    cpc::FieldData result = run_cascade(context, *mesh->data, job, job.cascade, job.progress);
    *field = make_field(mesh, {job.cascade}, job, std::move(result), t0).release();
    CPC_END(context)
}

cpc_result cpc_field_synthesize_channels(cpc_context context, cpc_mesh mesh, const cpc_params* params, double correlation,
                                   size_t count, cpc_field* fields) {
    CPC_BEGIN
    const auto t0 = std::chrono::steady_clock::now();
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(fields, "fields");
    if (count < 1 || count > 16) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "count must be in [1, 16]");
    if (!(correlation >= 0 && correlation <= 1))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "correlation must be in [0, 1]");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    // A shared process of intensity correlation c, and one of (1 - correlation) c per channel.
    const double own = 1.0 - correlation;
    const Prepared job = prepare(p, *mesh->data, (correlation > 0 ? correlation : 0) + own * double(count));
    std::vector<cpc::Cascade> parts;
    if (correlation > 0) {
        parts.push_back(job.cascade);
        parts.back().c *= correlation;
    }
    if (own > 0)
        for (size_t i = 0; i < count; ++i) {
            parts.push_back(job.cascade);
            parts.back().c *= own;
            parts.back().seed = channel_seed(job.cascade.seed, i);
        }
    std::vector<cpc::FieldData> results;
    for (size_t k = 0; k < parts.size(); ++k) {
        const size_t runs = parts.size();
        const cpc::ProgressFn progress =
            job.progress ? cpc::ProgressFn([&, k, runs](double f) { return job.progress((double(k) + f) / double(runs)); })
                         : nullptr;
        results.push_back(run_cascade(context, *mesh->data, job, parts[k], progress));
    }
    std::vector<std::unique_ptr<cpc_field_s>> made;
    for (size_t i = 0; i < count; ++i) {
        // Channel i: the shared part (if any) plus its own (if any).
        std::vector<size_t> mine;
        if (correlation > 0) mine.push_back(0);
        if (own > 0) mine.push_back((correlation > 0 ? 1 : 0) + i);
        cpc::FieldData sum = results[mine[0]];
        std::vector<cpc::Cascade> its_parts = {parts[mine[0]]};
        for (size_t j = 1; j < mine.size(); ++j) {
            const cpc::FieldData& r = results[mine[j]];
            for (size_t v = 0; v < sum.log_q.size(); ++v) sum.log_q[v] += r.log_q[v];
            sum.multipliers += r.multipliers;
            sum.vertex_updates += r.vertex_updates;
            sum.seconds_setup += r.seconds_setup;
            sum.seconds_synthesis += r.seconds_synthesis;
            sum.seconds_upload += r.seconds_upload;
            sum.seconds_sampling += r.seconds_sampling;
            sum.seconds_fronts += r.seconds_fronts;
            sum.seconds_readback += r.seconds_readback;
            its_parts.push_back(parts[mine[j]]);
        }
        made.push_back(make_field(mesh, its_parts, job, std::move(sum), t0));
    }
    for (size_t i = 0; i < count; ++i) fields[i] = made[i].release();
    CPC_END(context)
}
cpc_result cpc_field_synthesize_share(cpc_context context, cpc_mesh mesh, const cpc_params* params, uint32_t share_index,
                                uint32_t share_count, int64_t* sums, size_t capacity, cpc_field_report* report) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(sums, "sums");
    if (share_count == 0 || share_index >= share_count)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "share " + std::to_string(share_index) + " of " +
                                                   std::to_string(share_count) + " does not exist");
    const cpc::MeshData& data = *mesh->data;
    if (capacity < data.vertex_count())
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "sums holds " + std::to_string(capacity) + " values, the mesh has " +
                                                  std::to_string(data.vertex_count()) + " vertices");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    const Prepared job = prepare(p, data, 1.0 / double(share_count));
    if (report) cpc::api::write_struct(report, cpc_field_report{}, "report");  // checks its size first
    const auto t0 = std::chrono::steady_clock::now();
    const cpc::FieldData result =
        run_cascade(context, data, job, job.cascade, job.progress, {share_index, share_count});
    for (size_t v = 0; v < result.sums.size(); ++v)  // wraps like the engines' own sums: exact modulo 2^64
        sums[v] = int64_t(uint64_t(sums[v]) + uint64_t(result.sums[v]));
    if (report) cpc::api::write_struct(report, field_report(job, result, t0), "report");
    CPC_END(context)
}

cpc_result cpc_field_create_from_sums(cpc_mesh mesh, const cpc_params* params, const int64_t* sums, size_t count,
                                      cpc_field* field) {
    CPC_BEGIN
    const auto t0 = std::chrono::steady_clock::now();
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(sums, "sums");
    cpc::api::require_handle(field, "field");
    const cpc::MeshData& data = *mesh->data;
    if (count != data.vertex_count())
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "count is " + std::to_string(count) + " but the mesh has " +
                                                   std::to_string(data.vertex_count()) + " vertices");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    const Prepared job = prepare(p, data, 0.0);
    cpc::FieldData result;
    result.engine = "sums";
    result.sums.assign(sums, sums + count);
    cpc::set_log_q(result, job.cascade);  // as the engines do
    cpc::localise_normalisation(result, job.cascade);
    *field = make_field(mesh, {job.cascade}, job, std::move(result), t0).release();
    CPC_END(nullptr)
}

cpc_result cpc_params_get_reach(const cpc_params* params, cpc_mesh mesh, double* out) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(out, "reach");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    const cpc::MeshData& data = *mesh->data;
    *out = cpc::pattern_reach(cpc::with_maps(resolve_cascade(p, data.whole_report()), synthesis_inputs(p), data),
                              p.anisotropy, data);
    CPC_END(nullptr)
}

cpc_result cpc_field_destroy(cpc_field* field) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    delete *field;
    *field = nullptr;
    CPC_END(nullptr)
}

cpc_result cpc_field_get_vertex_count(cpc_field field, size_t* count) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(count, "count");
    *count = field->log_q.size();
    CPC_END(nullptr)
}

cpc_result cpc_field_get(cpc_field field, int32_t quantity, int32_t type, void* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(dst, "dst");
    require_quantity(quantity);
    const std::vector<double>& log_q = field->log_q;
    cpc::api::write_scalars(type, dst, capacity, log_q.size(), "values", "the field", [&](size_t v) {
        return quantity == CPC_QUANTITY_Q ? std::exp(log_q[v]) : log_q[v];
    });
    CPC_END(nullptr)
}

cpc_result cpc_field_stats_init(cpc_field_stats* stats) {
    return cpc::api::init_struct(stats, kEmptyStats, "stats");
}

cpc_result cpc_field_get_stats(cpc_field field, int32_t quantity, cpc_field_stats* stats) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    require_quantity(quantity);
    // Over the used vertices, in their order (exp is increasing: Q's extremes are ln Q's).
    const std::vector<double>& log_q = field->log_q;
    const std::vector<uint8_t>& used = field->mesh->used;
    auto value = [&](double x) { return quantity == CPC_QUANTITY_Q ? std::exp(x) : x; };
    cpc_field_stats out = kEmptyStats;
    double lo = 0, hi = 0, sum = 0;
    size_t count = 0;
    for (size_t v = 0; v < log_q.size(); ++v) {
        if (!used[v]) continue;
        lo = count ? std::min(lo, log_q[v]) : log_q[v];
        hi = count ? std::max(hi, log_q[v]) : log_q[v];
        sum += value(log_q[v]);
        ++count;
    }
    if (count) {
        out.min = value(lo);
        out.max = value(hi);
        out.mean = sum / double(count);
        double ss = 0.0;
        for (size_t v = 0; v < log_q.size(); ++v)
            if (used[v]) {
                const double d = value(log_q[v]) - out.mean;
                ss += d * d;
            }
        out.stddev = count > 1 ? std::sqrt(ss / double(count - 1)) : 0.0;
    }
    cpc::api::write_struct(stats, out, "stats");
    CPC_END(nullptr)
}

cpc_result cpc_field_get_percentile(cpc_field field, int32_t quantity, double p, double* value) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(value, "value");
    require_quantity(quantity);
    if (!(p >= 0.0 && p <= 100.0)) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "percentile must be in [0, 100]");
    const double x = field->percentiles(p);
    *value = quantity == CPC_QUANTITY_Q ? std::exp(x) : x;
    CPC_END(nullptr)
}

cpc_result cpc_field_report_init(cpc_field_report* report) {
    cpc_field_report empty = cpc::api::sized<cpc_field_report>();
    empty.engine = "";
    return cpc::api::init_struct(report, empty, "report");
}

cpc_result cpc_field_get_report(cpc_field field, cpc_field_report* report) {
    return cpc::api::get_struct(field, "field", report, "report", [&] { return field->report; });
}

cpc_result cpc_displace_options_init(cpc_displace_options* options) {
    return cpc::api::init_struct(options, default_displace_options(), "options");
}

cpc_result cpc_field_displace(cpc_field field, const cpc_displace_options* options, cpc_field* displaced) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(displaced, "displaced");
    const cpc_displace_options o = cpc::api::read_struct(options, default_displace_options(), "options");
    require_quantity(o.quantity);
    const cpc::MeshData& mesh = *field->mesh;
    if (!std::isfinite(o.amount) || !(std::fabs(o.amount) <= 1000.0 * mesh.report.bbox_diagonal))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options.amount must be finite and at most 1000 bounding-box diagonals");
    auto f = std::make_unique<cpc_field_s>(*field);
    f->mesh = std::make_shared<const cpc::MeshData>(displaced_mesh(mesh, displacement_heights(*field, o.quantity), o.amount));
    f->displaced = true;
    *displaced = f.release();
    CPC_END(nullptr)
}

cpc_result cpc_field_get_mesh(cpc_field field, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(mesh, "mesh");
    auto m = std::make_unique<cpc_mesh_s>();
    m->data = field->mesh;
    *mesh = m.release();
    CPC_END(nullptr)
}

cpc_result cpc_theory_init(cpc_theory* theory) {
    return cpc::api::init_struct(theory, cpc::api::sized<cpc_theory>(), "theory");
}

cpc_result cpc_params_get_theory(const cpc_params* params, cpc_mesh mesh, cpc_theory* theory) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    const cpc::Cascade c = resolve_cascade(p, mesh->data->report);
    cpc_theory t{};
    t.size = sizeof(t);
    t.l = c.l;
    t.L = c.L;
    t.K = c.normalisation();
    t.mean_log_q = c.plane_mean_log();
    t.var_log_q = c.plane_var_log();
    t.mean_log_w = c.law.mean_log();
    t.mean_log_w_squared = c.law.mean_log_squared();
    t.log_correlation_slope = -M_PI * c.c * t.mean_log_w_squared;
    cpc::api::write_struct(theory, t, "theory");
    CPC_END(nullptr)
}

static std::string shortest(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
}

cpc_result cpc_params_get_tau(const cpc_params* params, double q, double* tau) {
    CPC_BEGIN
    cpc::api::require_handle(tau, "tau");
    const cpc_params p = cpc::api::read_struct(params, default_params(), "params");
    if (!std::isfinite(q)) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "q must be finite");
    cpc::MeshReport unit;  // tau does not depend on the scales
    unit.mean_edge_length = 1.0;
    unit.bbox_diagonal = 1.0;
    cpc_params scaled = p;
    scaled.l = 1.0, scaled.l_unit = CPC_UNIT_ABSOLUTE, scaled.L = 2.0, scaled.L_unit = CPC_UNIT_ABSOLUTE;
    const cpc::Cascade c = resolve_cascade(scaled, unit);
    // E[W^s] of a gamma law diverges for s <= -k, though lgamma stays finite there.
    if (p.law == CPC_LAW_GAMMA && q <= -p.gamma_k)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "tau(" + shortest(q) + ") does not exist for the gamma law: E[W^q] "
                                               "diverges for q <= -gamma_k (" + shortest(p.gamma_k) + ")");
    const double value = 2.0 * M_PI * c.c * cpc::pattern_integral(c.pattern, [&](double f) {
        return c.law.moment(q * f) - 1.0 - q * (c.law.moment(f) - 1.0);
    });
    if (!std::isfinite(value))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "tau(" + shortest(q) + ") overflows double precision for this law: "
                                               "E[W^q] is beyond its range");
    *tau = value;
    CPC_END(nullptr)
}

static cpc_ply_options default_ply_options() {
    cpc_ply_options o{};
    o.size = sizeof(o);
    o.ascii = 0;
    o.colors = 1;
    o.low_percentile = 1.0;
    o.high_percentile = 99.0;
    return o;
}

cpc_result cpc_ply_options_init(cpc_ply_options* options) {
    return cpc::api::init_struct(options, default_ply_options(), "options");
}

}  // extern "C"

static void write_field_ply(cpc_field field, const std::vector<double>* corner_uvs, const char* path,
                            const cpc_ply_options* options) {
    cpc::api::require_handle(field, "field");
    cpc::api::require_handle(path, "path");
    cpc::refuse_overwriting_source(path, field->mesh->input_files);
    const cpc_ply_options o =
        options ? cpc::api::read_struct(options, default_ply_options(), "options") : default_ply_options();
    if (!(o.low_percentile >= 0 && o.low_percentile < o.high_percentile && o.high_percentile <= 100))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "colour percentiles must satisfy 0 <= low < high <= 100");
    cpc::api::require_flag(o.ascii, "options.ascii");
    cpc::api::require_flag(o.colors, "options.colors");
    std::vector<std::array<uint8_t, 3>> colors;
    if (o.colors) {
        const double lo = field->percentiles(o.low_percentile);
        const double hi = field->percentiles(o.high_percentile);
        const double span = hi > lo ? hi - lo : 1.0;
        const cpc::ColourMap map = o.colormap ? cpc::ColourMap::parse(o.colormap) : cpc::ColourMap::standard();
        colors.resize(field->log_q.size());
        for (size_t v = 0; v < colors.size(); ++v) colors[v] = map((field->log_q[v] - lo) / span);
    }
    cpc::PlyVertexData data;
    data.log_q = &field->log_q;
    data.colors = o.colors ? &colors : nullptr;
    data.corner_uvs = corner_uvs;
    cpc::write_ply(path, *field->mesh, data, o.ascii != 0);
}

extern "C" {

cpc_result cpc_field_write_ply(cpc_field field, const char* path, const cpc_ply_options* options) {
    CPC_BEGIN
    write_field_ply(field, nullptr, path, options);
    CPC_END(nullptr)
}

cpc_result cpc_atlas_write_ply(cpc_atlas atlas, cpc_field field, const char* path, const cpc_ply_options* options) {
    CPC_BEGIN
    cpc::api::require_handle(atlas, "atlas");
    cpc::api::require_handle(field, "field");
    if (field->mesh != atlas->mesh) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the field was made on another mesh than the atlas");
    write_field_ply(field, &atlas->corner_uvs, path, options);
    CPC_END(nullptr)
}

}  // extern "C"
