// cpc-bake: paints a compound Poisson cascade texture on a mesh and writes it
// as a PLY with per-vertex q, lnq and colours.  A user of the public C API
// only (cpc.h); every model parameter is a flag.
#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>

#include <unistd.h>

namespace {

// Exit codes, stable for scripts.
enum Exit { kOk = 0, kFailure = 1, kUsage = 2, kInput = 3, kOutput = 4, kCancelled = 5 };

int exit_code_for(cpc_result r) {
    switch (r) {
        case CPC_ERROR_FILE_NOT_FOUND:
        case CPC_ERROR_FILE_READ:
        case CPC_ERROR_FILE_FORMAT:
        case CPC_ERROR_EMPTY_MESH:
        case CPC_ERROR_NONFINITE_VALUE:
        case CPC_ERROR_INDEX_OUT_OF_RANGE: return kInput;
        case CPC_ERROR_FILE_WRITE: return kOutput;
        case CPC_ERROR_INVALID_PARAMETER:
        case CPC_ERROR_TOO_MUCH_WORK: return kUsage;
        case CPC_ERROR_CANCELLED: return kCancelled;
        default: return kFailure;
    }
}

struct Failure {
    cpc_result code;
    std::string message;
};

void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Failure{r, cpc_last_error()};
}

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int draw_progress(void* user, double fraction) {
    auto* last = static_cast<int*>(user);
    const int width = 40, filled = int(fraction * width + 0.5);
    const int percent = int(fraction * 100 + 0.5);
    if (percent == *last) return 0;
    *last = percent;
    std::fprintf(stderr, "\r  synthesis [%.*s%*s] %3d%%", filled, "########################################",
                 width - filled, "", percent);
    std::fflush(stderr);
    return 0;
}

template <class Map>
std::string choices(const Map& m) {
    std::string s;
    for (const auto& kv : m) s += (s.empty() ? "" : ", ") + kv.first;
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"cpc-bake: paint a multifractal compound Poisson cascade texture on a triangle mesh.\n"
                 "Writes a PLY with per-vertex float q, float lnq and uchar red green blue."};
    app.footer("Exit codes: 0 success, 1 failure, 2 bad flags or parameters, 3 unreadable or invalid mesh,\n"
               "4 output not written, 5 cancelled.");

    std::string mesh_path, output, builtin = "torus", law_name = "lognormal", pattern_name = "disk",
                metric_name = "fmm";
    double l = 0, L = 0, l_edges = 2.0, L_frac = 0.25;
    cpc_params params;
    cpc_params_init(&params);
    int threads = 0;
    bool json = false, ascii = false, quiet = false;

    app.add_option("mesh", mesh_path, "Input mesh (OBJ, PLY, OFF, STL); omitted: a built-in mesh")
        ->check(CLI::ExistingFile);
    app.add_option("-o,--output", output, "Output PLY (default: <mesh name>.cpc.ply in the current folder)");
    app.add_option("--builtin", builtin, "Built-in mesh when no MESH is given")
        ->check(CLI::IsMember({"torus", "icosphere"}))
        ->capture_default_str();
    auto* opt_l = app.add_option("--l", l, "Smallest scale l, absolute (mesh units)")->check(CLI::PositiveNumber);
    auto* opt_le = app.add_option("--l-edges", l_edges, "Smallest scale l in mean edge lengths")
                       ->check(CLI::PositiveNumber)
                       ->capture_default_str();
    auto* opt_L = app.add_option("--L", L, "Largest scale L, absolute (mesh units)")->check(CLI::PositiveNumber);
    auto* opt_Lf = app.add_option("--L-frac", L_frac, "Largest scale L as a fraction of the bounding-box diagonal")
                       ->check(CLI::PositiveNumber)
                       ->capture_default_str();
    opt_l->excludes(opt_le);
    opt_L->excludes(opt_Lf);
    app.add_option("--c", params.c, "Intensity c of the multiplier process")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    const std::map<std::string, int32_t> laws = {{"lognormal", CPC_LAW_LOGNORMAL},
                                                 {"logpoisson", CPC_LAW_LOGPOISSON},
                                                 {"gamma", CPC_LAW_GAMMA},
                                                 {"uniform", CPC_LAW_UNIFORM},
                                                 {"twopoint", CPC_LAW_TWOPOINT}};
    app.add_option("--law", law_name, "Multiplier law: " + choices(laws))
        ->check(CLI::IsMember(laws))
        ->capture_default_str();
    app.add_option("--sigma", params.sigma, "Log-normal: standard deviation of ln W")->capture_default_str();
    app.add_option("--lp-lambda", params.lp_lambda, "Log-Poisson: lambda")->capture_default_str();
    app.add_option("--lp-beta", params.lp_beta, "Log-Poisson: beta in (0,1)")->capture_default_str();
    app.add_option("--gamma-k", params.gamma_k, "Gamma: shape k")->capture_default_str();
    app.add_option("--uniform-a", params.uniform_a, "Uniform: half-width a in (0,1)")->capture_default_str();
    app.add_option("--w1", params.tp_w1, "Two-point: low value w1 < 1")->capture_default_str();
    app.add_option("--w2", params.tp_w2, "Two-point: high value w2 > 1")->capture_default_str();
    const std::map<std::string, int32_t> patterns = {{"disk", CPC_PATTERN_DISK},
                                                     {"cone", CPC_PATTERN_CONE},
                                                     {"smooth", CPC_PATTERN_SMOOTH},
                                                     {"gaussian", CPC_PATTERN_GAUSSIAN}};
    app.add_option("--pattern", pattern_name, "Pattern f(d/r): " + choices(patterns))
        ->check(CLI::IsMember(patterns))
        ->capture_default_str();
    const std::map<std::string, int32_t> metrics = {
        {"graph", CPC_METRIC_GRAPH}, {"fmm", CPC_METRIC_FMM}, {"euclidean", CPC_METRIC_EUCLIDEAN}};
    app.add_option("--metric", metric_name, "Surface distance: " + choices(metrics))
        ->check(CLI::IsMember(metrics))
        ->capture_default_str();
    std::string centres_name = "surface";
    const std::map<std::string, int32_t> centres = {{"surface", CPC_CENTRES_SURFACE}, {"vertex", CPC_CENTRES_VERTEX}};
    app.add_option("--centres", centres_name, "Multiplier centres: surface (uniform on triangles) or vertex (the seed's)")
        ->check(CLI::IsMember(centres))
        ->capture_default_str();
    app.add_option("--seed", params.seed, "Random seed")->capture_default_str();
    app.add_option("--threads", threads, "Worker threads (0 = all hardware threads)")
        ->check(CLI::Range(0, 4096))
        ->capture_default_str();
    std::string device = "auto";
    bool list_devices = false;
    app.add_option("--device", device,
                   "Engine: auto (OpenCL GPU, else OpenCL CPU, else reference), reference, or an OpenCL "
                   "device number from --list-devices")
        ->capture_default_str();
    app.add_flag("--list-devices", list_devices, "List the OpenCL devices and exit");
    app.add_flag("--json", json, "Print a machine-readable summary on stdout");
    app.add_flag("--ascii", ascii, "Write ascii PLY instead of binary little endian");
    app.add_flag("-q,--quiet", quiet, "No progress bar and no human-readable summary");
    app.set_version_flag("--version", std::string("cpc-bake ") + cpc_version_string());

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return kUsage;
    }
    if (cpc_version_number() != CPC_VERSION_NUMBER) {
        std::fprintf(stderr, "cpc-bake: built for libcpc %d but linked with %u\n", CPC_VERSION_NUMBER,
                     cpc_version_number());
        return kFailure;
    }

    if (list_devices) {
        size_t count = 0;
        cpc_device_count(&count);
        if (count == 0) std::printf("no OpenCL devices (the reference CPU engine will be used)\n");
        for (size_t i = 0; i < count; ++i) {
            cpc_device_info info;
            cpc_device_info_init(&info);
            cpc_device_get_info(i, &info);
            std::printf("%zu  %s  [%s, %s, driver %s]%s\n", i, info.name, info.platform, info.is_gpu ? "GPU" : "CPU",
                        info.driver, info.supported ? "" : "  (unsupported: lacks fp64 or 64-bit atomics)");
        }
        return kOk;
    }
    int32_t engine_kind = CPC_ENGINE_AUTO, device_index = -1;
    if (device == "reference") {
        engine_kind = CPC_ENGINE_REFERENCE;
    } else if (device != "auto") {
        char* end = nullptr;
        const long index = std::strtol(device.c_str(), &end, 10);
        if (device.empty() || *end != '\0' || index < 0 || index > 1 << 20) {
            std::fprintf(stderr, "--device: expected auto, reference or a device number, got '%s'\n", device.c_str());
            return kUsage;
        }
        engine_kind = CPC_ENGINE_OPENCL;
        device_index = int32_t(index);
    }

    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    int exit_code = kOk;
    try {
        const auto t_start = std::chrono::steady_clock::now();
        cpc_context_options copt;
        cpc_context_options_init(&copt);
        copt.threads = threads;
        copt.engine = engine_kind;
        copt.device_index = device_index;
        check(cpc_context_create(&copt, &ctx));
        const char* engine_text = "";
        check(cpc_context_describe(ctx, &engine_text));
        const double seconds_context = seconds_since(t_start);

        const auto t_load = std::chrono::steady_clock::now();
        std::string mesh_name;
        if (mesh_path.empty()) {
            mesh_name = "builtin-" + builtin;
            if (builtin == "torus")
                check(cpc_mesh_create_torus(ctx, 1.0, 0.4, 320, 128, &mesh));
            else
                check(cpc_mesh_create_icosphere(ctx, 1.0, 6, &mesh));
        } else {
            mesh_name = std::filesystem::path(mesh_path).stem().string();
            check(cpc_mesh_load(ctx, mesh_path.c_str(), &mesh));
        }
        const double seconds_load = seconds_since(t_load);
        if (output.empty()) output = mesh_name + ".cpc.ply";

        cpc_mesh_info info;
        cpc_mesh_info_init(&info);
        check(cpc_mesh_get_info(mesh, &info));

        if (opt_l->count()) {
            params.l = l;
            params.l_unit = CPC_UNIT_ABSOLUTE;
        } else {
            params.l = l_edges;
            params.l_unit = CPC_UNIT_MEAN_EDGE;
        }
        if (opt_L->count()) {
            params.L = L;
            params.L_unit = CPC_UNIT_ABSOLUTE;
        } else {
            params.L = L_frac;
            params.L_unit = CPC_UNIT_BBOX_DIAGONAL;
        }
        params.law = laws.at(law_name);
        params.pattern = patterns.at(pattern_name);
        params.metric = metrics.at(metric_name);
        params.centres = centres.at(centres_name);
        int last_percent = -1;
        const bool bar = !quiet && isatty(fileno(stderr));
        if (bar) {
            params.progress = draw_progress;
            params.progress_user = &last_percent;
        }
        const cpc_result sr = cpc_synthesize(ctx, mesh, &params, &field);
        if (bar) std::fprintf(stderr, "\n");
        check(sr);

        const auto t_write = std::chrono::steady_clock::now();
        cpc_ply_options popt;
        cpc_ply_options_init(&popt);
        popt.ascii = ascii ? 1 : 0;
        check(cpc_field_write_ply(field, output.c_str(), &popt));
        const double seconds_write = seconds_since(t_write);

        cpc_field_report rep;
        cpc_field_report_init(&rep);
        check(cpc_field_get_report(field, &rep));
        cpc_field_stats st;
        cpc_field_stats_init(&st);
        check(cpc_field_get_stats(field, CPC_QUANTITY_LNQ, &st));
        double p1 = 0, p99 = 0;
        check(cpc_field_percentile(field, CPC_QUANTITY_LNQ, 1.0, &p1));
        check(cpc_field_percentile(field, CPC_QUANTITY_LNQ, 99.0, &p99));
        const double seconds_total = seconds_since(t_start);
        const std::string out_abs = std::filesystem::absolute(output).lexically_normal().string();

        if (json) {
            nlohmann::json law = {{"name", law_name}};
            if (law_name == "lognormal") law["sigma"] = params.sigma;
            if (law_name == "logpoisson") law["lambda"] = params.lp_lambda, law["beta"] = params.lp_beta;
            if (law_name == "gamma") law["k"] = params.gamma_k;
            if (law_name == "uniform") law["a"] = params.uniform_a;
            if (law_name == "twopoint") law["w1"] = params.tp_w1, law["w2"] = params.tp_w2;
            nlohmann::json j = {
                {"version", cpc_version_string()},
                {"mesh",
                 {{"source", mesh_path.empty() ? mesh_name : mesh_path},
                  {"vertices", info.vertex_count},
                  {"triangles", info.triangle_count},
                  {"edges", info.edge_count},
                  {"boundary_edges", info.boundary_edge_count},
                  {"nonmanifold_edges", info.nonmanifold_edge_count},
                  {"isolated_vertices", info.isolated_vertex_count},
                  {"components", info.component_count},
                  {"degenerate_triangles", info.degenerate_triangle_count},
                  {"area", info.area},
                  {"mean_edge_length", info.mean_edge_length},
                  {"bbox_diagonal", info.bbox_diagonal}}},
                {"params",
                 {{"l", rep.l},
                  {"L", rep.L},
                  {"c", rep.c},
                  {"law", law},
                  {"pattern", pattern_name},
                  {"metric", metric_name},
                  {"centres", centres_name},
                  {"seed", params.seed},
                  {"engine", rep.engine},
                  {"engine_description", engine_text},
                  {"threads", rep.threads},
                  {"K", rep.K}}},
                {"counts",
                 {{"multipliers", rep.multipliers},
                  {"expected_multipliers", rep.expected_multipliers},
                  {"vertex_updates", rep.vertex_updates}}},
                {"lnq", {{"min", st.min}, {"max", st.max}, {"mean", st.mean}, {"stddev", st.stddev},
                         {"p1", p1}, {"p99", p99}}},
                {"seconds",
                 {{"context", seconds_context},
                  {"load", seconds_load},
                  {"setup", rep.seconds_setup},
                  {"synthesis", rep.seconds_synthesis},
                  {"upload", rep.seconds_upload},
                  {"sampling", rep.seconds_sampling},
                  {"fronts", rep.seconds_fronts},
                  {"readback", rep.seconds_readback},
                  {"write", seconds_write},
                  {"total", seconds_total}}},
                {"outputs", {{"ply", out_abs}}}};
            std::cout << j.dump(2) << std::endl;
        } else if (!quiet) {
            std::printf("mesh        %s: %zu vertices, %zu triangles, %zu boundary edges, %zu components\n",
                        mesh_path.empty() ? mesh_name.c_str() : mesh_path.c_str(), info.vertex_count,
                        info.triangle_count, info.boundary_edge_count, info.component_count);
            std::printf("cascade     l = %.6g, L = %.6g, c = %g, law %s, pattern %s, metric %s, seed %llu\n",
                        rep.l, rep.L, rep.c, law_name.c_str(), pattern_name.c_str(), metric_name.c_str(),
                        (unsigned long long)params.seed);
            std::printf("work        %llu multipliers (expected %.1f), %llu vertex updates\n",
                        (unsigned long long)rep.multipliers, rep.expected_multipliers,
                        (unsigned long long)rep.vertex_updates);
            std::printf("engine      %s\n", engine_text);
            std::printf("ln Q        mean %.4f, std %.4f, 1%%..99%% [%.4f, %.4f]\n", st.mean, st.stddev, p1, p99);
            std::printf("seconds     context %.3f, load %.3f, synthesis %.3f, write %.3f, total %.3f\n",
                        seconds_context, seconds_load, rep.seconds_synthesis, seconds_write, seconds_total);
            std::printf("wrote       %s\n", out_abs.c_str());
        }
    } catch (const Failure& f) {
        std::fprintf(stderr, "cpc-bake: %s\n", f.message.c_str());
        exit_code = exit_code_for(f.code);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cpc-bake: %s\n", e.what());
        exit_code = kFailure;
    }
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    return exit_code;
}
