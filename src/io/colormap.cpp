// SPDX-License-Identifier: Apache-2.0
#include "io/colormap.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "util/error.hpp"

namespace cpc {
namespace {

double to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double to_srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055; }

LabColour oklab_from_srgb(double r8, double g8, double b8) {
    const double r = to_linear(r8 / 255), g = to_linear(g8 / 255), b = to_linear(b8 / 255);
    const double l = std::cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
    const double m = std::cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
    const double s = std::cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
    return {0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
            1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
            0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s};
}

// srgb8_formula without a pow per call (those were most of colouring a large mesh): the formula is
// non-decreasing in c, so the byte of c is the number of thresholds at or below c, where
// threshold k is the least double whose byte is k or more (found once by bisection on the
// formula itself, so the two agree on every double).
class SrgbBytes {
public:
    SrgbBytes() {
        for (int k = 1; k < 256; ++k) {
            double lo = 0.0, hi = 1.0;  // formula(lo) < k <= formula(hi)
            while (true) {
                const double mid = lo + (hi - lo) / 2;
                if (mid <= lo || mid >= hi) break;
                (srgb8_formula(mid) >= k ? hi : lo) = mid;
            }
            thresholds_[k - 1] = hi;
        }
        thresholds_[255] = 2.0;  // past every c the buckets hold
        for (int b = 0; b < kBuckets; ++b) first_[b] = uint8_t(count_at_or_below(double(b) / kBuckets));
        for (int b = 0; b + 1 < kBuckets; ++b) one_each_ = one_each_ && first_[b + 1] - first_[b] <= 1;
        one_each_ = one_each_ && count_at_or_below(std::nextafter(1.0, 0.0)) - first_[kBuckets - 1] <= 1;
    }
    uint8_t operator()(double c) const {
        if (!(c > 0.0)) return srgb8_formula(c);  // also NaN, as the formula has it
        if (c >= 1.0) return 255;
        // The count at the start of c's bucket, then the thresholds inside it (c * kBuckets
        // scales by a power of two, exactly, so the bucket's start is at or below c).  Thresholds
        // lie at least 1 / (12.92 * 255) apart, wider than a bucket: one test, no branch.
        const int bucket = int(c * kBuckets);
        unsigned below = first_[bucket];
        if (one_each_) return uint8_t(below + (thresholds_[below] <= c));
        while (below < 255 && thresholds_[below] <= c) ++below;
        return uint8_t(below);
    }

private:
    unsigned count_at_or_below(double c) const {
        unsigned below = 0;
        while (below < 255 && thresholds_[below] <= c) ++below;
        return below;
    }

    static constexpr int kBuckets = 4096;
    double thresholds_[256];  // the last a sentinel
    bool one_each_ = true;    // no bucket holds two thresholds
    uint8_t first_[kBuckets];  // thresholds at or below each bucket's start
};

const SrgbBytes& srgb_bytes() {
    static const SrgbBytes table;
    return table;
}

// OKLab to linear sRGB: the cone responses (l, m, s) are cubes of these rows times (L, a, b),
// the channels these rows times (l, m, s).
constexpr double kToCones[3][3] = {{1.0, 0.3963377774, 0.2158037573},
                                   {1.0, -0.1055613458, -0.0638541728},
                                   {1.0, -0.0894841775, -1.2914855480}};
constexpr double kToRgb[3][3] = {{4.0767416621, -3.3077115913, 0.2309699292},
                                 {-1.2684380046, 2.6097574011, -0.3413193965},
                                 {-0.0041960863, -0.7034186147, 1.7076147010}};

// The linear channels of c; true where c is neutral, its channels then all L^3: OKLab's
// matrices map a neutral colour to equal channels only up to their rounding, which would
// otherwise tip a channel to the next byte now and then.
bool linear_rgb(const LabColour& c, double rgb[3]) {
    if (c.a == 0.0 && c.b == 0.0) {
        rgb[0] = rgb[1] = rgb[2] = c.L * c.L * c.L;
        return true;
    }
    const double lc = c.L + kToCones[0][1] * c.a + kToCones[0][2] * c.b;
    const double mc = c.L + kToCones[1][1] * c.a + kToCones[1][2] * c.b;
    const double sc = c.L + kToCones[2][1] * c.a + kToCones[2][2] * c.b;
    const double l = lc * lc * lc, m = mc * mc * mc, s = sc * sc * sc;
    for (int k = 0; k < 3; ++k) rgb[k] = kToRgb[k][0] * l + kToRgb[k][1] * m + kToRgb[k][2] * s;
    return false;
}

std::array<uint8_t, 3> srgb_from_oklab(const LabColour& c) {
    const SrgbBytes& srgb8 = srgb_bytes();  // once per colour, not per channel
    double rgb[3];
    if (linear_rgb(c, rgb)) {
        const uint8_t grey = srgb8(rgb[0]);
        return {grey, grey, grey};
    }
    // The three bytes joined in a register and copied out in memory order: stored one by one,
    // reading them back as the return value stalled (about a third of a colour's time).
    const uint32_t r = srgb8(rgb[0]), g = srgb8(rgb[1]), b = srgb8(rgb[2]);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    const uint32_t packed = r << 24 | g << 16 | b << 8;
#else
    const uint32_t packed = r | g << 8 | b << 16;
#endif
    std::array<uint8_t, 3> out;
    std::memcpy(out.data(), &packed, 3);
    return out;
}

}  // namespace

uint8_t srgb8_formula(double linear) {
    return uint8_t(std::lround(255.0 * std::clamp(to_srgb(std::clamp(linear, 0.0, 1.0)), 0.0, 1.0)));
}

uint8_t srgb8(double linear) { return srgb_bytes()(linear); }

namespace {

struct NamedMap {
    const char* name;
    std::vector<std::array<uint8_t, 3>> anchors;
};

const std::vector<NamedMap>& named_maps() {
    static const std::vector<NamedMap> maps = {
        {"flame", {{12, 7, 46}, {84, 26, 130}, {182, 54, 121}, {246, 124, 64}, {252, 238, 170}}},
        {"sea", {{8, 29, 58}, {18, 94, 126}, {32, 160, 140}, {170, 220, 110}, {250, 250, 200}}},
        {"earth", {{40, 26, 14}, {110, 80, 40}, {90, 140, 60}, {200, 200, 150}, {255, 255, 255}}},
        {"ice", {{10, 10, 40}, {60, 90, 170}, {150, 200, 230}, {245, 250, 255}}},
        {"grey", {{0, 0, 0}, {255, 255, 255}}}};
    return maps;
}

int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

}  // namespace

LabColour ColourMap::lab(uint8_t r, uint8_t g, uint8_t b) {
    const LabColour c = oklab_from_srgb(r, g, b);
    if (r == g && g == b) return {c.L, 0.0, 0.0};  // grey has no chroma: keep it exactly neutral
    return c;
}

ColourMap ColourMap::parse(const std::string& spec) {
    ColourMap map;
    for (const NamedMap& m : named_maps())
        if (spec == m.name) {
            for (const auto& c : m.anchors) map.anchors_.push_back(lab(c[0], c[1], c[2]));
            return map;
        }
    std::string names;
    for (const NamedMap& m : named_maps()) names += (names.empty() ? "" : ", ") + std::string(m.name);
    const std::string usage = "colour map '" + spec.substr(0, 80) + "' is not one of " + names +
                              ", nor a gradient #rrggbb,#rrggbb[,...]";
    std::size_t start = 0;
    while (start <= spec.size()) {
        const std::size_t comma = std::min(spec.find(',', start), spec.size());
        const std::string item = spec.substr(start, comma - start);
        int digits[6];
        bool ok = item.size() == 7 && item[0] == '#';
        for (int k = 0; ok && k < 6; ++k) ok = (digits[k] = hex_digit(item[1 + k])) >= 0;
        if (!ok) fail(CPC_ERROR_INVALID_PARAMETER, usage);
        map.anchors_.push_back(lab(uint8_t(16 * digits[0] + digits[1]), uint8_t(16 * digits[2] + digits[3]),
                                   uint8_t(16 * digits[4] + digits[5])));
        start = comma + 1;
    }
    if (map.anchors_.size() < 2) fail(CPC_ERROR_INVALID_PARAMETER, usage);
    return map;
}

const ColourMap& ColourMap::standard() {
    static const ColourMap map = parse("flame");
    return map;
}

LabColour ColourMap::at(double t) const {
    const int segments = int(anchors_.size()) - 1;
    if (!(t > 0)) t = 0;  // also maps NaN to the low end
    if (t > 1) t = 1;
    const double x = t * segments;
    const int i = std::min(int(x), segments - 1);
    const double w = x - i;
    const LabColour& a = anchors_[std::size_t(i)];
    const LabColour& b = anchors_[std::size_t(i) + 1];
    return {a.L + w * (b.L - a.L), a.a + w * (b.a - a.a), a.b + w * (b.b - a.b)};
}

std::array<uint8_t, 3> ColourMap::operator()(double t) const {
    return srgb_from_oklab(at(t));
}

namespace {

// How far a channel of segment [a, b] (t spanning `segments` of them) can bend away from its
// chord: a bound on its second derivative in t.  Each channel is a sum of cubes of functions
// linear in t (kToCones times the interpolated Lab), so the bound is that of each cube's.
double curvature_bound(const LabColour& a, const LabColour& b, bool neutral, int segments) {
    double cone_bound[3];
    for (int j = 0; j < 3; ++j) {
        const auto linear = [&](const LabColour& c) {
            return neutral ? c.L : kToCones[j][0] * c.L + kToCones[j][1] * c.a + kToCones[j][2] * c.b;
        };
        const double p = linear(a), q = linear(b) - p;  // the cone response's root is p + q w
        cone_bound[j] = 6 * std::max(std::abs(p), std::abs(p + q)) * q * q;  // |(p + q w)^3 ''|
    }
    double bound = 0;
    for (int k = 0; k < 3; ++k)
        bound = neutral ? cone_bound[0]
                        : std::max(bound, std::abs(kToRgb[k][0]) * cone_bound[0] + std::abs(kToRgb[k][1]) * cone_bound[1] +
                                              std::abs(kToRgb[k][2]) * cone_bound[2]);
    return bound * segments * segments;
}

bool spans_zero(double x0, double x1, double margin) { return std::min(x0, x1) <= margin && std::max(x0, x1) >= -margin; }

}  // namespace

ColourLut::ColourLut(const ColourMap& map) : map_(map), entries_(kBuckets, 0) {
    const int segments = int(map.anchors_.size()) - 1;
    std::vector<double> bounds(std::size_t(segments), 0.0);
    std::vector<bool> neutral(std::size_t(segments), false);
    for (int i = 0; i < segments; ++i) {
        const LabColour &a = map.anchors_[std::size_t(i)], &b = map.anchors_[std::size_t(i) + 1];
        neutral[std::size_t(i)] = a.a == 0.0 && a.b == 0.0 && b.a == 0.0 && b.b == 0.0;
        bounds[std::size_t(i)] = curvature_bound(a, b, neutral[std::size_t(i)], segments);
    }
    // The rounding of the map's arithmetic, far above its few units in the last place.
    constexpr double kRounding = 1e-11;
    const double width = 1.0 / kBuckets;
    const SrgbBytes& srgb8 = srgb_bytes();
    LabColour end = map.at(0.0);
    for (int j = 0; j < kBuckets; ++j) {
        const LabColour start = end;
        end = map.at(double(j + 1) / kBuckets);
        // The bucket's segment (integer arithmetic: no rounding); one that holds a knot inside, where
        // the channels bend, asks the map.
        const long long i = std::min<long long>(1LL * j * segments / kBuckets, segments - 1);
        if (i + 1 < segments && (i + 1) * kBuckets < 1LL * (j + 1) * segments) continue;
        // Nearly neutral colours may take the neutral formula, which the bound does not cover.
        if (!neutral[std::size_t(i)] && spans_zero(start.a, end.a, 1e-9) && spans_zero(start.b, end.b, 1e-9)) continue;
        double c0[3], c1[3];
        linear_rgb(start, c0);
        linear_rgb(end, c1);
        // Over the bucket a channel stays within its ends' values widened by its bend from the chord.
        const double spread = bounds[std::size_t(i)] * width * width / 8 * 1.01 + kRounding;
        uint32_t entry = kHeld;
        for (int k = 0; k < 3 && entry; ++k) {
            const uint8_t lo = srgb8(std::min(c0[k], c1[k]) - spread), hi = srgb8(std::max(c0[k], c1[k]) + spread);
            entry = lo == hi ? entry | uint32_t(lo) << (8 * k) : 0;
        }
        entries_[std::size_t(j)] = entry;
    }
}

double ColourLut::held_share() const {
    return double(std::count_if(entries_.begin(), entries_.end(), [](uint32_t e) { return e & kHeld; })) / kBuckets;
}

std::array<uint8_t, 3> colormap(double t) { return ColourMap::standard()(t); }

}  // namespace cpc
