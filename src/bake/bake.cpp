// SPDX-License-Identifier: Apache-2.0
#include "bake/bake.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "engine/engine.hpp"
#include "engine/multipliers.hpp"
#include "geodesic/bounded_front.hpp"
#include "util/default_init.hpp"
#include "util/error.hpp"
#include "util/huge_pages.hpp"
#include "util/parallel.hpp"
#include "util/vec3.hpp"

namespace cpc::bake {
namespace {

Vec3 position(const MeshData& mesh, uint32_t v) {
    const double* p = &mesh.positions[3 * std::size_t(v)];
    return {p[0], p[1], p[2]};
}
Vec3 sub(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }

// A triangle laid flat: corner 0 at the origin, corner 1 on the x axis.
struct FlatTriangle {
    Vec3 origin, e1, e2;  // e1, e2: orthonormal in-plane axes
    double q[3][2];
    bool valid = false;

    FlatTriangle(Vec3 a, Vec3 b, Vec3 c) : origin(a) {
        const Vec3 ab = sub(b, a), ac = sub(c, a);
        const double lab = norm(ab);
        if (!(lab > 0)) return;
        e1 = {ab.x / lab, ab.y / lab, ab.z / lab};
        const double along = dot(ac, e1);
        const Vec3 off = {ac.x - along * e1.x, ac.y - along * e1.y, ac.z - along * e1.z};
        const double height = norm(off);
        if (!(height > 1e-12 * lab)) return;
        e2 = {off.x / height, off.y / height, off.z / height};
        q[0][0] = q[0][1] = 0;
        q[1][0] = lab;
        q[1][1] = 0;
        q[2][0] = along;
        q[2][1] = height;
        valid = true;
    }
};

// The point in the triangle's plane whose distances to the corners are d[],
// unfolded behind the edge of the two nearest corners (or inside, for the
// triangle a front starts in).  False when no such point fits all three
// corners within tolerance: the front did not arrive as one straight wave.
bool virtual_source(const FlatTriangle& t, const float d[3], double tolerance, double s[2]) {
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return d[a] < d[b]; });
    const int i = order[0], j = order[1], k = order[2];
    const double ux = t.q[j][0] - t.q[i][0], uy = t.q[j][1] - t.q[i][1];
    const double D = std::hypot(ux, uy);
    if (!(D > 0)) return false;
    const double di = d[i], dj = d[j];
    const double x = (di * di - dj * dj + D * D) / (2 * D);
    const double h2 = di * di - x * x;
    if (h2 < -tolerance * tolerance) return false;
    const double h = std::sqrt(std::max(h2, 0.0));
    double best = INFINITY;
    for (double sign : {1.0, -1.0}) {
        const double sx = t.q[i][0] + (x * ux - sign * h * uy) / D;
        const double sy = t.q[i][1] + (x * uy + sign * h * ux) / D;
        const double error = std::abs(std::hypot(t.q[k][0] - sx, t.q[k][1] - sy) - d[k]);
        if (error < best) {
            best = error;
            s[0] = sx;
            s[1] = sy;
        }
    }
    return best <= tolerance;
}

}  // namespace

BakedImage bake_vertex_values(const MeshData& mesh, const TexelMap& map, const std::vector<double>& vertex_log_q,
                              int threads) {
    if (vertex_log_q.size() != mesh.vertex_count())
        fail(CPC_ERROR_INVALID_PARAMETER, "the field does not belong to the atlas's mesh");
    BakedImage image;
    image.width = map.width;
    image.height = map.height;
    const std::size_t texels = map.owner.size();
    reserve_huge(image.log_q, texels);
    reserve_huge(image.state, texels);
    image.log_q.resize(texels);
    image.state.resize(texels);
    constexpr std::size_t kChunk = 1 << 16;
    run_chunks((texels + kChunk - 1) / kChunk, resolve_threads(threads), ProgressFn(), [&]() {
        return [&](std::size_t c) {
            for (std::size_t i = c * kChunk; i < std::min(texels, (c + 1) * kChunk); ++i) {
                if (map.owner[i] < 0) {
                    image.log_q[i] = 0.0f;
                    image.state[i] = kBackground;
                    continue;
                }
                const uint32_t* t = &mesh.triangles[3 * std::size_t(map.owner[i])];
                const double b1 = map.bary[2 * i], b2 = map.bary[2 * i + 1];
                image.log_q[i] =
                    float((1 - b1 - b2) * vertex_log_q[t[0]] + b1 * vertex_log_q[t[1]] + b2 * vertex_log_q[t[2]]);
                image.state[i] = kCovered;
            }
        };
    });
    image.covered = map.covered;
    return image;
}

struct TexelAccumulator::State {
    const MeshData& mesh;
    const TexelMap& map;
    const TexelLists& lists;
    int metric;
    PatternKind pattern;
    double longest_edge = 0;
    std::vector<uint32_t> incident_offsets, incident;  // every triangle at each vertex, degenerate ones too
    BoundedFront front;
    std::vector<float> distance;
    std::vector<uint32_t> vertex_stamp, triangle_stamp;
    std::vector<uint32_t> reached;
    uint32_t stamp = 0;

    State(const MeshData& m, const TexelMap& tm, const TexelLists& tl, int metric_kind, PatternKind p)
        : mesh(m), map(tm), lists(tl), metric(metric_kind), pattern(p), front(m, MetricKind(metric_kind)) {
        const std::size_t n = mesh.vertex_count(), triangles = mesh.triangles.size() / 3;
        incident_offsets.assign(n + 1, 0);
        for (uint32_t v : mesh.triangles) ++incident_offsets[v + 1];
        for (std::size_t v = 0; v < n; ++v) incident_offsets[v + 1] += incident_offsets[v];
        incident.resize(mesh.triangles.size());
        std::vector<uint32_t> fill(incident_offsets.begin(), incident_offsets.end() - 1);
        for (std::size_t t = 0; t < triangles; ++t) {
            const uint32_t* c = &mesh.triangles[3 * t];
            for (int k = 0; k < 3; ++k) {
                if (k > 0 && c[k] == c[0]) continue;
                if (k > 1 && c[k] == c[1]) continue;
                incident[fill[c[k]]++] = uint32_t(t);
            }
            for (int k = 0; k < 3; ++k)
                longest_edge = std::max(longest_edge, norm(sub(position(mesh, c[k]), position(mesh, c[(k + 1) % 3]))));
        }
        distance.assign(n, 0.0f);
        vertex_stamp.assign(n, 0);
        triangle_stamp.assign(triangles, 0);
    }

    void next_stamp() {
        if (++stamp == 0) {  // wrapped: forget every old stamp
            std::fill(vertex_stamp.begin(), vertex_stamp.end(), 0);
            std::fill(triangle_stamp.begin(), triangle_stamp.end(), 0);
            stamp = 1;
        }
    }

    bool holds_centre(const uint32_t* c, const kc::cpc_seeds& seeds) const {
        if (seeds.count == 1) return c[0] == seeds.vertex[0] || c[1] == seeds.vertex[0] || c[2] == seeds.vertex[0];
        for (int k = 0; k < 3; ++k)
            if (c[k] != seeds.vertex[0] && c[k] != seeds.vertex[1] && c[k] != seeds.vertex[2]) return false;
        return true;
    }

    std::size_t triangle(uint32_t t, const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums) {
        const uint32_t begin = lists.offsets[t], end = lists.offsets[t + 1];
        if (begin == end) return 0;
        const uint32_t* c = &mesh.triangles[3 * std::size_t(t)];
        float d[3];
        for (int k = 0; k < 3; ++k) {
            if (vertex_stamp[c[k]] != stamp) return 0;  // a corner at >= r + longest edge: nothing within r
            d[k] = distance[c[k]];
        }
        const Vec3 p[3] = {position(mesh, c[0]), position(mesh, c[1]), position(mesh, c[2])};
        const Vec3 centre = {seeds.centre[0], seeds.centre[1], seeds.centre[2]};
        const bool straight = metric == int(MetricKind::Euclidean) || holds_centre(c, seeds);
        const FlatTriangle flat(p[0], p[1], p[2]);
        double source[2] = {0, 0};
        const bool unfolded = !straight && metric == int(MetricKind::Fmm) && flat.valid &&
                              virtual_source(flat, d, 1e-2 * longest_edge, source);
        std::size_t reached_texels = 0;
        for (uint32_t j = begin; j < end; ++j) {
            const std::size_t i = lists.texels[j];
            const double b1 = map.bary[2 * i], b2 = map.bary[2 * i + 1], b0 = 1 - b1 - b2;
            const Vec3 x = {b0 * p[0].x + b1 * p[1].x + b2 * p[2].x, b0 * p[0].y + b1 * p[1].y + b2 * p[2].y,
                            b0 * p[0].z + b1 * p[1].z + b2 * p[2].z};
            double dist;
            if (straight) {
                dist = norm(sub(x, centre));
            } else {
                dist = INFINITY;  // through a corner: a real path, so never below the geodesic
                for (int k = 0; k < 3; ++k) dist = std::min(dist, double(d[k]) + norm(sub(x, p[k])));
                if (unfolded) {
                    const Vec3 rel = sub(x, flat.origin);
                    dist = std::min(dist, std::hypot(dot(rel, flat.e1) - source[0], dot(rel, flat.e2) - source[1]));
                }
            }
            const float df = float(dist);
            if (!(df < m.radius)) continue;
            const float f = pattern_value(pattern, df * m.inv_radius);
            sums[j].fetch_add(to_fixed_point(m.log_w * f), std::memory_order_relaxed);
            ++reached_texels;
        }
        return reached_texels;
    }

    std::size_t add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums) {
        next_stamp();
        reached.clear();
        front.run(seeds, float(m.radius + longest_edge), [&](uint32_t v, float d) {
            distance[v] = d;
            vertex_stamp[v] = stamp;
            reached.push_back(v);
        });
        std::size_t texels = 0;
        for (uint32_t v : reached)
            for (uint32_t e = incident_offsets[v]; e < incident_offsets[v + 1]; ++e) {
                const uint32_t t = incident[e];
                if (triangle_stamp[t] == stamp) continue;
                triangle_stamp[t] = stamp;
                texels += triangle(t, seeds, m, sums);
            }
        return texels;
    }
};

TexelAccumulator::TexelAccumulator(const MeshData& mesh, const TexelMap& map, const TexelLists& lists, int metric,
                                   PatternKind pattern)
    : state_(new State(mesh, map, lists, metric, pattern)) {}
TexelAccumulator::~TexelAccumulator() { delete state_; }
std::size_t TexelAccumulator::add(const kc::cpc_seeds& seeds, const Multiplier& m, std::atomic<int64_t>* sums) {
    return state_->add(seeds, m, sums);
}

BakedImage bake_texels(const MeshData& mesh, const TexelMap& map, const Cascade& cascade, int threads,
                       const ProgressFn& progress) {
    const TexelLists lists = list_texels(map, mesh.triangles.size() / 3);
    const std::size_t covered = lists.texels.size();
    std::unique_ptr<std::atomic<int64_t>[]> sums(new std::atomic<int64_t>[covered]());
    threads = resolve_threads(threads);
    const std::size_t items = multiplier_items(mesh, cascade);
    const std::size_t chunk = std::max<std::size_t>(16, std::min<std::size_t>(1024, items / (64 * threads) + 1));
    run_chunks((items + chunk - 1) / chunk, threads, progress, [&]() {
        return [&, acc = std::make_shared<TexelAccumulator>(mesh, map, lists, cascade.metric, cascade.pattern)](std::size_t c) {
            const uint32_t begin = uint32_t(c * chunk), end = uint32_t(std::min(items, (c + 1) * chunk));
            for (uint32_t k = begin; k < end; ++k)
                visit_multipliers(mesh, cascade, k,
                                  [&](const kc::cpc_seeds& seeds, const Multiplier& m) { acc->add(seeds, m, sums.get()); });
        };
    });
    BakedImage image;
    image.width = map.width;
    image.height = map.height;
    reserve_huge(image.log_q, map.owner.size());
    reserve_huge(image.state, map.owner.size());
    image.log_q.assign(map.owner.size(), 0.0f);
    image.state.assign(map.owner.size(), kBackground);
    // K where the texel lies: with maps, interpolated from its triangle's corners.
    const std::vector<double> K = cascade.normalisations(cascade.maps ? mesh.vertex_count() : 0);
    const double K_uniform = cascade.normalisation();
    for (std::size_t j = 0; j < covered; ++j) {
        const std::size_t i = lists.texels[j];
        double k = K_uniform;
        if (cascade.maps) {
            const uint32_t* t = &mesh.triangles[3 * std::size_t(map.owner[i])];
            const double b1 = map.bary[2 * i], b2 = map.bary[2 * i + 1];
            k = (1 - b1 - b2) * K[t[0]] + b1 * K[t[1]] + b2 * K[t[2]];
        }
        image.log_q[i] = float(double(sums[j].load()) / kFixedPointScale - k);
        image.state[i] = kCovered;
    }
    image.covered = covered;
    return image;
}

namespace {

// Rows of texels per task of the rings' transform and ordering.
constexpr std::size_t kStripRows = 128;

// The gutter's rings: each texel's ring (`of`), and the texels of rings 1 to passes listed ring
// by ring, each ring in texel order (ring k at ordered[start[k], start[k + 1])).
struct Rings {
    UninitVector<uint16_t> of;
    UninitVector<std::size_t> ordered;
    std::vector<std::size_t> start;
};

// Each texel's ring: its distance in steps to the nearest covered texel, a step to any of the
// eight neighbours (the chessboard distance), capped at `cap`.  Two raster passes of the 3 x 3
// mask (Rosenfeld and Pfaltz's chamfer, exact for this distance): ring k is what a
// breadth-first dilation from the covered texels reaches in its k-th step.  In strips of rows
// on all threads, each strip's passes run over it and `cap` rows either side: a distance below
// cap has its covered texel within those rows and a shortest path between the two, so the
// values are the whole image's.  Each strip counts its texels of each ring (counts, cap + 1
// per strip).
void ring_distances(const BakedImage& image, uint16_t cap, int threads, Rings& r, std::vector<std::size_t>& counts) {
    const std::size_t w = std::size_t(image.width), h = std::size_t(image.height), padded = w + 2;
    const std::size_t strips = (h + kStripRows - 1) / kStripRows;
    reserve_huge(r.of, w * h);
    r.of.resize(w * h);
    counts.assign(strips * (std::size_t(cap) + 1), 0);
    run_chunks(strips, threads, ProgressFn(), [&]() {
        return [&, d = std::vector<uint16_t>()](std::size_t strip) mutable {
            const std::size_t y0 = strip * kStripRows, y1 = std::min(h, y0 + kStripRows);
            const std::size_t lo = y0 > cap ? y0 - cap : 0, hi = std::min(h, y1 + cap), rows = hi - lo;
            // Rows padded by a texel of `cap` on each side, and a padding row above and below: no
            // bounds tests in the passes.  Each pass takes a row's three neighbours across (a
            // plain loop) then runs along it; values never exceed cap, so cap + 1 fits.
            d.assign((rows + 2) * padded, cap);
            for (std::size_t y = lo; y < hi; ++y)
                for (std::size_t x = 0; x < w; ++x)
                    if (image.state[y * w + x] == kCovered) d[(y - lo + 1) * padded + x + 1] = 0;
            const auto pass = [&](std::size_t y, std::size_t across, bool forward) {
                uint16_t* row = &d[y * padded];
                const uint16_t* other = &d[across * padded];
                for (std::size_t x = 1; x <= w; ++x)
                    row[x] = std::min<uint16_t>({row[x], uint16_t(other[x - 1] + 1), uint16_t(other[x] + 1),
                                                 uint16_t(other[x + 1] + 1)});
                if (forward)
                    for (std::size_t x = 1; x <= w; ++x) row[x] = std::min<uint16_t>(row[x], uint16_t(row[x - 1] + 1));
                else
                    for (std::size_t x = w; x >= 1; --x) row[x] = std::min<uint16_t>(row[x], uint16_t(row[x + 1] + 1));
            };
            for (std::size_t y = 1; y <= rows; ++y) pass(y, y - 1, true);
            for (std::size_t y = rows; y >= 1; --y) pass(y, y + 1, false);
            std::size_t* count = &counts[strip * (std::size_t(cap) + 1)];
            for (std::size_t y = y0; y < y1; ++y) {
                const uint16_t* row = &d[(y - lo + 1) * padded + 1];
                std::copy_n(row, w, &r.of[y * w]);
                for (std::size_t x = 0; x < w; ++x) ++count[row[x]];
            }
        };
    });
}

// The rings of a gutter of `passes` rings, each strip listing its own texels of each ring.
Rings rings(const BakedImage& image, int passes, int threads) {
    Rings r;
    const uint16_t cap = uint16_t(passes + 1);
    std::vector<std::size_t> counts;
    ring_distances(image, cap, threads, r, counts);
    const std::size_t levels = std::size_t(cap) + 1, strips = counts.size() / levels;
    // Each strip's place in each ring: the rings in order, a ring's strips in order.
    r.start.assign(std::size_t(passes) + 2, 0);
    std::vector<std::size_t> place(counts.size());
    std::size_t at = 0;
    for (std::size_t k = 1; k <= std::size_t(passes); ++k) {
        r.start[k] = at;
        for (std::size_t strip = 0; strip < strips; ++strip) {
            place[strip * levels + k] = at;
            at += counts[strip * levels + k];
        }
    }
    r.start[std::size_t(passes) + 1] = at;
    reserve_huge(r.ordered, at);
    r.ordered.resize(at);
    const std::size_t w = std::size_t(image.width), texels = r.of.size();
    run_chunks(strips, threads, ProgressFn(), [&]() {
        return [&](std::size_t strip) {
            std::size_t* next = &place[strip * levels];
            for (std::size_t i = strip * kStripRows * w; i < std::min(texels, (strip + 1) * kStripRows * w); ++i)
                if (r.of[i] >= 1 && r.of[i] <= passes) r.ordered[next[r.of[i]]++] = i;
        };
    });
    return r;
}

// The texels no ring reached take the background's value, in chunks on all threads.
void fill_background(BakedImage& image, int threads) {
    constexpr std::size_t kChunk = 1 << 16;
    const std::size_t texels = image.state.size();
    const float value = float(image.background_log_q);
    run_chunks((texels + kChunk - 1) / kChunk, threads, ProgressFn(), [&]() {
        return [&](std::size_t c) {
            for (std::size_t i = c * kChunk; i < std::min(texels, (c + 1) * kChunk); ++i)
                if (image.state[i] == kBackground) image.log_q[i] = value;
        };
    });
}

}  // namespace

void dilate(BakedImage& image, int gutter, int threads) {
    const int w = image.width, h = image.height;
    auto index = [w](int x, int y) { return std::size_t(y) * std::size_t(w) + std::size_t(x); };
    double sum = 0;
    for (std::size_t i = 0; i < image.state.size(); ++i)
        if (image.state[i] == kCovered) sum += image.log_q[i];
    image.background_log_q = image.covered ? sum / double(image.covered) : 0.0;

    // The gutter's rings, each in texel order; ring k's texels take the mean of their
    // neighbours of the rings before (covered texels ring 0), in chunks on all threads: the
    // same image on any thread count.  A ring's texels are written in its own pass: the
    // neighbours read are of earlier rings, which no texel of the pass writes.
    const int passes = std::clamp(gutter, 0, 65533);  // ring values to passes + 1, and one more in rings()
    const int workers = resolve_threads(threads);
    if (passes == 0) return fill_background(image, workers);
    const Rings r = rings(image, passes, workers);
    constexpr std::size_t kChunk = 4096;
    for (int pass = 1; pass <= passes; ++pass) {
        const std::size_t* ring = r.ordered.data() + r.start[std::size_t(pass)];
        const std::size_t size = r.start[std::size_t(pass) + 1] - r.start[std::size_t(pass)];
        if (size == 0) break;
        run_chunks((size + kChunk - 1) / kChunk, workers, ProgressFn(), [&]() {
            return [&](std::size_t c) {
                for (std::size_t k = c * kChunk; k < std::min(size, (c + 1) * kChunk); ++k) {
                    const int x = int(ring[k] % std::size_t(w)), y = int(ring[k] / std::size_t(w));
                    double s = 0;
                    int count = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int nx = x + dx, ny = y + dy;
                            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
                            const std::size_t j = index(nx, ny);
                            if (r.of[j] < pass) {
                                s += image.log_q[j];
                                ++count;
                            }
                        }
                    image.log_q[ring[k]] = float(s / count);
                    image.state[ring[k]] = kGutter;
                }
            };
        });
        image.gutter += size;
    }
    fill_background(image, workers);
}

}  // namespace cpc::bake
