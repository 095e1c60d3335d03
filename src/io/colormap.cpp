#include "io/colormap.hpp"

#include <algorithm>
#include <cmath>

namespace cpc {
namespace {

struct Lab { double L, a, b; };

double to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double to_srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055; }

Lab oklab_from_srgb(double r8, double g8, double b8) {
    const double r = to_linear(r8 / 255), g = to_linear(g8 / 255), b = to_linear(b8 / 255);
    const double l = std::cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
    const double m = std::cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
    const double s = std::cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
    return {0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
            1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
            0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s};
}

std::array<uint8_t, 3> srgb_from_oklab(const Lab& c) {
    const double l = std::pow(c.L + 0.3963377774 * c.a + 0.2158037573 * c.b, 3);
    const double m = std::pow(c.L - 0.1055613458 * c.a - 0.0638541728 * c.b, 3);
    const double s = std::pow(c.L - 0.0894841775 * c.a - 1.2914855480 * c.b, 3);
    const double rgb[3] = {4.0767416621 * l - 3.3077115913 * m + 0.2309699292 * s,
                           -1.2684380046 * l + 2.6097574011 * m - 0.3413193965 * s,
                           -0.0041960863 * l - 0.7034186147 * m + 1.7076147010 * s};
    std::array<uint8_t, 3> out{};
    for (int i = 0; i < 3; ++i)
        out[i] = uint8_t(std::lround(255.0 * std::clamp(to_srgb(std::clamp(rgb[i], 0.0, 1.0)), 0.0, 1.0)));
    return out;
}

}  // namespace

std::array<uint8_t, 3> colormap(double t) {
    static const Lab anchors[] = {oklab_from_srgb(12, 7, 46),    oklab_from_srgb(84, 26, 130),
                                  oklab_from_srgb(182, 54, 121), oklab_from_srgb(246, 124, 64),
                                  oklab_from_srgb(252, 238, 170)};
    constexpr int segments = int(sizeof(anchors) / sizeof(anchors[0])) - 1;
    if (!(t > 0)) t = 0;  // also maps NaN to the low end
    if (t > 1) t = 1;
    const double x = t * segments;
    const int i = std::min(int(x), segments - 1);
    const double w = x - i;
    const Lab& a = anchors[i];
    const Lab& b = anchors[i + 1];
    return srgb_from_oklab({a.L + w * (b.L - a.L), a.a + w * (b.a - a.a), a.b + w * (b.b - a.b)});
}

}  // namespace cpc
