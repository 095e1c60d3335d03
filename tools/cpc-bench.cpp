// SPDX-License-Identifier: Apache-2.0
// cpc-bench: the standard workloads on each engine, in one process, so the
// ratios compare like with like.  Icospheres of 164k, 655k and 2.6M vertices
// (unit radius; l = 2 mean edges, L = 0.3, c = 1, log-normal sigma 0.4, disk,
// seed 1) and any mesh files given, each on two paths: the default one users
// run (fmm metric, centres on the surface) and the graph one (graph metric,
// centres at vertices); --metric and --centres name a single other path.  Each
// engine is timed on a fresh context, its first call and then warm.  A user of
// cpc.h only.
#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace {

struct Fail {
    std::string what;
};
void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Fail{cpc_last_error()};
}

// Peak resident memory since the last reset, from /proc (Linux).
void reset_peak_memory() {
    std::ofstream f("/proc/self/clear_refs");
    f << "5";
}
double status_mib(const char* field) {
    std::ifstream f("/proc/self/status");
    std::string key;
    double kib = 0;
    while (f >> key) {
        if (key == field) {
            f >> kib;
            break;
        }
        std::getline(f, key);
    }
    return kib / 1024.0;
}
double peak_memory_mib() { return status_mib("VmHWM:"); }
double current_memory_mib() { return status_mib("VmRSS:"); }

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

struct EngineSpec {
    std::string label;
    int32_t engine;
    int32_t threads;
};

// A metric and where the centres lie.
struct Path {
    std::string name;
    int32_t metric;
    int32_t centres;
};

struct Options {
    std::vector<unsigned> subdivisions = {7, 8, 9};
    std::vector<std::string> meshes;
    int repeat = 3;
    bool json = false, skip_single = false, opencl_only = false;
    std::string metric, centres;  // empty: the default and the graph paths
    double sphere_L = 0.3;
    std::vector<unsigned> block_counts;
};

// Fills `o` from the command line; returns the exit code when the program should stop.
int parse_options(int argc, char** argv, Options& o) {
    CLI::App app{"cpc-bench: synthesis time of each engine on the standard workloads"};
    app.add_option("--icospheres", o.subdivisions, "Icosphere subdivisions (7: 164k, 8: 655k, 9: 2.6M, 10: 10.5M vertices)")
        ->capture_default_str();
    app.add_option("meshes", o.meshes, "Extra mesh files (e.g. the bunny), run with l = 2 edges, L = 0.25 diagonal");
    app.add_option("--repeat", o.repeat, "Warm runs per engine, path and workload; the fastest is kept")
        ->check(CLI::Range(1, 100));
    app.add_flag("--skip-single-thread", o.skip_single, "Leave out the one-thread reference run");
    app.add_flag("--opencl-only", o.opencl_only, "Time the OpenCL engine alone (no engine ratios)");
    app.add_option("--metric", o.metric, "One path only, with this metric: graph, fmm or euclidean")
        ->check(CLI::IsMember({"graph", "fmm", "euclidean"}));
    app.add_option("--centres", o.centres, "One path only, with centres at vertices or on the surface")
        ->check(CLI::IsMember({"vertex", "surface"}));
    app.add_flag("--json", o.json, "Machine-readable results on stdout");
    app.add_option("--L", o.sphere_L, "Largest scale on the icospheres (unit radius)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--blocks", o.block_counts,
                   "Also cut each workload into this many blocks (several counts: e.g. 2 4 16 64) with a halo of "
                   "the patterns' reach, and report what the largest block holds: a rank's share of the mesh")
        ->check(CLI::Range(1, 4096));
    app.set_version_flag("--version", std::string("cpc-bench ") + cpc_version_string());
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);  // 0 for --help and --version
    }
    return -1;
}

std::vector<Path> paths_of(const Options& o) {
    if (o.metric.empty() && o.centres.empty())
        return {{"default", CPC_METRIC_FMM, CPC_CENTRES_SURFACE}, {"graph", CPC_METRIC_GRAPH, CPC_CENTRES_VERTEX}};
    // One named path; what is not named is the default path's.
    const std::string metric = o.metric.empty() ? "fmm" : o.metric, centres = o.centres.empty() ? "surface" : o.centres;
    return {{metric + "-" + centres,
             metric == "graph" ? CPC_METRIC_GRAPH : metric == "fmm" ? CPC_METRIC_FMM : CPC_METRIC_EUCLIDEAN,
             centres == "vertex" ? CPC_CENTRES_VERTEX : CPC_CENTRES_SURFACE}};
}

std::vector<EngineSpec> engines_of(const Options& o) {
    const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<EngineSpec> engines;
    if (!o.skip_single && !o.opencl_only) engines.push_back({"reference-1", CPC_ENGINE_REFERENCE, 1});
    if (!o.opencl_only) engines.push_back({"reference-" + std::to_string(hw), CPC_ENGINE_REFERENCE, hw});
    engines.push_back({"opencl", CPC_ENGINE_OPENCL, 0});
    return engines;
}

cpc_context make_context(const EngineSpec& e, std::string* description = nullptr) {
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.engine = e.engine;
    o.threads = e.threads;
    cpc_context ctx = nullptr;
    check(cpc_context_create(&o, &ctx));
    if (description) {
        const char* text = "";
        cpc_context_describe(ctx, &text);
        *description = text;
    }
    return ctx;
}

// The mesh a workload runs on and what building it cost.
struct Workload {
    std::string name;
    unsigned subdivisions;  // icosphere, or a file when name is a path
    bool sphere;
};

struct LoadedMesh {
    cpc_mesh mesh = nullptr;
    cpc_mesh_info info{};
    double building_mib = 0, held_mib = 0, base_mib = 0;
};

LoadedMesh load(cpc_context loader, const Workload& w) {
    LoadedMesh m;
    reset_peak_memory();
    m.base_mib = peak_memory_mib();
    if (w.sphere)
        check(cpc_mesh_create_icosphere(loader, 1.0, w.subdivisions, &m.mesh));
    else
        check(cpc_mesh_load(loader, w.name.c_str(), &m.mesh));
    cpc_mesh_info_init(&m.info);
    check(cpc_mesh_get_info(m.mesh, &m.info));
    m.building_mib = peak_memory_mib() - m.base_mib;  // building it, at its peak
    m.held_mib = current_memory_mib();                // before any synthesis
    return m;
}

// What one cpc_field_synthesize cost: wall clock; the process's CPU time, every thread's (the
// calls run one at a time), which a loaded machine's waits leave out, and the part of it spent in
// the kernel (mostly faulting in and zeroing fresh memory, whose cost varies with the machine's
// free memory, not with the library); and its minor page faults, the fresh memory it touched.
struct CallCost {
    double seconds = 0, cpu_seconds = 0, system_seconds = 0;
    long minor_faults = 0;
};

// One engine on one path: the first call on a fresh context, then the best of `repeat` warm ones.
struct Timing {
    cpc_field_report warm{};   // the fastest warm run's report
    double warm_seconds = 1e300;  // its cpc_field_synthesize, wall clock
    double first_seconds = 0;     // the first cpc_field_synthesize on a fresh context, wall clock
    double first_upload = 0, context_seconds = 0, peak_mib = 0;
    double first_sampling = 0, first_fronts = 0;  // the first call's other parts: where it pays for fresh memory
    CallCost first_cost, warm_cost;               // the first call's and the fastest warm one's
};

double seconds_of(const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); }
double cpu_seconds(const rusage& u) { return seconds_of(u.ru_utime) + seconds_of(u.ru_stime); }

CallCost timed_synthesis(cpc_context ctx, cpc_mesh mesh, const cpc_params& p, cpc_field_report& report, double& peak) {
    reset_peak_memory();
    cpc_field field = nullptr;
    rusage before{}, after{};
    getrusage(RUSAGE_SELF, &before);
    const auto t0 = std::chrono::steady_clock::now();
    check(cpc_field_synthesize(ctx, mesh, &p, &field));
    CallCost cost;
    cost.seconds = seconds_since(t0);
    getrusage(RUSAGE_SELF, &after);
    cost.cpu_seconds = cpu_seconds(after) - cpu_seconds(before);
    cost.system_seconds = seconds_of(after.ru_stime) - seconds_of(before.ru_stime);
    cost.minor_faults = after.ru_minflt - before.ru_minflt;
    peak = std::max(peak, peak_memory_mib());
    cpc_field_report_init(&report);
    check(cpc_field_get_report(field, &report));
    cpc_field_destroy(&field);
    return cost;
}

Timing time_engine(const EngineSpec& e, cpc_mesh mesh, const cpc_params& p, int repeat) {
    Timing t;
    const auto t0 = std::chrono::steady_clock::now();
    cpc_context ctx = make_context(e);
    t.context_seconds = seconds_since(t0);
    cpc_field_report first;
    t.first_cost = timed_synthesis(ctx, mesh, p, first, t.peak_mib);
    t.first_seconds = t.first_cost.seconds;
    t.first_upload = first.seconds_upload;
    t.first_sampling = first.seconds_sampling;
    t.first_fronts = first.seconds_fronts;
    for (int r = 0; r < repeat; ++r) {
        cpc_field_report rep;
        const CallCost c = timed_synthesis(ctx, mesh, p, rep, t.peak_mib);
        if (c.seconds < t.warm_seconds) t.warm_seconds = c.seconds, t.warm = rep, t.warm_cost = c;
    }
    cpc_context_destroy(&ctx);
    return t;
}

nlohmann::json timing_json(const Timing& t, const LoadedMesh& m) {
    const cpc_field_report& rep = t.warm;
    // What a synthesis needs beyond the mesh: its field, the engine's buffers and scratch.
    const double extra = std::max(0.0, t.peak_mib - m.held_mib) * 1048576.0;
    return {{"seconds",
             {{"synthesis", rep.seconds_synthesis},
              {"warm_call", t.warm_seconds},
              {"first_call", t.first_seconds},
              {"context", t.context_seconds},
              {"upload", rep.seconds_upload},
              {"first_upload", t.first_upload},
              {"first_sampling", t.first_sampling},
              {"first_fronts", t.first_fronts},
              {"sampling", rep.seconds_sampling},
              {"fronts", rep.seconds_fronts},
              {"readback", rep.seconds_readback},
              {"first_call_cpu", t.first_cost.cpu_seconds},
              {"warm_call_cpu", t.warm_cost.cpu_seconds},
              {"first_call_system", t.first_cost.system_seconds},
              {"warm_call_system", t.warm_cost.system_seconds}}},
            {"first_vs_warm", t.first_seconds / t.warm_seconds},
            {"first_vs_warm_cpu", t.first_cost.cpu_seconds / t.warm_cost.cpu_seconds},
            {"minor_faults", {{"first_call", t.first_cost.minor_faults}, {"warm_call", t.warm_cost.minor_faults}}},
            {"engine_used", rep.engine ? rep.engine : ""},
            {"multipliers", rep.multipliers},
            {"vertex_updates", rep.vertex_updates},
            {"updates_per_second", double(rep.vertex_updates) / rep.seconds_synthesis},
            {"peak_memory_mib", t.peak_mib},
            {"peak_memory_above_start_mib", t.peak_mib - m.base_mib},
            {"synthesis_bytes_per_vertex", extra / double(m.info.vertex_count)},
            {"synthesis_bytes_per_multiplier", extra / double(rep.multipliers)}};
}

void print_path_header(const Path& path) {
    std::printf("  %s path\n  %-14s %10s %10s %8s %10s %10s %10s %10s %10s %12s %9s %9s %9s %9s %9s %9s\n",
                path.name.c_str(), "engine", "warm call", "1st call", "1st/warm", "upload 1st", "fronts 1st", "sampling",
                "fronts", "readback", "updates/s", "peak MiB", "cpu 1st/w", "sys 1st", "sys warm", "flt 1st", "flt warm");
}

void print_timing(const std::string& label, const Timing& t) {
    const cpc_field_report& rep = t.warm;
    std::printf("  %-14s %10.4f %10.4f %8.2f %10.4f %10.4f %10.4f %10.4f %10.4f %12.3g %9.0f %9.2f %9.4f %9.4f %9ld %9ld\n",
                label.c_str(), t.warm_seconds, t.first_seconds, t.first_seconds / t.warm_seconds, t.first_upload,
                t.first_fronts, rep.seconds_sampling, rep.seconds_fronts, rep.seconds_readback,
                double(rep.vertex_updates) / rep.seconds_synthesis, t.peak_mib,
                t.first_cost.cpu_seconds / t.warm_cost.cpu_seconds, t.first_cost.system_seconds,
                t.warm_cost.system_seconds, t.first_cost.minor_faults, t.warm_cost.minor_faults);
}

// Every engine on one path of one workload; `timings` gets one per engine.
nlohmann::json run_path(const Options& o, const std::vector<EngineSpec>& engines, const Path& path, const Workload& w,
                        const LoadedMesh& m, std::vector<Timing>& timings) {
    cpc_params p;
    cpc_params_init(&p);
    if (w.sphere) p.L = o.sphere_L, p.L_unit = CPC_UNIT_ABSOLUTE;
    p.metric = path.metric;
    p.centres = path.centres;
    nlohmann::json out;
    if (!o.json) print_path_header(path);
    timings.clear();
    for (const EngineSpec& e : engines) {
        timings.push_back(time_engine(e, m.mesh, p, o.repeat));
        out["engines"][e.label] = timing_json(timings.back(), m);
        if (!o.json) print_timing(e.label, timings.back());
    }
    const Timing& ocl = timings.back();
    for (size_t e = 0; e + 1 < engines.size(); ++e) {
        const double warm = timings[e].warm_seconds / ocl.warm_seconds, first = timings[e].first_seconds / ocl.first_seconds;
        out["ratios"]["opencl_vs_" + engines[e].label] = warm;
        out["ratios"]["opencl_vs_" + engines[e].label + "_first_call"] = first;
        if (!o.json)
            std::printf("  opencl is %.2fx faster than %s warm, %.2fx on a first call\n", warm, engines[e].label.c_str(),
                        first);
    }
    return out;
}

// How each path compares with the first, engine by engine, warm and first call.
void compare_paths(const Options& o, const std::vector<EngineSpec>& engines, const std::vector<Path>& paths,
                   const std::vector<std::vector<Timing>>& timings, nlohmann::json& row) {
    for (size_t k = 1; k < paths.size(); ++k)
        for (size_t e = 0; e < engines.size(); ++e) {
            const double warm = timings[0][e].warm_seconds / timings[k][e].warm_seconds;
            const double first = timings[0][e].first_seconds / timings[k][e].first_seconds;
            const double fronts = timings[0][e].warm.seconds_fronts / timings[k][e].warm.seconds_fronts;
            row["ratios"][paths[0].name + "_vs_" + paths[k].name][engines[e].label] = {
                {"warm", warm}, {"first_call", first}, {"fronts", fronts}};
            if (!o.json)
                std::printf("  %s: the %s path takes %.2fx the %s path's time warm, %.2fx on a first call "
                            "(fronts %.2fx)\n",
                            engines[e].label.c_str(), paths[0].name.c_str(), warm, paths[k].name.c_str(), first,
                            fronts);
        }
}

// How time grows from the previous sphere, on the first path.
struct Previous {
    std::string name;
    double vertices = 0, updates = 0;
    std::vector<double> seconds;
};

void report_scaling(const Options& o, const std::vector<EngineSpec>& engines, const std::vector<Timing>& first_path,
                    const LoadedMesh& m, const Previous& previous, nlohmann::json& row) {
    const double updates = double(first_path.back().warm.vertex_updates);
    const double vertices = double(m.info.vertex_count) / previous.vertices, work = updates / previous.updates;
    row["scaling"] = {{"versus", previous.name}, {"vertices", vertices}, {"vertex_updates", work}};
    for (size_t e = 0; e < engines.size(); ++e) {
        const double time = first_path[e].warm_seconds / previous.seconds[e];
        row["scaling"]["seconds_" + engines[e].label] = time;
        if (!o.json)
            std::printf("  %s takes %.2fx the %s time, for %.2fx its vertices and %.2fx its vertex updates (%.2fx "
                        "the time per update)\n",
                        engines[e].label.c_str(), time, previous.name.c_str(), vertices, work, time / work);
    }
}

// What the largest block holds when the mesh is cut with a halo of the patterns' reach.
nlohmann::json report_blocks(const Options& o, const LoadedMesh& m, const cpc_params& p) {
    nlohmann::json out = nlohmann::json::array();
    double reach = 0;
    check(cpc_params_get_reach(&p, m.mesh, &reach));
    if (!o.json)
        std::printf("  blocks with a halo of the reach %.4g: %6s %14s %10s %16s\n", reach, "count", "largest block",
                    "of whole", "most halo sent");
    for (unsigned count : o.block_counts) {
        size_t held = 0, sent = 0;
        for (unsigned b = 0; b < count; ++b) {
            cpc_block_desc d;
            cpc_block_desc_init(&d);
            d.index = b;
            d.count = count;
            d.halo = reach;
            cpc_mesh block = nullptr;
            check(cpc_mesh_create_block(m.mesh, &d, &block));
            cpc_block_info bi;
            cpc_block_info_init(&bi);
            check(cpc_mesh_get_block_info(block, &bi));
            held = std::max(held, bi.owned_vertex_count + bi.halo_vertex_count);
            sent = std::max(sent, bi.halo_vertex_count);
            cpc_mesh_destroy(&block);
        }
        out.push_back({{"count", count}, {"halo", reach}, {"largest_block_vertices", held}, {"most_halo_vertices", sent}});
        if (!o.json)
            std::printf("  %40u %14zu %9.1f%% %16zu\n", count, held, 100.0 * double(held) / double(m.info.vertex_count),
                        sent);
    }
    return out;
}

// One workload on every path and engine; `previous` carries the last sphere's figures.
nlohmann::json run_workload(const Options& o, const std::vector<EngineSpec>& engines, const std::vector<Path>& paths,
                            cpc_context loader, const Workload& w, Previous& previous) {
    const LoadedMesh m = load(loader, w);
    nlohmann::json row = {{"workload", w.name},
                          {"vertices", m.info.vertex_count},
                          {"mesh_peak_memory_mib", m.building_mib},
                          {"mesh_bytes_per_vertex", m.building_mib * 1048576.0 / double(m.info.vertex_count)}};
    if (!o.json)
        std::printf("\n%s: %zu vertices, building the mesh peaked at %.0f MiB (%.0f bytes/vertex)\n", w.name.c_str(),
                    m.info.vertex_count, m.building_mib, m.building_mib * 1048576.0 / double(m.info.vertex_count));
    std::vector<std::vector<Timing>> timings(paths.size());
    for (size_t k = 0; k < paths.size(); ++k) {
        row["paths"][paths[k].name] = run_path(o, engines, paths[k], w, m, timings[k]);
        if (k == 0) row["engines"] = row["paths"][paths[k].name]["engines"];  // the first path's, as before
    }
    compare_paths(o, engines, paths, timings, row);
    if (w.sphere && !previous.name.empty()) report_scaling(o, engines, timings[0], m, previous, row);
    if (w.sphere) {
        previous = {w.name, double(m.info.vertex_count), double(timings[0].back().warm.vertex_updates), {}};
        for (const Timing& t : timings[0]) previous.seconds.push_back(t.warm_seconds);
    }
    if (!o.block_counts.empty()) {
        cpc_params p;
        cpc_params_init(&p);
        if (w.sphere) p.L = o.sphere_L, p.L_unit = CPC_UNIT_ABSOLUTE;
        row["blocks"] = report_blocks(o, m, p);
    }
    cpc_mesh mesh = m.mesh;
    cpc_mesh_destroy(&mesh);
    return row;
}

}  // namespace

int main(int argc, char** argv) {
    // Large buffers straight from mmap, whatever ran before: otherwise glibc raises its mmap
    // threshold when the first engine frees its buffers, and the next engine's scratch lands in
    // the recycled heap (the OpenCL fronts ran 40% slower after the reference than alone).
    // Each engine is then timed as it runs in a process of its own, as cpc-bake does.
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    Options o;
    const int stop = parse_options(argc, argv, o);
    if (stop >= 0) return stop;
    const std::vector<EngineSpec> engines = engines_of(o);
    const std::vector<Path> paths = paths_of(o);
    std::vector<Workload> workloads;
    for (unsigned s : o.subdivisions) workloads.push_back({"icosphere-" + std::to_string(s), s, true});
    for (const std::string& path : o.meshes) workloads.push_back({path, 0, false});
    try {
        // The OpenCL engine's device, and a context to build the meshes with; each timed run gets its own.
        std::string opencl_device;
        cpc_context probe = make_context(engines.back(), &opencl_device);
        cpc_context_destroy(&probe);
        cpc_context loader = make_context({"loader", CPC_ENGINE_REFERENCE, 1});
        if (!o.json) std::printf("OpenCL engine: %s\n", opencl_device.c_str());
        nlohmann::json results = nlohmann::json::array();
        Previous previous;
        for (const Workload& w : workloads) results.push_back(run_workload(o, engines, paths, loader, w, previous));
        cpc_context_destroy(&loader);
        if (o.json) std::cout << nlohmann::json{{"opencl_device", opencl_device}, {"workloads", results}}.dump(2) << "\n";
    } catch (const Fail& f) {
        std::fprintf(stderr, "cpc-bench: %s\n", f.what.c_str());
        return 1;
    }
    return 0;
}
