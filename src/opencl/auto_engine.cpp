// SPDX-License-Identifier: Apache-2.0
// The auto engine: per synthesis, the engine whose measured speed line is
// lower at the synthesis's expected vertex updates.
#include "opencl/auto_engine.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <string>

#include "cpc.h"
#include "engine/orientation.hpp"
#include "io/atomic_file.hpp"
#include "mesh/generators.hpp"
#include "opencl/program.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

constexpr int kLines = 6;
constexpr const char* kMetricNames[kLines] = {"graph", "fmm", "euclidean",
                                              "oriented-graph", "oriented-fmm", "oriented-euclidean"};

// The default workload (l = 2 mean edges, L = 0.25 diagonal, surface centres) of `metric`.
Cascade probe_cascade(const MeshData& mesh, int metric) {
    Cascade c;
    c.l = 2.0 * mesh.report.mean_edge_length;
    c.L = 0.25 * mesh.report.bbox_diagonal;
    c.law.sigma = 0.4;
    c.metric = metric;
    c.surface_centres = true;
    c.seed = 1;
    return c;
}

// Warm seconds (the best of two, after one that uploads the mesh) and vertex updates; oriented
// patterns where `orientation` is given.
std::pair<double, double> warm_run(Engine& engine, const MeshData& mesh, const Cascade& cascade,
                                   const Orientation* orientation = nullptr) {
    double best = 1e300, updates = 0;
    for (int run = 0; run < 3; ++run) {
        const auto t0 = std::chrono::steady_clock::now();
        const FieldData f = orientation ? engine.synthesise_oriented(mesh, cascade, *orientation, nullptr)
                                        : engine.synthesise(mesh, cascade, nullptr);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (run > 0) best = std::min(best, s);
        updates = double(f.vertex_updates);
    }
    return {best, updates};
}

SpeedLine fit(const std::pair<double, double>& small, const std::pair<double, double>& large) {
    SpeedLine line;
    const double du = large.second - small.second;
    if (du > 0 && large.first > small.first) {
        line.per_update = (large.first - small.first) / du;
        line.fixed = std::max(0.0, small.first - line.per_update * small.second);
    } else if (large.second > 0) {
        // The probes did not separate (a busy machine): the large one's time, all of it per update.
        line.per_update = large.first / large.second;
    }
    return line;
}

// The pair's identity: what the figures depend on.
std::string cache_key(const Engine& device, const Engine& reference) {
    std::string d = device.description();
    const std::string cached = ", program from cache";  // the same device either way
    if (const auto at = d.find(cached); at != std::string::npos) d.erase(at, cached.size());
    return d + " | " + reference.description() + " | " + std::to_string(CPC_VERSION_NUMBER);
}

std::string cache_file(const std::string& key) {
    const std::string dir = ocl::cache_directory();
    if (dir.empty()) return "";
    uint64_t h = 1469598103934665603ull;  // FNV-1a: a stable name for the key
    for (unsigned char ch : key) h = (h ^ ch) * 1099511628211ull;
    char name[64];
    std::snprintf(name, sizeof name, "/auto-speed-%016llx.txt", static_cast<unsigned long long>(h));
    return dir + name;
}

bool read_figures(const std::string& path, const std::string& key, SpeedFigures& out) {
    std::ifstream in(path);
    std::string line;
    if (!in || !std::getline(in, line) || line != "key " + key) return false;
    for (int m = 0; m < kLines; ++m) {
        std::string name;
        SpeedLine& d = out.device[m];
        SpeedLine& r = out.reference[m];
        if (!(in >> name >> d.fixed >> d.per_update >> r.fixed >> r.per_update) || name != kMetricNames[m]) return false;
        for (double x : {d.fixed, d.per_update, r.fixed, r.per_update})
            if (!std::isfinite(x) || x < 0) return false;
    }
    out.source = "cached in " + path;
    return true;
}

void store_figures(const std::string& path, const std::string& key, const SpeedFigures& f) {
    try {  // the cache is an optimisation: a read-only home must not fail a context
        mkdir(ocl::cache_directory().c_str(), 0755);
        write_file_atomically(path, [&](std::FILE* file) {
            std::fprintf(file, "key %s\n", key.c_str());
            for (int m = 0; m < kLines; ++m)
                std::fprintf(file, "%s %.9g %.9g %.9g %.9g\n", kMetricNames[m], f.device[m].fixed,
                             f.device[m].per_update, f.reference[m].fixed, f.reference[m].per_update);
            return true;
        });
    } catch (const Error&) {
    }
}

std::string seconds_text(const SpeedLine& s) {
    char text[96];
    std::snprintf(text, sizeof text, "%.3g s + %.3g s per million updates", s.fixed, s.per_update * 1e6);
    return text;
}

class AutoEngine final : public Engine {
public:
    // keep: where figures measured later go (the cache); none for given figures, which stay as given.
    AutoEngine(std::unique_ptr<Engine> device, std::unique_ptr<Engine> reference, SpeedFigures figures,
               std::function<void(const SpeedFigures&)> keep = {})
        : device_(std::move(device)), reference_(std::move(reference)), figures_(std::move(figures)),
          keep_(std::move(keep)) {}
    const char* name() const override { return device_->name(); }  // an auto context is an OpenCL one
    std::string description() const override {
        std::string text = device_->description() + "; auto, by speed " + figures_.source + ":";
        for (int m = 0; m < kLines; ++m) {
            const SpeedLine &d = figures_.device[m], &r = figures_.reference[m];
            text += std::string(m ? ";" : "") + " " + kMetricNames[m] + " ";
            if (m >= kOrientedLines && d.per_update == 0 && r.per_update == 0) {
                text += keep_ ? "not measured yet (at the first such job)" : "by the round line (not measured)";
                continue;
            }
            text += choice_text(d, r) + " (OpenCL " + seconds_text(d) + ", reference " + seconds_text(r) + ")";
        }
        return text;
    }
    EngineSupport supports(const Cascade& cascade) const override { return reference_->supports(cascade); }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress,
                         const WorkShare& share) override {
        return pick(mesh, cascade, share, false).synthesise(mesh, cascade, progress, share);
    }
    FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                                  const ProgressFn& progress, const WorkShare& share) override {
        return pick(mesh, cascade, share, true).synthesise_oriented(mesh, cascade, orientation, progress, share);
    }

private:
    // "on OpenCL", "on the reference", or where the lines cross.
    static std::string choice_text(const SpeedLine& d, const SpeedLine& r) {
        const double slope = r.per_update - d.per_update, offset = d.fixed - r.fixed;
        if (slope > 0 && offset > 0) {
            char text[80];
            std::snprintf(text, sizeof text, "on OpenCL from %.3g vertex updates, below on the reference", offset / slope);
            return text;
        }
        if (slope < 0 && offset < 0) {
            char text[80];
            std::snprintf(text, sizeof text, "on OpenCL up to %.3g vertex updates, above on the reference", offset / slope);
            return text;
        }
        return d.seconds(1e6) <= r.seconds(1e6) ? "on OpenCL" : "on the reference";
    }

    Engine& pick(const MeshData& mesh, const Cascade& cascade, const WorkShare& share, bool oriented) {
        const EngineSupport s = device_->supports(cascade);
        if ((cascade.maps && !s.maps) || (cascade.curvature && !s.curvature) || (oriented && !s.orientation))
            return *reference_;
        int m = cascade.metric >= 0 && cascade.metric < 3 ? cascade.metric : 0;
        if (oriented && keep_) measure_oriented_once(m);
        if (oriented && figures_.device[kOrientedLines + m].per_update + figures_.reference[kOrientedLines + m].per_update > 0)
            m += kOrientedLines;  // else not measured: the round line stands in
        // Expected vertex updates: pi c ln(L / l) per used vertex on the plane, this share's part.
        double used = 0;
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) used += mesh.used[v];
        const double updates = used * 3.14159265358979 * cascade.c * std::log(cascade.L / cascade.l) / double(share.count);
        return figures_.device[m].seconds(updates) <= figures_.reference[m].seconds(updates) ? *device_ : *reference_;
    }

    // An oriented line is probed at the first oriented job of its metric, not with the round ones:
    // most runs have none, and its probe would double a machine's first context.
    void measure_oriented_once(int metric) {
        std::lock_guard<std::mutex> lock(mutex_);
        const int o = kOrientedLines + metric;
        if (tried_[metric] || figures_.device[o].per_update + figures_.reference[o].per_update > 0) return;
        tried_[metric] = true;
        const auto lines = measure_oriented(*device_, *reference_, metric);
        figures_.device[o] = lines.first;
        figures_.reference[o] = lines.second;
        keep_(figures_);
    }

    std::unique_ptr<Engine> device_, reference_;
    SpeedFigures figures_;
    std::function<void(const SpeedFigures&)> keep_;
    std::mutex mutex_;
    bool tried_[3] = {false, false, false};
};

// Figures of the pairs known to this process, by key: once per process as well, for when the
// cache folder is off or not writable.
std::mutex known_mutex;
std::map<std::string, SpeedFigures> known_figures;

}  // namespace

SpeedFigures measure_speed(Engine& device, Engine& reference) {
    SpeedFigures f;
    const MeshData small = make_icosphere(1.0, 3), large = make_icosphere(1.0, 5);  // 642 and 10,242 vertices
    for (int m = 0; m < 3; ++m) {
        const Cascade cs = probe_cascade(small, m), cl = probe_cascade(large, m);
        f.device[m] = fit(warm_run(device, small, cs), warm_run(device, large, cl));
        f.reference[m] = fit(warm_run(reference, small, cs), warm_run(reference, large, cl));
    }
    f.source = "measured now";
    return f;
}

std::pair<SpeedLine, SpeedLine> measure_oriented(Engine& device, Engine& reference, int metric) {
    const MeshData small = make_icosphere(1.0, 3), large = make_icosphere(1.0, 5);
    Cascade cs = probe_cascade(small, metric), cl = probe_cascade(large, metric);
    if (!device.supports(cs).orientation) return {};  // left at zero: such jobs go to the reference
    // Their fronts reach 2 L: a shorter L keeps the probe to about the round one's time.
    cs.L = 0.06 * small.report.bbox_diagonal;
    cl.L = 0.06 * large.report.bbox_diagonal;
    const auto along = [](const MeshData& mesh) { return make_orientation(mesh, {}, {{0.0, 1.0, 0.0}}, 4.0); };
    const auto os = along(small), ol = along(large);
    return {fit(warm_run(device, small, cs, os.get()), warm_run(device, large, cl, ol.get())),
            fit(warm_run(reference, small, cs, os.get()), warm_run(reference, large, cl, ol.get()))};
}

namespace {

// The figures kept under `key` (in this process, else in the file at `path`), measured now where
// neither has them.
SpeedFigures cached_speed_at(Engine& device, Engine& reference, const std::string& key, const std::string& path) {
    std::lock_guard<std::mutex> lock(known_mutex);
    if (const auto it = known_figures.find(key); it != known_figures.end()) return it->second;
    SpeedFigures f;
    if (path.empty() || !read_figures(path, key, f)) {
        f = measure_speed(device, reference);
        if (!path.empty()) {
            store_figures(path, key, f);
            f.source = "measured now, kept in " + path;
        }
    }
    known_figures[key] = f;
    return f;
}

}  // namespace

SpeedFigures cached_speed(Engine& device, Engine& reference) {
    const std::string key = cache_key(device, reference);
    return cached_speed_at(device, reference, key, cache_file(key));
}

std::unique_ptr<Engine> make_auto_engine(std::unique_ptr<Engine> device, std::unique_ptr<Engine> reference,
                                         const SpeedFigures& figures) {
    return std::make_unique<AutoEngine>(std::move(device), std::move(reference), figures);
}

std::unique_ptr<Engine> make_measuring_auto_engine(std::unique_ptr<Engine> device, std::unique_ptr<Engine> reference) {
    const std::string key = cache_key(*device, *reference), path = cache_file(key);
    const SpeedFigures figures = cached_speed_at(*device, *reference, key, path);
    auto keep = [key, path](const SpeedFigures& f) {
        std::lock_guard<std::mutex> lock(known_mutex);
        known_figures[key] = f;
        if (!path.empty()) store_figures(path, key, f);
    };
    return std::make_unique<AutoEngine>(std::move(device), std::move(reference), figures, std::move(keep));
}

std::unique_ptr<Engine> make_auto_engine(std::unique_ptr<Engine> device, int threads) {
    return make_measuring_auto_engine(std::move(device), make_reference_engine(threads));
}

}  // namespace cpc
