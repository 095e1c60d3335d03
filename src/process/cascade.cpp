// SPDX-License-Identifier: Apache-2.0
#include "process/cascade.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "util/error.hpp"

namespace cpc {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

const char* pattern_name(PatternKind kind) {
    switch (kind) {
        case PatternKind::Disk: return "disk";
        case PatternKind::Cone: return "cone";
        case PatternKind::Smooth: return "smooth";
        case PatternKind::Gaussian: return "gaussian";
    }
    return "unknown";
}

bool parse_pattern(const std::string& name, PatternKind& kind) {
    for (PatternKind k : {PatternKind::Disk, PatternKind::Cone, PatternKind::Smooth, PatternKind::Gaussian})
        if (name == pattern_name(k)) {
            kind = k;
            return true;
        }
    return false;
}

void Cascade::validate() const {
    if (!std::isfinite(l) || l <= 0) fail(CPC_ERROR_INVALID_PARAMETER, "l (smallest scale) must be finite and > 0");
    if (!std::isfinite(L) || L <= 0) fail(CPC_ERROR_INVALID_PARAMETER, "L (largest scale) must be finite and > 0");
    if (!(l < L)) {
        char both[80];  // %g: a small scale printed as 0.000000 read as none
        std::snprintf(both, sizeof both, "l = %.6g, L = %.6g", l, L);
        fail(CPC_ERROR_INVALID_PARAMETER, std::string("l must be smaller than L (") + both + ")");
    }
    if (!std::isfinite(c) || c <= 0 || c > 1e6) fail(CPC_ERROR_INVALID_PARAMETER, "c (intensity) must be in (0, 1e6]");
    if (L > double(std::numeric_limits<float>::max()) / 4 || l < double(std::numeric_limits<float>::min()) * 4)
        fail(CPC_ERROR_INVALID_PARAMETER, "l and L must lie within single-precision range");
    law.validate();
    if (pattern < PatternKind::Disk || pattern > PatternKind::Gaussian)
        fail(CPC_ERROR_INVALID_PARAMETER, "unknown pattern");
    if (!maps) return;
    if (!maps->law.empty() && law.kind != LawKind::LogNormal)
        fail(CPC_ERROR_INVALID_PARAMETER, "a law map scales sigma and needs the log-normal law");
    const std::size_t n = std::max({maps->c.size(), maps->law.size(), maps->l.size(), maps->L.size()});
    for (const auto* map : {&maps->c, &maps->law, &maps->l, &maps->L})
        for (std::size_t k = 0; k < map->size(); ++k)
            if (!std::isfinite((*map)[k]) || !((*map)[k] > 0))
                fail(CPC_ERROR_INVALID_PARAMETER, "map factors must be finite and > 0 (vertex " + std::to_string(k) + ")");
    for (std::size_t k = 0; k < n; ++k) {
        const LocalParameters p = at_vertex(uint32_t(k));
        if (!(p.l < p.L))
            fail(CPC_ERROR_INVALID_PARAMETER, "the maps make l >= L at vertex " + std::to_string(k));
        if (!(p.c <= 1e6)) fail(CPC_ERROR_INVALID_PARAMETER, "the c map makes c > 1e6 at vertex " + std::to_string(k));
        if (p.L > double(std::numeric_limits<float>::max()) / 4 || p.l < double(std::numeric_limits<float>::min()) * 4)
            fail(CPC_ERROR_INVALID_PARAMETER, "the maps take l or L out of single-precision range at vertex " +
                                                  std::to_string(k));
        p.law.validate();
    }
}

double Cascade::density() const { return c * (1.0 / (l * l) - 1.0 / (L * L)) / 2.0; }

namespace {

double normalisation_of(PatternKind pattern, const LocalParameters& p) {
    if (pattern == PatternKind::Disk) return 0.0;  // M(1) = 1
    const double integral = pattern_integral(pattern, [&](double f) { return p.law.moment(f) - 1.0; });
    return 2.0 * kPi * p.c * std::log(p.L / p.l) * integral;
}

LocalParameters scaled(const Cascade& cascade, const std::vector<double>& c, const std::vector<double>& law,
                       const std::vector<double>& l, const std::vector<double>& L, uint32_t i) {
    LocalParameters p{cascade.c, cascade.l, cascade.L, cascade.law};
    if (!c.empty()) p.c *= c[i];
    if (!l.empty()) p.l *= l[i];
    if (!L.empty()) p.L *= L[i];
    if (!law.empty()) p.law.sigma *= law[i];
    return p;
}

}  // namespace

LocalParameters Cascade::at_vertex(uint32_t k) const {
    if (!maps) return {c, l, L, law};
    return scaled(*this, maps->c, maps->law, maps->l, maps->L, k);
}

LocalParameters Cascade::in_triangle(uint32_t t) const {
    if (!maps) return {c, l, L, law};
    return scaled(*this, maps->c_tri, maps->law_tri, maps->l_tri, maps->L_tri, t);
}

double Cascade::normalisation() const { return normalisation_of(pattern, {c, l, L, law}); }

std::vector<double> Cascade::normalisations(std::size_t n) const {
    std::vector<double> K(n, normalisation());
    if (!maps || pattern == PatternKind::Disk) return K;
    // K = 2 pi c ln(L/l) I(law): c, l and L scale it directly; the quadrature I depends on
    // sigma alone, tabulated over the sigmas in use (linear between 513 nodes).
    const double base = 2.0 * kPi * c * std::log(L / l);
    double lo = 1, hi = 1;
    for (double f : maps->law) lo = std::min(lo, f), hi = std::max(hi, f);
    const int nodes = hi > lo ? 512 : 0;
    std::vector<double> table(std::size_t(nodes) + 1);
    for (int i = 0; i <= nodes; ++i) {
        Law local = law;
        local.sigma *= nodes ? lo + (hi - lo) * i / nodes : 1.0;
        table[std::size_t(i)] = pattern_integral(pattern, [&](double f) { return local.moment(f) - 1.0; });
    }
    for (std::size_t k = 0; k < n; ++k) {
        const LocalParameters p = at_vertex(uint32_t(k));
        double integral = table[0];
        if (nodes) {
            const double x = (maps->law[k] - lo) / (hi - lo) * nodes;
            const int i = std::min(nodes - 1, int(x));
            integral = table[std::size_t(i)] + (x - i) * (table[std::size_t(i) + 1] - table[std::size_t(i)]);
        }
        K[k] = base * (p.c / c) * (std::log(p.L / p.l) / std::log(L / l)) * integral;
    }
    return K;
}

double Cascade::plane_mean_log() const {
    const double f1 = pattern_integral(pattern, [](double f) { return f; });
    return 2.0 * kPi * c * std::log(L / l) * f1 * law.mean_log() - normalisation();
}

double Cascade::plane_var_log() const {
    const double f2 = pattern_integral(pattern, [](double f) { return f * f; });
    return 2.0 * kPi * c * std::log(L / l) * f2 * law.mean_log_squared();
}

double Cascade::curvature_bound(double K, double l, double L) {
    return std::max(kc::cpc_curvature_density_factor(K * l * l), kc::cpc_curvature_density_factor(K * L * L));
}

double Cascade::curvature_mean(double K, double l, double L) {
    // In y = ln r the weight is e^-2y, and (factor - 1) e^-2y is smooth and
    // about K/12 at small scales: 32 Gauss-Legendre nodes resolve it.
    static const double node[16] = {0.0483076656877383, 0.1444719615827965, 0.2392873622521371, 0.3318686022821277,
                                    0.4213512761306353, 0.5068999089322294, 0.5877157572407623, 0.6630442669302152,
                                    0.7321821187402897, 0.7944837959679424, 0.8493676137325700, 0.8963211557660521,
                                    0.9349060759377397, 0.9647622555875064, 0.9856115115452684, 0.9972638618494816};
    static const double weight[16] = {0.0965400885147277, 0.0956387200792747, 0.0938443990808045, 0.0911738786957638,
                                      0.0876520930044038, 0.0833119242269467, 0.0781938957870702, 0.0723457941088483,
                                      0.0658222227763617, 0.0586840934785356, 0.0509980592623761, 0.0428358980222268,
                                      0.0342738629130218, 0.0253920653092620, 0.0162743947309057, 0.0070186100094705};
    if (K == 0) return 1.0;
    const double a = std::log(l), b = std::log(L), mid = (a + b) / 2, half = (b - a) / 2;
    double sum = 0;
    for (int i = 0; i < 16; ++i)
        for (double y : {mid - half * node[i], mid + half * node[i]}) {
            const double r2 = std::exp(2 * y);
            sum += weight[i] * (kc::cpc_curvature_density_factor(K * r2) - 1.0) / r2;
        }
    return 1.0 + sum * half / ((1.0 / (l * l) - 1.0 / (L * L)) / 2.0);
}

bool Cascade::keeps(uint32_t item, uint32_t index, const Multiplier& m, uint32_t key) const {
    if (!curvature) return true;
    const LocalParameters p = surface_centres ? in_triangle(item) : at_vertex(item);
    const double K = surface_centres ? curvature->triangle[item] : curvature->vertex[item];
    const double r = m.radius;
    return kc::cpc_thinning_uniform(seed, key, index) * curvature_bound(K, p.l, p.L) <
           kc::cpc_curvature_density_factor(K * r * r);
}

// Without maps the local parameters are the global ones, so both paths draw the same.
uint32_t Cascade::count_at(uint32_t vertex, double area, uint32_t key) const {
    const LocalParameters p = at_vertex(vertex);
    const double bound = curvature ? curvature_bound(curvature->vertex[vertex], p.l, p.L) : 1.0;
    return kc::cpc_count_at(seed, key, (maps ? p.density() : density()) * bound * area);
}

Multiplier Cascade::multiplier(uint32_t vertex, uint32_t index, uint32_t key) const {
    const LocalParameters p = at_vertex(vertex);
    const kc::cpc_law_desc law_desc = p.law.descriptor();
    Multiplier m;
    kc::cpc_multiplier_at(seed, key, index, 1.0 / (p.l * p.l), 1.0 / (p.l * p.l) - 1.0 / (p.L * p.L), law_desc.kind,
                          law_desc.p, &m.radius, &m.inv_radius, &m.log_w);
    return m;
}

uint32_t Cascade::count_in_triangle(uint32_t triangle, double area, uint32_t key) const {
    const LocalParameters p = in_triangle(triangle);
    const double bound = curvature ? curvature_bound(curvature->triangle[triangle], p.l, p.L) : 1.0;
    return kc::cpc_count_in_triangle(seed, key, (maps ? p.density() : density()) * bound * area);
}

Multiplier Cascade::multiplier_in_triangle(uint32_t triangle, uint32_t index, double& b1, double& b2,
                                           uint32_t key) const {
    const LocalParameters p = in_triangle(triangle);
    const kc::cpc_law_desc law_desc = p.law.descriptor();
    Multiplier m;
    kc::cpc_multiplier_in_triangle(seed, key, index, 1.0 / (p.l * p.l), 1.0 / (p.l * p.l) - 1.0 / (p.L * p.L),
                                   law_desc.kind, law_desc.p, &m.radius, &m.inv_radius, &m.log_w, &b1, &b2);
    return m;
}

}  // namespace cpc
