// SPDX-License-Identifier: Apache-2.0
// cpc-bench: the standard workloads on each engine, in one process, so the
// ratios compare like with like.  Icospheres of 164k, 655k and 2.6M vertices
// (unit radius; l = 2 mean edges, L = 0.3, c = 1, log-normal sigma 0.4, disk,
// graph metric, centres at vertices, seed 1) and any mesh files given; other
// metrics and centres by flag.  A user of cpc.h only.
#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <malloc.h>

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

struct EngineSpec {
    std::string label;
    int32_t engine;
    int32_t threads;
};

}  // namespace

int main(int argc, char** argv) {
    // Large buffers straight from mmap, whatever ran before: otherwise glibc raises its mmap
    // threshold when the first engine frees its buffers, and the next engine's scratch lands in
    // the recycled heap (the OpenCL fronts ran 40% slower after the reference than alone).
    // Each engine is then timed as it runs in a process of its own, as cpc-bake does.
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    CLI::App app{"cpc-bench: synthesis time of each engine on the standard workloads"};
    std::vector<unsigned> subdivisions = {7, 8, 9};
    std::vector<std::string> meshes;
    int repeat = 3;
    bool json = false, skip_single = false, opencl_only = false;
    std::string metric = "graph", centres = "vertex";
    app.add_option("--icospheres", subdivisions, "Icosphere subdivisions (7: 164k, 8: 655k, 9: 2.6M, 10: 10.5M vertices)")
        ->capture_default_str();
    app.add_option("meshes", meshes, "Extra mesh files (e.g. the bunny), run with l = 2 edges, L = 0.25 diagonal");
    app.add_option("--repeat", repeat, "Runs per engine and workload; the fastest is kept")->check(CLI::Range(1, 100));
    app.add_flag("--skip-single-thread", skip_single, "Leave out the one-thread reference run");
    app.add_flag("--opencl-only", opencl_only, "Time the OpenCL engine alone (no ratios)");
    app.add_option("--metric", metric, "graph (the standard workloads), fmm or euclidean")
        ->check(CLI::IsMember({"graph", "fmm", "euclidean"}))
        ->capture_default_str();
    app.add_option("--centres", centres, "vertex (the standard workloads) or surface")
        ->check(CLI::IsMember({"vertex", "surface"}))
        ->capture_default_str();
    app.add_flag("--json", json, "Machine-readable results on stdout");
    double sphere_L = 0.3;
    app.add_option("--L", sphere_L, "Largest scale on the icospheres (unit radius)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    std::vector<unsigned> block_counts;
    app.add_option("--blocks", block_counts,
                   "Also cut each workload into this many blocks (several counts: e.g. 2 4 16 64) with a halo of "
                   "the patterns' reach, and report what the largest block holds: a rank's share of the mesh")
        ->check(CLI::Range(1, 4096));
    app.set_version_flag("--version", std::string("cpc-bench ") + cpc_version_string());
    CLI11_PARSE(app, argc, argv);

    const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<EngineSpec> engines;
    if (!skip_single && !opencl_only) engines.push_back({"reference-1", CPC_ENGINE_REFERENCE, 1});
    if (!opencl_only) engines.push_back({"reference-" + std::to_string(hw), CPC_ENGINE_REFERENCE, hw});
    engines.push_back({"opencl", CPC_ENGINE_OPENCL, 0});

    nlohmann::json results = nlohmann::json::array();
    try {
        std::vector<cpc_context> contexts;
        std::string opencl_device;
        for (const EngineSpec& e : engines) {
            cpc_context_options o;
            cpc_context_options_init(&o);
            o.engine = e.engine;
            o.threads = e.threads;
            cpc_context ctx = nullptr;
            check(cpc_context_create(&o, &ctx));
            contexts.push_back(ctx);
            if (e.engine == CPC_ENGINE_OPENCL) {
                const char* text = "";
                cpc_context_describe(ctx, &text);
                opencl_device = text;
            }
        }
        // Each workload's mesh exists only while it runs, so peak memory is its own.
        struct Workload {
            std::string name;
            unsigned subdivisions;  // icosphere, or a file when name is a path
            bool sphere;
        };
        std::vector<Workload> workloads;
        for (unsigned s : subdivisions) workloads.push_back({"icosphere-" + std::to_string(s), s, true});
        for (const std::string& path : meshes) workloads.push_back({path, 0, false});
        if (!json) std::printf("OpenCL engine: %s\n", opencl_device.c_str());
        // The previous sphere, for how time grows with the mesh.
        struct Previous {
            std::string name;
            double vertices = 0, updates = 0;
            std::vector<double> seconds;
        } previous;
        for (const Workload& w : workloads) {
            reset_peak_memory();
            const double base_memory = peak_memory_mib();
            cpc_mesh mesh = nullptr;
            if (w.sphere)
                check(cpc_mesh_create_icosphere(contexts[0], 1.0, w.subdivisions, &mesh));
            else
                check(cpc_mesh_load(contexts[0], w.name.c_str(), &mesh));
            cpc_mesh_info info;
            cpc_mesh_info_init(&info);
            check(cpc_mesh_get_info(mesh, &info));
            const double mesh_memory = peak_memory_mib() - base_memory;  // building it, at its peak
            const double held_memory = current_memory_mib();            // before any synthesis
            cpc_params p;
            cpc_params_init(&p);
            if (w.sphere) p.L = sphere_L, p.L_unit = CPC_UNIT_ABSOLUTE;
            p.metric = metric == "graph" ? CPC_METRIC_GRAPH : metric == "fmm" ? CPC_METRIC_FMM : CPC_METRIC_EUCLIDEAN;
            p.centres = centres == "vertex" ? CPC_CENTRES_VERTEX : CPC_CENTRES_SURFACE;
            nlohmann::json row = {{"workload", w.name},
                                  {"vertices", info.vertex_count},
                                  {"mesh_peak_memory_mib", mesh_memory},
                                  {"mesh_bytes_per_vertex", mesh_memory * 1048576.0 / double(info.vertex_count)}};
            std::vector<double> best(engines.size(), 1e300);
            double updates = 0;
            if (!json)
                std::printf("\n%s: %zu vertices, building the mesh peaked at %.0f MiB (%.0f bytes/vertex)\n"
                            "  %-14s %10s %10s %10s %10s %10s %12s %9s %8s %8s\n",
                            w.name.c_str(), info.vertex_count, mesh_memory,
                            mesh_memory * 1048576.0 / double(info.vertex_count), "engine", "synthesis", "upload 1st",
                            "sampling", "fronts", "readback", "updates/s", "peak MiB", "B/vertex", "B/mult.");
            for (size_t e = 0; e < engines.size(); ++e) {
                cpc_field_report best_report;
                cpc_field_report_init(&best_report);
                double peak = 0, first_upload = 0;
                for (int r = 0; r < repeat; ++r) {
                    reset_peak_memory();
                    cpc_field field = nullptr;
                    check(cpc_field_synthesize(contexts[e], mesh, &p, &field));
                    peak = std::max(peak, peak_memory_mib());
                    cpc_field_report rep;
                    cpc_field_report_init(&rep);
                    check(cpc_field_get_report(field, &rep));
                    cpc_field_destroy(&field);
                    if (r == 0) first_upload = rep.seconds_upload;
                    if (rep.seconds_synthesis < best[e]) best[e] = rep.seconds_synthesis, best_report = rep;
                }
                const cpc_field_report& rep = best_report;
                updates = double(rep.vertex_updates);
                // What a synthesis needs beyond the mesh: its field, the engine's buffers and scratch.
                const double extra = std::max(0.0, peak - held_memory) * 1048576.0;
                const double rate = double(rep.vertex_updates) / rep.seconds_synthesis;
                row["engines"][engines[e].label] = {{"seconds",
                                                     {{"synthesis", rep.seconds_synthesis},
                                                      {"upload", rep.seconds_upload},
                                                      {"first_upload", first_upload},
                                                      {"sampling", rep.seconds_sampling},
                                                      {"fronts", rep.seconds_fronts},
                                                      {"readback", rep.seconds_readback}}},
                                                    {"multipliers", rep.multipliers},
                                                    {"vertex_updates", rep.vertex_updates},
                                                    {"updates_per_second", rate},
                                                    {"peak_memory_mib", peak},
                                                    {"peak_memory_above_start_mib", peak - base_memory},
                                                    {"synthesis_bytes_per_vertex", extra / double(info.vertex_count)},
                                                    {"synthesis_bytes_per_multiplier", extra / double(rep.multipliers)}};
                if (!json)
                    std::printf("  %-14s %10.4f %10.4f %10.4f %10.4f %10.4f %12.3g %9.0f %8.0f %8.0f\n",
                                engines[e].label.c_str(), rep.seconds_synthesis, first_upload, rep.seconds_sampling,
                                rep.seconds_fronts, rep.seconds_readback, rate, peak,
                                extra / double(info.vertex_count), extra / double(rep.multipliers));
            }
            const double ocl = best.back();
            for (size_t e = 0; e + 1 < engines.size(); ++e) {
                row["ratios"]["opencl_vs_" + engines[e].label] = best[e] / ocl;
                if (!json) std::printf("  opencl is %.2fx faster than %s\n", best[e] / ocl, engines[e].label.c_str());
            }
            if (w.sphere && !previous.name.empty()) {
                const double vertices = double(info.vertex_count) / previous.vertices, work = updates / previous.updates;
                row["scaling"] = {{"versus", previous.name}, {"vertices", vertices}, {"vertex_updates", work}};
                for (size_t e = 0; e < engines.size(); ++e) {
                    const double time = best[e] / previous.seconds[e];
                    row["scaling"]["seconds_" + engines[e].label] = time;
                    if (!json)
                        std::printf("  %s takes %.2fx the %s time, for %.2fx its vertices and %.2fx its vertex "
                                    "updates (%.2fx the time per update)\n",
                                    engines[e].label.c_str(), time, previous.name.c_str(), vertices, work, time / work);
                }
            }
            if (w.sphere) previous = {w.name, double(info.vertex_count), updates, best};
            if (!block_counts.empty()) {
                double reach = 0;
                check(cpc_params_get_reach(&p, mesh, &reach));
                if (!json)
                    std::printf("  blocks with a halo of the reach %.4g: %6s %14s %10s %16s\n", reach, "count",
                                "largest block", "of whole", "most halo sent");
                for (unsigned count : block_counts) {
                    size_t held = 0, sent = 0;
                    for (unsigned b = 0; b < count; ++b) {
                        cpc_block_desc d;
                        cpc_block_desc_init(&d);
                        d.index = b;
                        d.count = count;
                        d.halo = reach;
                        cpc_mesh block = nullptr;
                        check(cpc_mesh_create_block(mesh, &d, &block));
                        cpc_block_info bi;
                        cpc_block_info_init(&bi);
                        check(cpc_mesh_get_block_info(block, &bi));
                        held = std::max(held, bi.owned_vertex_count + bi.halo_vertex_count);
                        sent = std::max(sent, bi.halo_vertex_count);
                        cpc_mesh_destroy(&block);
                    }
                    row["blocks"].push_back({{"count", count},
                                             {"halo", reach},
                                             {"largest_block_vertices", held},
                                             {"most_halo_vertices", sent}});
                    if (!json)
                        std::printf("  %40u %14zu %9.1f%% %16zu\n", count, held,
                                    100.0 * double(held) / double(info.vertex_count), sent);
                }
            }
            results.push_back(row);
            cpc_mesh_destroy(&mesh);
        }
        for (cpc_context& c : contexts) cpc_context_destroy(&c);
        if (json) std::cout << nlohmann::json{{"opencl_device", opencl_device}, {"workloads", results}}.dump(2) << "\n";
    } catch (const Fail& f) {
        std::fprintf(stderr, "cpc-bench: %s\n", f.what.c_str());
        return 1;
    }
    return 0;
}
