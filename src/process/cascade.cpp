#include "process/cascade.hpp"

#include <cmath>
#include <limits>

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
    if (!(l < L)) fail(CPC_ERROR_INVALID_PARAMETER, "l must be smaller than L (l = " + std::to_string(l) +
                                                        ", L = " + std::to_string(L) + ")");
    if (!std::isfinite(c) || c <= 0 || c > 1e6) fail(CPC_ERROR_INVALID_PARAMETER, "c (intensity) must be in (0, 1e6]");
    if (L > double(std::numeric_limits<float>::max()) / 4 || l < double(std::numeric_limits<float>::min()) * 4)
        fail(CPC_ERROR_INVALID_PARAMETER, "l and L must lie within single-precision range");
    law.validate();
    if (pattern < PatternKind::Disk || pattern > PatternKind::Gaussian)
        fail(CPC_ERROR_INVALID_PARAMETER, "unknown pattern");
}

double Cascade::density() const { return c * (1.0 / (l * l) - 1.0 / (L * L)) / 2.0; }

double Cascade::normalisation() const {
    if (pattern == PatternKind::Disk) return 0.0;  // M(1) = 1
    const double integral = pattern_integral(pattern, [&](double f) { return law.moment(f) - 1.0; });
    return 2.0 * kPi * c * std::log(L / l) * integral;
}

double Cascade::plane_mean_log() const {
    const double f1 = pattern_integral(pattern, [](double f) { return f; });
    return 2.0 * kPi * c * std::log(L / l) * f1 * law.mean_log() - normalisation();
}

double Cascade::plane_var_log() const {
    const double f2 = pattern_integral(pattern, [](double f) { return f * f; });
    return 2.0 * kPi * c * std::log(L / l) * f2 * law.mean_log_squared();
}

uint32_t Cascade::count_at(uint32_t vertex, double area) const {
    return kc::cpc_count_at(seed, vertex, density() * area);
}

Multiplier Cascade::multiplier(uint32_t vertex, uint32_t index) const {
    const kc::cpc_law_desc law_desc = law.descriptor();
    Multiplier m;
    kc::cpc_multiplier_at(seed, vertex, index, 1.0 / (l * l), 1.0 / (l * l) - 1.0 / (L * L), law_desc.kind,
                          law_desc.p, &m.radius, &m.inv_radius, &m.log_w);
    return m;
}

uint32_t Cascade::count_in_triangle(uint32_t triangle, double area) const {
    return kc::cpc_count_in_triangle(seed, triangle, density() * area);
}

Multiplier Cascade::multiplier_in_triangle(uint32_t triangle, uint32_t index, double& b1, double& b2) const {
    const kc::cpc_law_desc law_desc = law.descriptor();
    Multiplier m;
    kc::cpc_multiplier_in_triangle(seed, triangle, index, 1.0 / (l * l), 1.0 / (l * l) - 1.0 / (L * L), law_desc.kind,
                                   law_desc.p, &m.radius, &m.inv_radius, &m.log_w, &b1, &b2);
    return m;
}

}  // namespace cpc
