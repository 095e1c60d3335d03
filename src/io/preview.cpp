// SPDX-License-Identifier: Apache-2.0
#include "io/preview.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "io/colormap.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"
#include "util/vec3.hpp"

namespace cpc {
namespace {

constexpr int kSupersample = 2;     // samples per pixel along each axis, box-filtered down
constexpr int kBandRows = 64;       // sample rows rendered at a time, to bound memory on large views
constexpr double kMargin = 1.05;    // the bounding sphere's radius, scaled, fills half a view
constexpr double kAmbient = 0.25;   // share of the colour that unlit surfaces keep
constexpr int kColourSteps = 1024;  // table of the colour map, interpolated
constexpr double kPi = 3.14159265358979323846;
static_assert(kBandRows % kSupersample == 0, "a band holds whole output rows");

Vec3 normalized(Vec3 a) {
    const double length = std::sqrt(dot(a, a));
    return length > 0 ? (1.0 / length) * a : Vec3{0, 0, 0};
}

Vec3 position(const MeshData& mesh, uint32_t v) {
    return {mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]};
}

// In view space: x right, y up, z toward the eye.  Beside the eye, a little
// up and to the left, so that the silhouette darkens all around.
const Vec3 kLight = normalized({-0.25, 0.35, 1.0});

void validate(const MeshData& mesh, const std::vector<double>& corner_uvs, const TextureView& texture,
              const PreviewOptions& options) {
    if (options.view_size < 16 || options.view_size > 8192)
        fail(CPC_ERROR_INVALID_PARAMETER,
             "preview view size " + std::to_string(options.view_size) + " is outside 16..8192");
    if (options.views < 1 || options.views > 8)
        fail(CPC_ERROR_INVALID_PARAMETER, "preview view count " + std::to_string(options.views) +
                                              " is outside 1..8");
    if (options.up < 0 || options.up > 2)
        fail(CPC_ERROR_INVALID_PARAMETER, "preview up axis " + std::to_string(options.up) + " is not 0 (x), 1 (y) or 2 (z)");
    if (!texture.values) fail(CPC_ERROR_NULL_ARGUMENT, "preview texture has no values");
    if (texture.width <= 0 || texture.height <= 0)
        fail(CPC_ERROR_INVALID_PARAMETER, "preview texture size " + std::to_string(texture.width) + " x " +
                                              std::to_string(texture.height) + " is not positive");
    if (!std::isfinite(texture.low) || !std::isfinite(texture.high))
        fail(CPC_ERROR_NONFINITE_VALUE, "preview colour range is not finite");
    if (mesh.triangles.empty()) fail(CPC_ERROR_EMPTY_MESH, "preview of a mesh without triangles");
    if (corner_uvs.size() != 2 * mesh.triangles.size())
        fail(CPC_ERROR_INVALID_PARAMETER, "preview needs 6 corner uv values per triangle, got " +
                                              std::to_string(corner_uvs.size()) + " for " +
                                              std::to_string(mesh.triangles.size() / 3) + " triangles");
}

// Centre of the bounding box of the vertices in triangles, and the farthest
// of them from it: a sphere that holds the mesh in every view.
struct Sphere {
    Vec3 centre;
    double radius;
};

// A rotation taking the mesh's up axis to y: exact, coordinates only swap and change sign.
Vec3 upright(Vec3 p, int up) {
    if (up == 2) return {p.x, p.z, -p.y};
    if (up == 0) return {-p.y, p.x, p.z};
    return p;
}

Sphere bounding_sphere(const MeshData& mesh) {
    Vec3 low{INFINITY, INFINITY, INFINITY}, high{-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v : mesh.triangles) {
        const Vec3 p = position(mesh, v);
        low = {std::min(low.x, p.x), std::min(low.y, p.y), std::min(low.z, p.z)};
        high = {std::max(high.x, p.x), std::max(high.y, p.y), std::max(high.z, p.z)};
    }
    const Vec3 centre = 0.5 * (low + high);
    double radius2 = 0;
    for (uint32_t v : mesh.triangles) {
        const Vec3 d = position(mesh, v) - centre;
        radius2 = std::max(radius2, dot(d, d));
    }
    const double radius = std::sqrt(radius2);
    return {centre, radius > 0 ? radius : 1.0};
}

// Unit normal of each triangle (zero when degenerate), and of each vertex as
// the area-weighted sum of its triangles' (unnormalised cross products weigh
// by area).
struct Normals {
    std::vector<Vec3> triangle, vertex;
};

Normals compute_normals(const MeshData& mesh) {
    Normals normals;
    const std::size_t triangles = mesh.triangles.size() / 3;
    normals.triangle.resize(triangles);
    normals.vertex.assign(mesh.vertex_count(), Vec3{0, 0, 0});
    for (std::size_t t = 0; t < triangles; ++t) {
        const uint32_t* tri = &mesh.triangles[3 * t];
        const Vec3 p0 = position(mesh, tri[0]);
        const Vec3 n = cross(position(mesh, tri[1]) - p0, position(mesh, tri[2]) - p0);
        normals.triangle[t] = normalized(n);
        for (int k = 0; k < 3; ++k) normals.vertex[tri[k]] = normals.vertex[tri[k]] + n;
    }
    for (Vec3& n : normals.vertex) n = normalized(n);
    return normals;
}

// ln Q at a uv, bilinear between texel centres, clamped at the edges.
// Texels that hold no finite value are left out of the blend.
class TextureSampler {
public:
    TextureSampler(const TextureView& view, const float* values) : view_(view), values_(values) {}

    double operator()(double u, double v) const {
        const double px = u * view_.width - 0.5, py = (1.0 - v) * view_.height - 0.5;
        const double fx0 = std::floor(px), fy0 = std::floor(py);
        const double wx = px - fx0, wy = py - fy0;
        const int x0 = clamp_index(fx0, view_.width), x1 = clamp_index(fx0 + 1, view_.width);
        const int y0 = clamp_index(fy0, view_.height), y1 = clamp_index(fy0 + 1, view_.height);
        double sum = 0, weight = 0;
        add(x0, y0, (1 - wx) * (1 - wy), sum, weight);
        add(x1, y0, wx * (1 - wy), sum, weight);
        add(x0, y1, (1 - wx) * wy, sum, weight);
        add(x1, y1, wx * wy, sum, weight);
        return weight > 0 ? sum / weight : NAN;
    }

private:
    static int clamp_index(double i, int size) {
        if (!(i >= 0)) return 0;  // also NaN
        return i >= size - 1 ? size - 1 : int(i);
    }
    void add(int x, int y, double w, double& sum, double& weight) const {
        const float value = values_[std::size_t(y) * std::size_t(view_.width) + std::size_t(x)];
        if (w > 0 && std::isfinite(value)) sum += w * value, weight += w;
    }

    const TextureView& view_;
    const float* values_;
};

// The colour map tabulated: it is far too slow to call for every sample.
class ColourTable {
public:
    explicit ColourTable(const ColourMap& map) {
        for (int i = 0; i <= kColourSteps; ++i) {
            const auto c = map(double(i) / kColourSteps);
            table_[i] = {float(c[0]), float(c[1]), float(c[2])};
        }
    }
    std::array<float, 3> operator()(double t) const {
        if (!(t > 0)) t = 0;  // NaN too, as colormap does
        if (t > 1) t = 1;
        const double x = t * kColourSteps;
        const int i = std::min(int(x), kColourSteps - 1);
        const float w = float(x - i);
        const auto &a = table_[i], &b = table_[i + 1];
        return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])};
    }

private:
    std::array<std::array<float, 3>, kColourSteps + 1> table_;
};

// The mesh as one view sees it: sample coordinates (x right, y down, pixel
// centres at +0.5), depth toward the eye, and the normals turned likewise.
struct ViewGeometry {
    std::vector<double> x, y, depth;
    std::vector<Vec3> vertex_normals, triangle_normals;
};

ViewGeometry project(const MeshData& mesh, const Normals& normals, const Sphere& sphere, double angle,
                     int samples, int up) {
    const double c = std::cos(angle), s = std::sin(angle);
    auto turn = [&](Vec3 p) {
        p = upright(p, up);
        return Vec3{c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
    };
    const double scale = 0.5 * samples / (kMargin * sphere.radius);
    const double mid = 0.5 * samples;
    ViewGeometry view;
    const std::size_t n = mesh.vertex_count();
    view.x.resize(n), view.y.resize(n), view.depth.resize(n), view.vertex_normals.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = turn(position(mesh, uint32_t(v)) - sphere.centre);
        view.x[v] = mid + scale * p.x;
        view.y[v] = mid - scale * p.y;
        view.depth[v] = p.z;
        view.vertex_normals[v] = turn(normals.vertex[v]);
    }
    view.triangle_normals.resize(normals.triangle.size());
    for (std::size_t t = 0; t < normals.triangle.size(); ++t)
        view.triangle_normals[t] = turn(normals.triangle[t]);
    return view;
}

// What the z-buffer keeps per sample: the nearest triangle and where in it.
struct Sample {
    int32_t triangle = -1;
    float depth = -INFINITY;
    float b1 = 0, b2 = 0;
};

// A horizontal strip of samples, rows [first_row, first_row + rows).
struct Band {
    int first_row, rows, width;
    std::vector<Sample> samples;
};

// The sample rows (or columns) in [0, limit) whose centres lie in [low, high];
// none (last < first) when there are none.
void sample_span(double low, double high, int limit, int& first, int& last) {
    if (!(low <= high)) {  // NaN from absurd coordinates: draw nothing rather than overflow
        first = 0, last = -1;
        return;
    }
    first = std::max(0, int(std::ceil(std::clamp(low - 0.5, -1.0, double(limit)))));
    last = std::min(limit - 1, int(std::floor(std::clamp(high - 0.5, -1.0, double(limit)))));
}

void rasterize(const MeshData& mesh, const ViewGeometry& view, uint32_t t, Band& band) {
    const uint32_t* tri = &mesh.triangles[3 * t];
    const double x0 = view.x[tri[0]], y0 = view.y[tri[0]];
    const double x1 = view.x[tri[1]], y1 = view.y[tri[1]];
    const double x2 = view.x[tri[2]], y2 = view.y[tri[2]];
    const double area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
    if (!(std::abs(area) > 1e-12)) return;  // edge-on or degenerate: nothing to see
    const double inverse_area = 1.0 / area;
    int row_begin, row_end, col_begin, col_end;
    sample_span(std::min({y0, y1, y2}), std::max({y0, y1, y2}), band.first_row + band.rows, row_begin, row_end);
    sample_span(std::min({x0, x1, x2}), std::max({x0, x1, x2}), band.width, col_begin, col_end);
    row_begin = std::max(row_begin, band.first_row);
    const double z0 = view.depth[tri[0]], z1 = view.depth[tri[1]], z2 = view.depth[tri[2]];
    constexpr double tolerance = -1e-9;  // closes cracks from rounding on shared edges
    for (int row = row_begin; row <= row_end; ++row) {
        const double py = row + 0.5;
        Sample* line = &band.samples[std::size_t(row - band.first_row) * std::size_t(band.width)];
        for (int col = col_begin; col <= col_end; ++col) {
            const double px = col + 0.5;
            const double b1 = ((px - x0) * (y2 - y0) - (py - y0) * (x2 - x0)) * inverse_area;
            const double b2 = ((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * inverse_area;
            const double b0 = 1.0 - b1 - b2;
            if (b0 < tolerance || b1 < tolerance || b2 < tolerance) continue;
            const float depth = float(b0 * z0 + b1 * z1 + b2 * z2);
            Sample& s = line[col];
            if (depth > s.depth) s = {int32_t(t), depth, float(b1), float(b2)};
        }
    }
}

// The shaded colour of a covered sample, 0..255 per channel.
struct Shader {
    const MeshData& mesh;
    const std::vector<double>& corner_uvs;
    const ViewGeometry& view;
    TextureSampler texture;
    const ColourTable& colours;
    double low, span;
    const TextureView& channels;  // green and blue, when set

    std::array<float, 3> operator()(const Sample& s) const {
        const std::size_t t = std::size_t(s.triangle);
        const uint32_t* tri = &mesh.triangles[3 * t];
        const double w[3] = {1.0 - s.b1 - s.b2, s.b1, s.b2};
        double u = 0, v = 0;
        Vec3 n{0, 0, 0};
        for (int k = 0; k < 3; ++k) {
            u += w[k] * corner_uvs[6 * t + 2 * k];
            v += w[k] * corner_uvs[6 * t + 2 * k + 1];
            n = n + w[k] * view.vertex_normals[tri[k]];
        }
        n = normalized(n);
        if (dot(n, n) == 0) n = view.triangle_normals[t];  // opposed vertex normals cancelled
        const double light = kAmbient + (1.0 - kAmbient) * std::abs(dot(n, kLight));
        const float f = float(light);
        if (channels.green && channels.blue) {
            auto intensity = [&](double value, double lo, double hi) {
                return float(255.0 * std::clamp((value - lo) / (hi > lo ? hi - lo : 1.0), 0.0, 1.0));
            };
            const TextureSampler green(channels, channels.green), blue(channels, channels.blue);
            return {f * intensity(texture(u, v), low, low + span), f * intensity(green(u, v), channels.green_low, channels.green_high),
                    f * intensity(blue(u, v), channels.blue_low, channels.blue_high)};
        }
        const auto c = colours((texture(u, v) - low) / span);
        return {f * c[0], f * c[1], f * c[2]};
    }
};

// Box-filters a shaded band into the image's rows, view at column offset.
void resolve(const Band& band, const Shader& shade, int offset, RgbImage& image) {
    const int out_width = band.width / kSupersample;
    const int out_rows = band.rows / kSupersample;
    std::vector<float> sum(std::size_t(out_width) * std::size_t(out_rows) * 3, 0.0f);
    for (int row = 0; row < band.rows; ++row) {
        for (int col = 0; col < band.width; ++col) {
            const Sample& s = band.samples[std::size_t(row) * std::size_t(band.width) + std::size_t(col)];
            const std::array<float, 3> c = s.triangle < 0 ? std::array<float, 3>{255, 255, 255} : shade(s);
            float* out = &sum[3 * (std::size_t(row / kSupersample) * std::size_t(out_width) +
                                   std::size_t(col / kSupersample))];
            for (int k = 0; k < 3; ++k) out[k] += c[k];
        }
    }
    constexpr float weight = 1.0f / (kSupersample * kSupersample);
    const int first_out_row = band.first_row / kSupersample;
    for (int row = 0; row < out_rows; ++row) {
        for (int col = 0; col < out_width; ++col) {
            const float* in = &sum[3 * (std::size_t(row) * std::size_t(out_width) + std::size_t(col))];
            uint8_t* px = &image.rgb[3 * (std::size_t(first_out_row + row) * std::size_t(image.width) +
                                          std::size_t(offset + col))];
            for (int k = 0; k < 3; ++k) px[k] = uint8_t(std::clamp(std::lround(in[k] * weight), 0l, 255l));
        }
    }
}

// Triangles listed per band of sample rows that their extent meets (CSR).
struct BandBins {
    std::vector<uint32_t> offsets, triangles;
};

BandBins bin_triangles(const MeshData& mesh, const ViewGeometry& view, int samples, int bands) {
    const std::size_t count = mesh.triangles.size() / 3;
    std::vector<std::array<int, 2>> spans(count);
    BandBins bins;
    bins.offsets.assign(std::size_t(bands) + 1, 0);
    for (std::size_t t = 0; t < count; ++t) {
        const uint32_t* tri = &mesh.triangles[3 * t];
        int first, last;
        sample_span(std::min({view.y[tri[0]], view.y[tri[1]], view.y[tri[2]]}),
                    std::max({view.y[tri[0]], view.y[tri[1]], view.y[tri[2]]}), samples, first, last);
        spans[t] = {first / kBandRows, last < first ? -1 : last / kBandRows};
        for (int b = spans[t][0]; b <= spans[t][1]; ++b) ++bins.offsets[std::size_t(b) + 1];
    }
    for (int b = 0; b < bands; ++b) bins.offsets[std::size_t(b) + 1] += bins.offsets[std::size_t(b)];
    bins.triangles.resize(bins.offsets.back());
    std::vector<uint32_t> fill(bins.offsets.begin(), bins.offsets.end() - 1);
    for (std::size_t t = 0; t < count; ++t)
        for (int b = spans[t][0]; b <= spans[t][1]; ++b) bins.triangles[fill[std::size_t(b)]++] = uint32_t(t);
    return bins;
}

// Bands on all cores: each writes its own rows of the image, so the result
// does not depend on which thread renders which.
void render_view(const MeshData& mesh, const ViewGeometry& view, const Shader& shade, int view_size,
                 int offset, const ProgressFn& progress, RgbImage& image) {
    const int samples = view_size * kSupersample;
    const int bands = (samples + kBandRows - 1) / kBandRows;
    const BandBins bins = bin_triangles(mesh, view, samples, bands);
    run_chunks(std::size_t(bands), resolve_threads(0), progress, [&]() {
        return [&, band = Band{0, 0, samples, {}}](std::size_t b) mutable {
            band.first_row = int(b) * kBandRows;
            band.rows = std::min(kBandRows, samples - band.first_row);
            band.samples.assign(std::size_t(band.rows) * std::size_t(samples), Sample{});
            for (uint32_t i = bins.offsets[b]; i < bins.offsets[b + 1]; ++i)
                rasterize(mesh, view, bins.triangles[i], band);
            resolve(band, shade, offset, image);
        };
    });
}

}  // namespace

RgbImage render_preview(const MeshData& mesh, const std::vector<double>& corner_uvs, const TextureView& texture,
                        const PreviewOptions& options) {
    validate(mesh, corner_uvs, texture, options);
    const Sphere sphere = bounding_sphere(mesh);
    const Normals normals = compute_normals(mesh);
    const ColourTable colours(texture.colours ? *texture.colours : ColourMap::standard());
    const double span = texture.high > texture.low ? texture.high - texture.low : 1.0;
    RgbImage image;
    image.width = options.view_size * options.views;
    image.height = options.view_size;
    image.rgb.assign(std::size_t(image.width) * std::size_t(image.height) * 3, 255);
    for (int i = 0; i < options.views; ++i) {
        const double angle = 2.0 * kPi * i / options.views;
        const ViewGeometry view = project(mesh, normals, sphere, angle, options.view_size * kSupersample, options.up);
        const Shader shade{mesh, corner_uvs, view, TextureSampler(texture, texture.values), colours, texture.low, span,
                           texture};
        // This view's bands are the fractions (i, i + 1) / views of the render.
        ProgressFn view_progress;
        if (options.progress)
            view_progress = [&options, i](double f) { return options.progress((i + f) / options.views); };
        render_view(mesh, view, shade, options.view_size, i * options.view_size, view_progress, image);
    }
    return image;
}

namespace {

double coord(const Vec3& v, int axis) { return axis == 0 ? v.x : axis == 1 ? v.y : v.z; }

// Twice the signed area of the triangle (o, a, b) in the plane.
double turn(const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// The corners of the convex hull of points in the plane, counter-clockwise (Andrew's monotone
// chain: linear after the sort, for a flat base of a million points).
std::vector<std::array<double, 2>> convex_hull(std::vector<std::array<double, 2>> points) {
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    if (points.size() < 3) return points;
    std::vector<std::array<double, 2>> hull(2 * points.size());
    std::size_t k = 0;
    auto add = [&](const std::array<double, 2>& p, std::size_t floor) {
        while (k >= floor && !(turn(hull[k - 2], hull[k - 1], p) > 0)) --k;
        hull[k++] = p;
    };
    for (const auto& p : points) add(p, 2);                                              // lower chain
    for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) add(points[i], lower);  // upper chain
    hull.resize(k - 1);  // the last is the first again
    return hull;
}

// What the lowest side of each axis offers as a ground: the area of its faces facing down within
// 25 degrees (a flat base), of those facing down at all (feet, a noisy base), and the support
// polygon of its vertices (the hull of their footprint: a cow's four hooves span one).
struct Ground {
    double flat = 0, down = 0;
    std::vector<std::array<double, 2>> contacts;
};

struct Grounds {
    Ground side[3];
    double total = 0;               // twice the surface's area
    double centroid[3] = {0, 0, 0};  // the surface's, times `total`
};

// Each axis's lowest side: the faces and vertices within `band` of it.
Grounds gather_grounds(const MeshData& mesh, double band) {
    const MeshReport& r = mesh.report;
    Grounds g;
    for (std::size_t t = 0; t < mesh.triangles.size() / 3; ++t) {
        const uint32_t* tri = &mesh.triangles[3 * t];
        const Vec3 p[3] = {position(mesh, tri[0]), position(mesh, tri[1]), position(mesh, tri[2])};
        const Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
        const double twice_area = std::sqrt(dot(n, n));
        if (!(twice_area > 0)) continue;
        g.total += twice_area;
        for (int a = 0; a < 3; ++a) {
            g.centroid[a] += twice_area * (coord(p[0], a) + coord(p[1], a) + coord(p[2], a)) / 3;
            const double normal = coord(n, a) / twice_area;
            if (std::max({coord(p[0], a), coord(p[1], a), coord(p[2], a)}) - r.bbox_min[a] > band || !(normal < 0))
                continue;
            g.side[a].down += twice_area;
            if (normal < -0.9) g.side[a].flat += twice_area;
        }
    }
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        if (!mesh.used[v]) continue;
        const Vec3 q = position(mesh, uint32_t(v));
        for (int a = 0; a < 3; ++a)
            if (coord(q, a) - r.bbox_min[a] <= band)
                g.side[a].contacts.push_back({coord(q, (a + 1) % 3), coord(q, (a + 2) % 3)});
    }
    return g;
}

// The area of the contacts' hull when it holds `above` (strictly inside), else 0.
double support_area(std::vector<std::array<double, 2>> contacts, const std::array<double, 2>& above) {
    const std::vector<std::array<double, 2>> hull = convex_hull(std::move(contacts));
    if (hull.size() < 3) return 0;
    double area = 0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const std::array<double, 2>& next = hull[(i + 1) % hull.size()];
        if (!(turn(hull[i], next, above) > 0)) return 0;
        area += turn({0, 0}, hull[i], next) / 2;
    }
    return area;
}

}  // namespace

// A mesh stands on its flat base where it has one (faces facing down within 25 degrees, 2% of the
// surface or more, the largest of the three), else on feet: the side whose vertices within 1% of
// the largest extent span a support polygon under the area centroid, a tenth or more of the mesh's
// cross-section there, with some downward-facing surface in the band (a relief's edge has none);
// of several, the largest polygon.
int detect_up_axis(const MeshData& mesh) {
    const MeshReport& r = mesh.report;
    const double extent[3] = {r.bbox_max[0] - r.bbox_min[0], r.bbox_max[1] - r.bbox_min[1], r.bbox_max[2] - r.bbox_min[2]};
    const double largest = std::max({extent[0], extent[1], extent[2]});
    if (!(largest > 0)) return 1;
    Grounds g = gather_grounds(mesh, 0.01 * largest);
    if (!(g.total > 0)) return 1;
    int flat = 0;
    for (int a = 1; a < 3; ++a)
        if (g.side[a].flat > g.side[flat].flat) flat = a;
    if (g.side[flat].flat >= 0.02 * g.total) return flat;
    int best = -1;
    double widest = 0;
    for (int a : {1, 2, 0}) {  // y first: it wins ties
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        const double section = extent[b] * extent[c];
        if (!(section > 0) || !(g.side[a].down >= 0.001 * g.total)) continue;
        const double area =
            support_area(std::move(g.side[a].contacts), {g.centroid[b] / g.total, g.centroid[c] / g.total});
        if (area >= 0.1 * section && area > widest) best = a, widest = area;
    }
    if (best >= 0) return best;
    const int thinnest = int(std::min_element(extent, extent + 3) - extent);
    for (int a = 0; a < 3; ++a)
        if (a != thinnest && !(extent[thinnest] < 0.5 * extent[a])) return 1;
    return thinnest;
}

}  // namespace cpc
