// SPDX-License-Identifier: Apache-2.0
// cpc_mesh_fit and the grey-image mesh: the inverse problem at the C boundary.
#include <cmath>
#include <cstdio>

#include "api/boundary.hpp"
#include "fit/fit.hpp"
#include "fit/image_input.hpp"

namespace {

cpc_fit_options default_fit_options() {
    cpc_fit_options o = cpc::api::sized<cpc_fit_options>();
    o.quantity = CPC_QUANTITY_LNQ;
    o.metric = CPC_METRIC_FMM;
    o.samples = 6000;
    o.seed = 1;
    o.max_distance = 0.3;
    o.law_threshold = 2.0;
    return o;
}

void check_fit_options(const cpc_fit_options& o) {
    using cpc::fail;
    if (o.quantity != CPC_QUANTITY_LNQ && o.quantity != CPC_QUANTITY_Q)
        fail(CPC_ERROR_INVALID_PARAMETER, "options->quantity must be CPC_QUANTITY_LNQ or CPC_QUANTITY_Q");
    if (o.metric < CPC_METRIC_GRAPH || o.metric > CPC_METRIC_EUCLIDEAN)
        fail(CPC_ERROR_INVALID_PARAMETER, "options->metric " + std::to_string(o.metric) + " is unknown");
    if (o.samples < 16 || o.samples > 100000) fail(CPC_ERROR_INVALID_PARAMETER, "options->samples must be in [16, 100000]");
    if (!(o.max_distance > 0 && o.max_distance <= 1))
        fail(CPC_ERROR_INVALID_PARAMETER, "options->max_distance must be in (0, 1] bounding-box diagonals");
    if (!(o.law_threshold > 0) || !std::isfinite(o.law_threshold))
        fail(CPC_ERROR_INVALID_PARAMETER, "options->law_threshold must be finite and > 0");
    if (o.threads < 0) fail(CPC_ERROR_INVALID_PARAMETER, "options->threads must be >= 0");
}

// ln of the values at the used vertices (0 elsewhere), checked.
std::vector<double> log_values(const cpc::MeshData& m, const double* values, const cpc_fit_options& o) {
    std::vector<double> x(m.vertex_count(), 0.0);
    for (std::size_t v = 0; v < x.size(); ++v) {
        if (!m.used[v]) continue;
        const double value = values[v];
        if (!std::isfinite(value))
            cpc::fail(CPC_ERROR_INVALID_PARAMETER, "value " + std::to_string(v) + " is not finite");
        if (o.quantity == CPC_QUANTITY_Q && !(value > 0))
            cpc::fail(CPC_ERROR_INVALID_PARAMETER, "value " + std::to_string(v) + " is not > 0 (the values hold Q)");
        x[v] = o.quantity == CPC_QUANTITY_Q ? std::log(value) : value;
    }
    return x;
}

cpc_fit_value value(const cpc::fit::Value& v) { return {v.value, v.se}; }

void fill_report(const cpc::fit::FitResult& r, cpc_fit_report& out) {
    out.law = r.logpoisson ? CPC_LAW_LOGPOISSON : CPC_LAW_LOGNORMAL;
    out.law_z = r.law_z;
    std::snprintf(out.reason, sizeof out.reason, "%s", r.reason.c_str());
    out.c_mean_log_w_squared = value(r.s), out.l = value(r.l), out.L = value(r.L), out.c = value(r.c);
    out.sigma = value(r.sigma), out.lp_lambda = value(r.lp_lambda), out.lp_beta = value(r.lp_beta);
    out.mean_q = value(r.mean_q), out.var_log_q = value(r.var_log_q), out.third_cumulant = value(r.k3);
    out.mean_log_q = {-r.jensen.value, r.jensen.se};  // E[ln Q] once E[Q] = 1
    out.third_cumulant_lognormal = r.k3_lognormal.value;
    for (int i = 0; i < CPC_FIT_MOMENTS; ++i)
        out.tau_q[i] = r.tau_q[i], out.tau[i] = value(r.tau[i]), out.tau_model[i] = r.tau_model[i];
    out.tau_chi2 = r.tau_chi2, out.tau_dof = r.tau_dof;
    out.bins = int32_t(std::min<std::size_t>(r.bin_distance.size(), CPC_FIT_BINS));
    for (int b = 0; b < out.bins; ++b)
        out.bin_distance[b] = r.bin_distance[b], out.bin_covariance[b] = value(r.bin_covariance[b]),
        out.bin_model[b] = r.bin_model[b];
    out.covariance_chi2 = r.covariance_chi2, out.covariance_dof = r.covariance_dof;
    out.vertices = r.vertices, out.centres = r.centres, out.blocks = r.blocks, out.block_size = r.block_size;
}

}  // namespace

extern "C" {

cpc_result cpc_fit_options_init(cpc_fit_options* options) {
    return cpc::api::init_struct(options, default_fit_options(), "options");
}

cpc_result cpc_fit_report_init(cpc_fit_report* report) {
    return cpc::api::init_struct(report, cpc::api::sized<cpc_fit_report>(), "report");
}

cpc_result cpc_mesh_fit(cpc_mesh mesh, const double* values, size_t count, const cpc_fit_options* options,
                   cpc_fit_report* report) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(values, "values");
    cpc::api::require_handle(report, "report");
    if (report->size < sizeof(size_t) || report->size > 65536)  // refused before the work, not after
        cpc::fail(CPC_ERROR_STRUCT_SIZE, "report->size is " + std::to_string(report->size) +
                                             "; set it with cpc_fit_report_init");
    const cpc_fit_options o = options ? cpc::api::read_struct(options, default_fit_options(), "options")
                                      : default_fit_options();
    check_fit_options(o);
    const cpc::MeshData& m = *mesh->data;
    if (count != m.vertex_count())
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "count is " + std::to_string(count) + ", the mesh has " +
                                                   std::to_string(m.vertex_count()) + " vertices");
    const std::vector<double> x = log_values(m, values, o);
    cpc_fit_report out = cpc::api::sized<cpc_fit_report>();
    cpc::fit::FitOptions fo;
    fo.metric = cpc::MetricKind(o.metric), fo.centres = o.samples, fo.seed = o.seed, fo.threads = o.threads;
    fo.max_distance = o.max_distance * m.report.bbox_diagonal;
    fo.law_threshold = o.law_threshold;
    const cpc::fit::FitResult r = cpc::fit::fit_texture(m, x, fo);
    fill_report(r, out);
    out.log_offset = -std::log(r.mean_q.value);
    cpc::api::write_struct(report, out, "report");
    CPC_END(nullptr)
}

cpc_result cpc_fit_report_get_params(const cpc_fit_report* report, cpc_params* params) {
    CPC_BEGIN
    const cpc_fit_report r = cpc::api::read_struct(report, cpc::api::sized<cpc_fit_report>(), "report");
    cpc::api::require_handle(params, "params");
    cpc_params p;
    cpc_params_init(&p);
    if (!(r.L.value > r.l.value && r.l.value > 0 && r.c.value > 0))
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the report holds no fitted model (run cpc_mesh_fit first)");
    if (r.law != CPC_LAW_LOGNORMAL && r.law != CPC_LAW_LOGPOISSON)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "report->law is " + std::to_string(r.law) +
                                               "; a fit gives CPC_LAW_LOGNORMAL or CPC_LAW_LOGPOISSON");
    p.law = r.law;
    p.c = r.c.value;
    p.l = r.l.value, p.l_unit = CPC_UNIT_ABSOLUTE;
    p.L = r.L.value, p.L_unit = CPC_UNIT_ABSOLUTE;
    if (r.law == CPC_LAW_LOGPOISSON)
        p.lp_lambda = r.lp_lambda.value, p.lp_beta = r.lp_beta.value;
    else
        p.sigma = r.sigma.value;
    p.pattern = CPC_PATTERN_DISK;
    p.metric = CPC_METRIC_FMM;
    cpc::api::write_struct(params, p, "params");
    CPC_END(nullptr)
}

cpc_result cpc_image_read_options_init(cpc_image_read_options* options) {
    return cpc::api::init_struct(options, cpc::api::sized<cpc_image_read_options>(), "options");
}

cpc_result cpc_mesh_create_from_image(cpc_context context, const char* path, const cpc_image_read_options* options,
                                      cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(path, "path");
    cpc::api::require_handle(mesh, "mesh");
    const auto defaults = cpc::api::sized<cpc_image_read_options>();
    const cpc_image_read_options o = options ? cpc::api::read_struct(options, defaults, "options") : defaults;
    if (o.srgb != 0 && o.srgb != 1) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options->srgb must be 0 or 1");
    const cpc::fit::GreyImage image = cpc::fit::read_grey_image(path, o.channel ? o.channel : "", o.srgb != 0);
    auto m = std::make_unique<cpc_mesh_s>();
    m->data = std::make_shared<const cpc::MeshData>(cpc::fit::image_mesh(image));
    *mesh = m.release();
    CPC_END(context)
}

}  // extern "C"
