// SPDX-License-Identifier: Apache-2.0
// cpc-bake's run, shared with cpc-bake-mpi: paints a compound Poisson cascade
// texture on a mesh and writes it as a PLY with per-vertex q, lnq and colours,
// and on request as an EXR texture atlas with the mesh's OBJ + MTL and a PNG
// preview.  A user of the public C API only (cpc.h); every model parameter is a flag.
#include "bake_run.hpp"

#include <cpc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <csignal>
#include <cstdarg>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "bake_outputs.hpp"
#include "bake_report.hpp"
#include "model_flags.hpp"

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
        case CPC_ERROR_NO_DEVICE:  // --device names one that is not there
        case CPC_ERROR_TOO_MUCH_WORK: return kUsage;
        case CPC_ERROR_CANCELLED: return kCancelled;
        default: return kFailure;
    }
}

struct Failure {
    cpc_result code;
    std::string message;
};

const char* kProgram = "cpc-bake";  // the strategy's program, set as the run starts

// A message on stderr, prefixed with the program's name.
void say(const char* format, ...) {
    std::va_list args;
    va_start(args, format);
    std::fprintf(stderr, "%s: ", kProgram);
    std::vfprintf(stderr, format, args);
    std::fputc('\n', stderr);
    va_end(args);
}

struct Done {};  // nothing more for this process to do

void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Failure{r, cpc_last_error()};
}

using bake_report::atlas_warnings;

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The long phases' progress: a bar on a terminal; elsewhere a line every few seconds once a
// phase has run that long (every second from its start with --progress).  Also how a signal
// reaches the library: the callback asks it to stop.
struct Progress {
    bool bar = false, lines = false, eager = false;
    const char* phase = "";
    int last_percent = -1;
    std::chrono::steady_clock::time_point start, last_line;

    void begin(const char* name) {
        phase = name;
        last_percent = -1;
        start = last_line = std::chrono::steady_clock::now();
    }
    void end() {
        if (bar && last_percent >= 0) std::fprintf(stderr, "\n");
        last_percent = -1;
    }
};

int report_progress(void* user, double fraction) {
    if (bake_outputs::interrupted()) return 1;
    auto* p = static_cast<Progress*>(user);
    const int percent = int(fraction * 100 + 0.5);
    if (p->bar && percent != p->last_percent) {
        const int width = 40, filled = int(fraction * width + 0.5);
        std::fprintf(stderr, "\r  %-9s [%.*s%*s] %3d%%", p->phase, filled, "########################################",
                     width - filled, "", percent);
        std::fflush(stderr);
    } else if (p->lines) {
        const auto now = std::chrono::steady_clock::now();
        const double since = std::chrono::duration<double>(now - p->last_line).count();
        if (since >= (p->eager ? 1.0 : 5.0) || (p->eager && p->last_percent < 0)) {
            p->last_line = now;
            std::fprintf(stderr, "%s: %s %d%% (%.0f s)\n", kProgram, p->phase, percent,
                         std::chrono::duration<double>(now - p->start).count());
            std::fflush(stderr);
        }
    }
    p->last_percent = percent;
    return 0;
}

// The library writes each output into its staging folder; its messages then name the
// user's paths, and a staging failure is a write failure.
class Staged {
public:
    explicit Staged(bake_outputs::OutputSet& set) : set_(set) {}
    std::string path(const std::string& target) {
        try {
            const std::string staged = set_.stage(target);
            names_.emplace_back(std::filesystem::path(staged).parent_path().string() + "/",
                                std::filesystem::path(target).has_parent_path()
                                    ? std::filesystem::path(target).parent_path().string() + "/"
                                    : std::string());
            return staged;
        } catch (const std::runtime_error& e) {
            throw Failure{CPC_ERROR_FILE_WRITE, e.what()};
        }
    }
    void check(cpc_result r) {
        if (r == CPC_SUCCESS) return;
        std::string message = cpc_last_error();
        for (const auto& [from, to] : names_)
            for (size_t at; (at = message.find(from)) != std::string::npos;) message.replace(at, from.size(), to);
        throw Failure{r, message};
    }
    void text(const std::string& target, const std::string& content) {
        const std::string staged = path(target);
        try {
            bake_outputs::write_text_file(staged, content);
        } catch (const std::runtime_error&) {
            throw Failure{CPC_ERROR_FILE_WRITE, "cannot write '" + target + "': " + std::strerror(errno)};
        }
    }
    void commit() {
        try {
            set_.commit();
        } catch (const std::runtime_error& e) {
            throw Failure{CPC_ERROR_FILE_WRITE, e.what()};
        }
    }

private:
    bake_outputs::OutputSet& set_;
    std::vector<std::pair<std::string, std::string>> names_;  // staging folder, the user's folder
};

// `-o -`: the PLY's temporary file, and its copy to standard output; failures are write failures.
std::string stream_path(bake_outputs::StreamedOutput& streamed) {
    try {
        return streamed.stage("stdout.ply");
    } catch (const std::runtime_error& e) {
        throw Failure{CPC_ERROR_FILE_WRITE, e.what()};
    }
}
void send(bake_outputs::StreamedOutput& streamed) {
    try {
        streamed.send();
    } catch (const std::runtime_error& e) {
        throw Failure{CPC_ERROR_FILE_WRITE, e.what()};
    }
}

// Between phases that cannot stop halfway: a signal ends the run here.
void cancel_point() {
    if (bake_outputs::interrupted()) throw Failure{CPC_ERROR_CANCELLED, ""};
}

// "a:b::c" split at each separator: {"a", "b", "", "c"}.
std::vector<std::string> split(const std::string& text, char separator) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (;;) {
        const size_t at = text.find(separator, start);
        parts.push_back(text.substr(start, at == std::string::npos ? std::string::npos : at - start));
        if (at == std::string::npos) return parts;
        start = at + 1;
    }
}

// "height:y:0.5:2", "distance:0,0,1:1:3", "property:quality:0.5:2" into a map description;
// false (with a message) when the text is not one of these.
bool parse_map(const std::string& text, cpc_map_desc& d, std::string& property, std::string& error) {
    const std::vector<std::string> parts = split(text, ':');
    cpc_map_desc_init(&d);
    auto number = [](const std::string& t, double& x) {
        char* end = nullptr;
        x = std::strtod(t.c_str(), &end);
        return !t.empty() && *end == '\0' && std::isfinite(x);
    };
    if (parts.size() != 4 || !number(parts[2], d.low) || !number(parts[3], d.high)) {
        error = "expected SOURCE:ARGUMENT:LOW:HIGH (height:y:0.5:2, distance:0,0,1:1:3, property:quality:0.5:2, "
                "curvature:mean:1:3)";
        return false;
    }
    if (parts[0] == "height") {
        d.source = CPC_MAP_HEIGHT;
        if (parts[1] != "x" && parts[1] != "y" && parts[1] != "z") {
            error = "height needs an axis x, y or z";
            return false;
        }
        d.axis = parts[1][0] - 'x';
    } else if (parts[0] == "distance") {
        d.source = CPC_MAP_DISTANCE;
        char extra = 0;
        if (std::sscanf(parts[1].c_str(), "%lf,%lf,%lf%c", &d.point[0], &d.point[1], &d.point[2], &extra) != 3) {
            error = "distance needs a point X,Y,Z";
            return false;
        }
    } else if (parts[0] == "curvature") {
        d.source = CPC_MAP_CURVATURE;
        if (parts[1] != "mean") {
            error = "curvature takes the argument mean";
            return false;
        }
    } else if (parts[0] == "property") {
        d.source = CPC_MAP_PROPERTY;
        property = parts[1];
        d.property = property.c_str();
    } else {
        error = "unknown map source '" + parts[0] + "' (height, distance, property or curvature)";
        return false;
    }
    return true;
}

// "4G", "512M", "1e9": bytes.
bool parse_bytes(const std::string& text, double& bytes) {
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    const std::string unit = end ? end : "";
    const std::map<std::string, double> units = {{"", 1.0}, {"K", 1024.0}, {"M", 1048576.0},
                                                 {"G", 1073741824.0}, {"T", 1099511627776.0}};
    const auto it = units.find(unit);
    if (text.empty() || it == units.end() || !(value > 0) || !std::isfinite(value)) return false;
    bytes = value * it->second;
    return true;
}

std::string bytes_text(double bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f GiB", bytes / 1073741824.0);
    return text;
}

// What the atlas and the preview hold at their peak, as the library estimates them
// (cpc_atlas_options.max_memory, cpc_preview_options.max_memory): 32 bytes per atlas texel
// (texel map 17, baked image 5, EXR rows), 5 more per extra channel's image, and 5 bytes per
// preview pixel.  Peak RSS measured 29 and 3.1 (README, "Limits").
double image_memory(int atlas_size, int channels, int view_size, int views) {
    const double texels = double(atlas_size) * atlas_size;
    return texels * (32.0 + 5.0 * (channels - 1)) + 5.0 * double(view_size) * view_size * views;
}

// Why the images (atlas_size 0: none; view_size 0: no preview) may not be made, or "";
// the limit in bytes into `limit`.
std::string check_memory(const std::string& limit_text, int atlas_size, int channels, int view_size, int views,
                         double& limit) {
    if (!parse_bytes(limit_text, limit))
        return "--max-memory: expected a size in bytes such as 4G or 512M, got '" + limit_text + "'";
    const double needed = image_memory(atlas_size, channels, view_size, views);
    if (needed <= limit) return "";
    return "the atlas and preview need about " + bytes_text(needed) + " of memory, above the limit of " +
           bytes_text(limit) + " (lower --atlas-size, --preview-size or --views, or raise --max-memory)";
}

using model_flags::kAtLeastOne;
using model_flags::kNonNegative;
using model_flags::kPositive;

constexpr const char* kSeedRange = "an integer from 0 to 18446744073709551615";

// Decimal digits only, and no more than 2^64 - 1: "-1", "1.5", "1e3" and larger
// numbers are refused rather than wrapped, rounded or saturated.
bool parse_seed(const std::string& text, uint64_t& seed, std::string& why) {
    uint64_t value = 0;
    bool ok = !text.empty();
    for (char ch : text) {
        if (ch < '0' || ch > '9') ok = false;
        if (!ok) break;
        const uint64_t digit = uint64_t(ch - '0');
        if (value > (UINT64_MAX - digit) / 10) ok = false;
        else value = value * 10 + digit;
    }
    if (!ok) {
        why = std::string("expected ") + kSeedRange + ", got '" + text + "'";
        return false;
    }
    seed = value;
    return true;
}

struct SeedError {
    std::string message;
};

// A preset's seed: a JSON integer in range (JSON gives 1.5, -1 and 1e23 as other kinds of numbers).
uint64_t seed_of_json(const nlohmann::json& j) {
    if (!j.is_number_unsigned()) throw SeedError{std::string("expected ") + kSeedRange + ", got " + j.dump()};
    return j.get<uint64_t>();
}

using model_flags::choices;

}  // namespace

namespace bake_run {

cpc_result LocalSynthesis::synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int channels,
                                      double correlation, cpc_field fields[3], std::string& failure) {
    const cpc_result r = channels == 3 ? cpc_field_synthesize_channels(context, mesh, params, correlation, 3, fields)
                                       : cpc_field_synthesize(context, mesh, params, &fields[0]);
    if (r != CPC_SUCCESS) failure = cpc_last_error();
    return r;
}

int run(int argc, char** argv, SynthesisStrategy& strategy) {
    kProgram = strategy.program();
    const bool root = strategy.root();
    CLI::App app{"cpc-bake: paint a multifractal compound Poisson cascade texture on a triangle mesh.\n"
                 "Writes a PLY with per-vertex float q, float lnq and uchar red green blue; with --atlas, an EXR\n"
                 "texture atlas and the mesh with its uvs (OBJ + MTL); with --preview, a PNG render."};
    app.footer("Exit codes: 0 success, 1 failure, 2 bad flags or parameters (a device that is not there, an output\n"
               "that is not a regular file or names an input, work or memory above the limits), 3 missing,\n"
               "unreadable or invalid mesh, 4 output not written, 5 cancelled (SIGINT, SIGTERM).");

    std::string mesh_path, output, builtin = "torus";
    model_flags::Model model;  // the model's flags, shared with the other tools
    cpc_params& params = model.params;
    std::string &law_name = model.law, &pattern_name = model.pattern, &metric_name = model.metric,
                &centres_name = model.centres;
    double &l = model.l, &L = model.L, &l_edges = model.l_edges, &L_frac = model.L_frac;
    int threads = 0;
    bool json = false, ascii = false, quiet = false;

    // A missing mesh is the loader's to report (exit 3, as any unreadable mesh).
    app.add_option("mesh", mesh_path, "Input mesh (OBJ, PLY, OFF, STL); omitted: a built-in mesh");
    app.add_option("-o,--output", output,
                   "Output PLY (default: <mesh name>.cpc.ply in the current folder); - writes it to standard "
                   "output, alone: the summary and --json then go to standard error");
    app.add_option("--builtin", builtin, "Built-in mesh when no MESH is given")
        ->check(CLI::IsMember({"torus", "icosphere"}))
        ->capture_default_str();
    int subdivisions = 6;
    app.add_option("--subdivisions", subdivisions, "Subdivisions of the built-in icosphere (20 * 4^n triangles)")
        ->check(CLI::Range(0, 10))
        ->capture_default_str();
    model_flags::add_flags(app, model, model_flags::kWithEvery);
    bool curvature_density = false;
    app.add_flag("--curvature-density", curvature_density,
                 "Adapt the multiplier density to the Gaussian curvature, so geodesic balls on curved parts "
                 "cover each point as on the plane");
    std::string seed_text;  // read exactly: an integer 0..2^64-1, nothing that wraps or rounds
    auto* opt_seed =
        app.add_option("--seed", seed_text, "Random seed, an integer from 0 to 18446744073709551615")->default_str("1");
    app.add_option("--threads", threads, "Worker threads (0 = all hardware threads)")
        ->check(CLI::Range(0, 4096))
        ->capture_default_str();
    std::string device = "auto";
    bool list_devices = false;
    app.add_option("--device", device,
                   "Engine: auto (OpenCL GPU, else OpenCL CPU, else reference), reference, or OpenCL "
                   "device numbers from --list-devices (several, e.g. 0,1: one texture shared out among them)")
        ->capture_default_str();
    strategy.add_flags(app);
    app.add_flag("--list-devices", list_devices, "List the OpenCL devices and exit");

    std::map<std::string, std::string> map_specs;
    for (const char* name : {"c", "sigma", "l", "L"}) {
        const std::string what = std::string(name) == "c" ? "the intensity c" : std::string(name) == "sigma"
                                                                                      ? "the log-normal sigma"
                                                                                      : "the scale " + std::string(name);
        app.add_option(std::string("--") + name + "-map", map_specs[name],
                       "Vary " + what + " over the surface by a factor from a map: height:AXIS:LOW:HIGH, "
                       "distance:X,Y,Z:LOW:HIGH, property:NAME:LOW:HIGH (a per-vertex PLY scalar) or "
                       "curvature:mean:LOW:HIGH")
            ->group("Parameter maps");
    }

    int channels = 1;
    double correlation = 0.5;
    app.add_option("--channels", channels,
                   "1, or 3 for a colour texture: three correlated cascades baked as the EXR's R, G, B and the "
                   "preview's colours (the PLY holds the first)")
        ->check(CLI::IsMember({1, 3}))
        ->capture_default_str()
        ->group("Colour");
    app.add_option("--correlation", correlation, "Correlation of ln Q between the channels (shared multipliers)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str()
        ->group("Colour");
    std::string colour_map;
    app.add_option("--colormap", colour_map,
                   "Colours of the PLY, the EXR's rgb and the preview: flame, sea, earth, ice, grey, or a gradient "
                   "#rrggbb,#rrggbb[,...] (default flame)");
    std::string orientation_axis;
    app.add_option("--anisotropy", params.anisotropy,
                   "Oriented patterns: ellipses of the disk's area, this ratio of long to short axis (>= 1)")
        ->check(CLI::Range(1.0, 1000.0))
        ->capture_default_str()
        ->group("Orientation");
    app.add_option("--orientation-axis", orientation_axis,
                   "X,Y,Z: the direction the ellipses follow, projected on the surface (default 1,0,0)")
        ->group("Orientation");
    std::string orientation_property, orientation_curvature;
    auto* opt_op = app.add_option("--orientation-property", orientation_property,
                                  "NX,NY,NZ: per-vertex PLY properties holding the direction field (instead of an axis)")
                       ->group("Orientation");
    app.add_option("--orientation-curvature", orientation_curvature,
                   "min or max: the principal curvature directions as the field (least or most bending)")
        ->check(CLI::IsMember({"min", "max"}))
        ->excludes(opt_op)
        ->group("Orientation");

    double displace = 0;
    app.add_option("--displace", displace,
                   "Displace the vertices along their normals by this fraction of the bounding-box diagonal times "
                   "ln Q normalised to [0, 1] (the PLY, OBJ and preview show the relief)")
        ->capture_default_str();
    std::string atlas_path, preview_path, uv_name = "auto", bake_name = "vertex", exr_channels = "q";
    int atlas_size = 2048, padding = 4, gutter = 16, view_size = 512, views = 3;
    bool half = false;
    auto* atlas_group = "Texture atlas";
    app.add_option("--atlas", atlas_path,
                   "Bake the texture into an EXR atlas; also writes the mesh with its uvs beside it "
                   "(<atlas name>.obj + .mtl), and the PLY gains s, t")
        ->group(atlas_group);
    app.add_option("--atlas-size", atlas_size, "Atlas texels per side")
        ->check(CLI::Range(16, 16384))->capture_default_str()->group(atlas_group);
    const std::map<std::string, int32_t> uv_sources = {
        {"auto", CPC_UV_AUTO}, {"mesh", CPC_UV_MESH}, {"generate", CPC_UV_GENERATE}};
    app.add_option("--uv", uv_name, "UVs: auto (the mesh's, else generated charts), mesh, generate")
        ->check(CLI::IsMember(uv_sources))->capture_default_str()->group(atlas_group);
    const std::map<std::string, int32_t> bake_modes = {{"vertex", CPC_BAKE_VERTEX}, {"texel", CPC_BAKE_TEXEL}};
    app.add_option("--bake", bake_name,
                   "vertex (interpolate the vertex texture) or texel (evaluate each texel's own surface point: "
                   "detail below the triangle size)")
        ->check(CLI::IsMember(bake_modes))->capture_default_str()->group(atlas_group);
    app.add_option("--padding", padding, "Free texels between generated charts")
        ->check(CLI::Range(0, 64))->capture_default_str()->group(atlas_group);
    app.add_option("--gutter", gutter, "Texels each chart is dilated by")
        ->check(CLI::Range(0, 256))->capture_default_str()->group(atlas_group);
    app.add_option("--exr-channels", exr_channels, "Comma-separated EXR channels: q (Y), lnq, rgb")
        ->capture_default_str()->group(atlas_group);
    app.add_flag("--half", half, "16-bit half floats in the EXR instead of 32-bit")->group(atlas_group);
    app.add_option("--preview", preview_path, "Write a PNG render of the textured mesh (needs no --atlas)")
        ->group(atlas_group);
    std::string gltf_path;
    app.add_option("--gltf", gltf_path,
                   "Write binary glTF 2.0 (.glb): with --atlas or --preview the colour texture and Q embedded, "
                   "else vertex colours")
        ->group(atlas_group);
    std::string up_name;
    const std::map<std::string, int32_t> up_axes = {{"auto", CPC_UP_AUTO}, {"x", CPC_UP_X}, {"y", CPC_UP_Y}, {"z", CPC_UP_Z}};
    app.add_option("--up", up_name,
                   "The mesh's up axis in the preview: auto (a flat base, else a relief's thin axis, else y), x, y, z; "
                   "default auto for files, y for built-ins")
        ->check(CLI::IsMember(up_axes))->group(atlas_group);
    app.add_option("--preview-size", view_size, "Pixels of each preview view")
        ->check(CLI::Range(16, 8192))->capture_default_str()->group(atlas_group);
    app.add_option("--views", views, "Preview views side by side")
        ->check(CLI::Range(1, 8))->capture_default_str()->group(atlas_group);
    // Presets: every model parameter and map as JSON; flags given beside --preset win.
    std::string preset_path, save_preset_path;
    app.add_option("--preset", preset_path, "Read the model parameters from a JSON preset (flags given here win)")
        ->group("Presets");
    app.add_option("--save-preset", save_preset_path, "Write the model parameters in force as a JSON preset")
        ->group("Presets");
    bool &l_absolute = model.l_absolute, &L_absolute = model.L_absolute;
    struct PresetKey {
        const char* name;
        std::function<void(const nlohmann::json&)> load;
        std::function<nlohmann::json()> save;
    };
    auto key = [](const char* name, auto& variable) {
        return PresetKey{name, [&variable](const nlohmann::json& j) { j.get_to(variable); },
                         [&variable]() { return nlohmann::json(variable); }};
    };
    std::vector<PresetKey> preset_keys = {
        key("law", law_name), key("sigma", params.sigma), key("lp_lambda", params.lp_lambda),
        key("lp_beta", params.lp_beta), key("gamma_k", params.gamma_k), key("uniform_a", params.uniform_a),
        key("w1", params.tp_w1), key("w2", params.tp_w2), key("pattern", pattern_name), key("metric", metric_name),
        key("centres", centres_name), key("c", params.c),
        {"seed", [&](const nlohmann::json& j) { params.seed = seed_of_json(j); },
         [&]() { return nlohmann::json(params.seed); }},
        key("curvature_density", curvature_density), key("displace", displace),
        key("anisotropy", params.anisotropy), key("orientation_axis", orientation_axis),
        key("orientation_curvature", orientation_curvature), key("channels", channels),
        key("correlation", correlation), key("colormap", colour_map), key("bake", bake_name),
        key("c_map", map_specs["c"]), key("sigma_map", map_specs["sigma"]), key("l_map", map_specs["l"]),
        key("L_map", map_specs["L"]),
        {"l", [&](const nlohmann::json& j) { j.get_to(l), l_absolute = true; },
         [&]() { return l_absolute ? nlohmann::json(l) : nlohmann::json(); }},
        {"l_edges", [&](const nlohmann::json& j) { j.get_to(l_edges), l_absolute = false; },
         [&]() { return l_absolute ? nlohmann::json() : nlohmann::json(l_edges); }},
        {"L", [&](const nlohmann::json& j) { j.get_to(L), L_absolute = true; },
         [&]() { return L_absolute ? nlohmann::json(L) : nlohmann::json(); }},
        {"L_frac", [&](const nlohmann::json& j) { j.get_to(L_frac), L_absolute = false; },
         [&]() { return L_absolute ? nlohmann::json() : nlohmann::json(L_frac); }}};

    // Limits on what a run may take, checked before it starts.
    // Tighter than the library's limits (2^30, 2^31): on a 2-core CPU, fronts update about 10^6 to
    // 10^7 vertices a second and a multiplier costs a few microseconds, so these are minutes.
    double max_work = double(uint64_t(1) << 28), max_multipliers = double(uint64_t(1) << 24);
    std::string max_memory_text = "2G";
    app.add_option("--max-work", max_work, "Refuse runs expecting more vertex updates than this (raise to allow)")
        ->check(kAtLeastOne)
        ->capture_default_str()
        ->group("Limits");
    app.add_option("--max-multipliers", max_multipliers, "Refuse runs expecting more multipliers than this")
        ->check(kAtLeastOne)
        ->capture_default_str()
        ->group("Limits");
    app.add_option("--max-memory", max_memory_text,
                   "Refuse atlases and previews needing more memory than this (bytes, or with K, M, G, T)")
        ->capture_default_str()
        ->group("Limits");
    app.add_flag("--json", json, "Print a machine-readable summary on stdout");
    app.add_flag("--ascii", ascii, "Write ascii PLY instead of binary little endian");
    app.add_flag("-q,--quiet", quiet, "No progress bar and no human-readable summary");
    bool show_progress = false;
    app.add_flag("--progress", show_progress,
                 "A progress line on stderr every second when it is not a terminal (without: every five seconds "
                 "once a phase has run that long)");
    app.set_version_flag("--version", std::string(kProgram) + " " + cpc_version_string());

    // The preset first, so that the flags parsed next override it.
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        std::string path;
        if (arg == "--preset" && i + 1 < argc) path = argv[i + 1];
        if (arg.rfind("--preset=", 0) == 0) path = arg.substr(9);
        if (path.empty()) continue;
        std::error_code exists_error;
        if (!std::filesystem::is_regular_file(path, exists_error)) {
            if (std::filesystem::exists(path, exists_error))
                say("preset '%s' is not a regular file", path.c_str());
            else
                say("preset file not found: %s", path.c_str());
            return kUsage;
        }
        std::ifstream in(path);
        nlohmann::json preset;
        std::string known;
        for (const PresetKey& k : preset_keys) known += (known.empty() ? "" : ", ") + std::string(k.name);
        try {
            in >> preset;
            if (!preset.is_object()) throw std::runtime_error("not a JSON object");
            for (auto it = preset.begin(); it != preset.end(); ++it) {
                auto found = std::find_if(preset_keys.begin(), preset_keys.end(),
                                          [&](const PresetKey& k) { return it.key() == k.name; });
                if (found == preset_keys.end()) throw std::runtime_error("unknown key '" + it.key() + "' (known: " + known + ")");
                try {
                    found->load(it.value());
                } catch (const SeedError& e) {
                    throw std::runtime_error("key 'seed': " + e.message);
                } catch (const std::exception&) {
                    throw std::runtime_error("key '" + it.key() + "' has a value of the wrong type");
                }
            }
        } catch (const std::exception& e) {
            say("preset %s: %s", path.c_str(), e.what());
            return kUsage;
        }
    }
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
    if (opt_seed->count()) {
        std::string why;
        if (!parse_seed(seed_text, params.seed, why)) {
            say("--seed: %s", why.c_str());
            return kUsage;
        }
    }
    params.max_vertex_updates = uint64_t(max_work);
    params.max_multipliers = uint64_t(max_multipliers);
    const bool images = !atlas_path.empty() || !preview_path.empty();
    double max_memory = 0;
    if (const std::string why = check_memory(max_memory_text, images ? atlas_size : 0, channels,
                                             preview_path.empty() ? 0 : view_size, views, max_memory);
        !why.empty()) {
        say("%s", why.c_str());
        return kUsage;
    }
    model_flags::read_units(model);
    struct Named {
        const char* what;
        const std::string& value;
        const model_flags::Names& table;
    };
    for (const Named& n : {Named{"law", law_name, model_flags::kLaws}, Named{"pattern", pattern_name, model_flags::kPatterns},
                           Named{"metric", metric_name, model_flags::kMetrics},
                           Named{"centres", centres_name, model_flags::kCentres}, Named{"bake", bake_name, bake_modes}}) {
        if (!n.table.count(n.value)) {  // a preset's names (the flags' are checked as parsed)
            say("%s '%s' is unknown", n.what, n.value.c_str());
            return kUsage;
        }
    }
    if (channels != 1 && channels != 3) {
        say("channels must be 1 or 3");
        return kUsage;
    }
    std::string preset_text;  // written with the other outputs, all or none
    if (!save_preset_path.empty()) {
        nlohmann::json preset = nlohmann::json::object();
        for (const PresetKey& k : preset_keys) {
            const nlohmann::json value = k.save();
            if (!value.is_null() && !(value.is_string() && value.get<std::string>().empty())) preset[k.name] = value;
        }
        preset_text = preset.dump(2) + "\n";
    }
    if (cpc_version_number() != CPC_VERSION_NUMBER) {
        say("built for libcpc %d but linked with %u", CPC_VERSION_NUMBER, cpc_version_number());
        return kFailure;
    }

    if (list_devices) {
        size_t count = 0;
        cpc_device_get_count(&count);
        if (count == 0) std::printf("no OpenCL devices (the reference CPU engine will be used)\n");
        for (size_t i = 0; i < count; ++i) {
            cpc_device_info info;
            cpc_device_info_init(&info);
            cpc_device_get_info(i, &info);
            std::printf("%zu  %s  [%s, %s, driver %s]%s\n", i, info.name, info.platform, info.is_gpu ? "GPU" : "CPU",
                        info.driver, info.supported ? "" : "  (unsupported: lacks fp64)");
        }
        return kOk;
    }
    int32_t engine_kind = CPC_ENGINE_AUTO, device_index = -1;
    std::vector<int32_t> device_list;
    if (device == "reference") {
        engine_kind = CPC_ENGINE_REFERENCE;
    } else if (device != "auto") {
        for (const std::string& item : split(device, ',')) {
            char* end = nullptr;
            const long index = std::strtol(item.c_str(), &end, 10);
            if (item.empty() || *end != '\0' || index < 0 || index > 1 << 20) {
                say("--device: expected auto, reference or device numbers, got '%s'", device.c_str());
                return kUsage;
            }
            device_list.push_back(int32_t(index));
        }
        engine_kind = CPC_ENGINE_OPENCL;
        device_index = device_list.front();
        if (device_list.size() == 1) device_list.clear();
    }
    if (const std::string why = strategy.refusal(channels); !why.empty()) {
        say("%s", why.c_str());
        return kUsage;
    }
    if (!root) quiet = true, json = false;

    int32_t channel_bits = 0;
    {
        std::string rest = exr_channels;
        while (!rest.empty()) {
            const size_t comma = rest.find(',');
            const std::string name = rest.substr(0, comma);
            rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
            if (name == "q") channel_bits |= CPC_EXR_Q;
            else if (name == "lnq") channel_bits |= CPC_EXR_LNQ;
            else if (name == "rgb") channel_bits |= CPC_EXR_RGB;
            else {
                say("--exr-channels: '%s' is not one of q, lnq, rgb", name.c_str());
                return kUsage;
            }
        }
        if (channel_bits == 0) {
            say("--exr-channels: name at least one of q, lnq, rgb");
            return kUsage;
        }
    }
    const bool baking = !atlas_path.empty() || !preview_path.empty();

    // Every output checked before any work: none replaces a device, a folder or an input.
    const std::string mesh_name = mesh_path.empty() ? "builtin-" + builtin
                                                    : std::filesystem::path(mesh_path).stem().string();
    if (output.empty()) output = mesh_name + ".cpc.ply";
    const bool to_stdout = output == "-";
    const std::string obj_path =
        atlas_path.empty() ? "" : std::filesystem::path(atlas_path).replace_extension(".obj").string();
    const std::string mtl_path = obj_path.empty() ? "" : std::filesystem::path(obj_path).replace_extension(".mtl").string();
    std::string colour_path;  // the material's colour texture, beside the EXR
    if (!atlas_path.empty()) {
        std::filesystem::path colour_png = atlas_path;
        colour_png.replace_filename(colour_png.stem().string() + "_colour.png");
        colour_path = colour_png.string();
    }
    try {
        const std::vector<bake_outputs::Output> outputs = {{"the PLY", to_stdout ? "" : output},
                                                           {"the EXR atlas", atlas_path},
                                                           {"the atlas's OBJ", obj_path},
                                                           {"the atlas's MTL", mtl_path},
                                                           {"the atlas's colour texture", colour_path},
                                                           {"the preview", preview_path},
                                                           {"the glTF", gltf_path},
                                                           {"the saved preset", save_preset_path}};
        bake_outputs::check_outputs(outputs, bake_outputs::inputs_of(mesh_path, preset_path));
        if (root) bake_outputs::recover(outputs);
    } catch (const bake_outputs::MissingFolder& r) {
        say("%s", r.message.c_str());
        return kOutput;
    } catch (const bake_outputs::Refusal& r) {
        say("%s", r.message.c_str());
        return kUsage;
    }
    if (const std::string why = bake_outputs::check_mesh_file(mesh_path); !why.empty()) {
        say("%s", why.c_str());
        return kInput;
    }

    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_atlas atlas = nullptr;
    cpc_image image = nullptr;
    cpc_field extra_fields[2] = {nullptr, nullptr};  // channels 2 and 3 of a colour texture
    cpc_image extra_images[2] = {nullptr, nullptr};
    int exit_code = kOk;
    bake_outputs::install_signal_handlers();
    try {
        const auto t_start = std::chrono::steady_clock::now();
        cpc_context_options copt;
        cpc_context_options_init(&copt);
        copt.threads = threads;
        copt.engine = engine_kind;
        copt.device_index = device_index;
        copt.devices = device_list.empty() ? nullptr : device_list.data();
        copt.device_count = device_list.size();
        check(cpc_context_create(&copt, &ctx));
        const char* engine_text = "";
        check(cpc_context_describe(ctx, &engine_text));
        const double seconds_context = seconds_since(t_start);

        cancel_point();
        const auto t_load = std::chrono::steady_clock::now();
        const bool holds_mesh = strategy.holds_mesh();
        if (!holds_mesh) {
        } else if (mesh_path.empty()) {
            if (builtin == "torus")
                check(cpc_mesh_create_torus(ctx, 1.0, 0.4, 320, 128, &mesh));
            else
                check(cpc_mesh_create_icosphere(ctx, 1.0, uint32_t(subdivisions), &mesh));
        } else {
            check(cpc_mesh_load(ctx, mesh_path.c_str(), &mesh));
        }
        const double seconds_load = seconds_since(t_load);
        cancel_point();

        cpc_mesh_info info;
        cpc_mesh_info_init(&info);
        if (holds_mesh) check(cpc_mesh_get_info(mesh, &info));

        model_flags::apply(model);
        params.curvature_density = curvature_density ? 1 : 0;
        if (!orientation_axis.empty()) {
            char extra = 0;
            if (std::sscanf(orientation_axis.c_str(), "%lf,%lf,%lf%c", &params.orientation_axis[0],
                            &params.orientation_axis[1], &params.orientation_axis[2], &extra) != 3)
                throw Failure{CPC_ERROR_INVALID_PARAMETER, "--orientation-axis: expected X,Y,Z"};
        }
        std::vector<double> directions;
        if (!orientation_property.empty() && holds_mesh) {
            const std::vector<std::string> names = split(orientation_property, ',');
            if (names.size() != 3)
                throw Failure{CPC_ERROR_INVALID_PARAMETER, "--orientation-property: expected three property names NX,NY,NZ"};
            std::vector<double> component(info.vertex_count);
            directions.assign(3 * info.vertex_count, 0.0);
            for (int k = 0; k < 3; ++k) {
                check(cpc_mesh_get_property(mesh, names[size_t(k)].c_str(), component.data(), component.size()));
                for (size_t v = 0; v < info.vertex_count; ++v) directions[3 * v + size_t(k)] = component[v];
            }
            params.orientation = directions.data();
            params.map_length = info.vertex_count;
        }
        if (!orientation_curvature.empty()) {
            if (orientation_curvature != "min" && orientation_curvature != "max")
                throw Failure{CPC_ERROR_INVALID_PARAMETER, "orientation_curvature must be min or max"};
            directions.resize(3 * info.vertex_count);
            check(cpc_mesh_get_curvature_directions(mesh, orientation_curvature == "max" ? CPC_CURVATURE_MAX : CPC_CURVATURE_MIN,
                                                directions.data(), directions.size()));
            params.orientation = directions.data();
            params.map_length = info.vertex_count;
        }
        std::map<std::string, std::vector<double>> maps;
        for (const auto& [name, spec] : map_specs) {
            if (spec.empty() || !holds_mesh) continue;
            cpc_map_desc md;
            std::string property, error;
            if (!parse_map(spec, md, property, error)) throw Failure{CPC_ERROR_INVALID_PARAMETER, "--" + name + "-map: " + error};
            std::vector<double>& values = maps[name];
            values.resize(info.vertex_count);
            check(cpc_mesh_make_map(mesh, &md, values.data(), values.size()));
        }
        if (!maps.empty()) {
            params.map_length = info.vertex_count;
            if (maps.count("c")) params.c_map = maps["c"].data();
            if (maps.count("sigma")) params.sigma_map = maps["sigma"].data();
            if (maps.count("l")) params.l_map = maps["l"].data();
            if (maps.count("L")) params.L_map = maps["L"].data();
        }
        if (displace != 0 && channels != 1)
            throw Failure{CPC_ERROR_INVALID_PARAMETER, "--displace takes a one-channel texture"};
        Progress progress;
        progress.bar = !quiet && isatty(fileno(stderr));
        progress.lines = !quiet && !progress.bar;
        progress.eager = show_progress;
        params.progress = report_progress;
        params.progress_user = &progress;
        cancel_point();
        progress.begin("synthesis");
        cpc_field channel_fields[3] = {nullptr, nullptr, nullptr};
        std::string failure;
        const cpc_result sr = strategy.synthesize(ctx, mesh, &params, channels, correlation, channel_fields, failure);
        progress.end();
        field = channel_fields[0];  // the first channel stands for the texture in the PLY and the summary
        extra_fields[0] = channel_fields[1];
        extra_fields[1] = channel_fields[2];
        if (sr != CPC_SUCCESS) throw Failure{sr, failure};
        if (!root) throw Done{};  // rank 0 writes the outputs
        if (displace != 0) {  // from here on the field lies on its relief
            cpc_displace_options dopt;
            cpc_displace_options_init(&dopt);
            dopt.amount = displace * info.bbox_diagonal;
            cpc_field moved = nullptr;
            check(cpc_field_displace(field, &dopt, &moved));
            cpc_field_destroy(&field);
            field = moved;
            cpc_mesh moved_mesh = nullptr;
            check(cpc_field_get_mesh(field, &moved_mesh));
            cpc_mesh_destroy(&mesh);
            mesh = moved_mesh;
        }

        cpc_atlas_info ainfo;
        cpc_atlas_info_init(&ainfo);
        cpc_image_info iinfo;
        cpc_image_info_init(&iinfo);
        if (baking) {
            cancel_point();
            cpc_atlas_options aopt;
            cpc_atlas_options_init(&aopt);
            aopt.uv_source = uv_sources.at(uv_name);
            aopt.resolution = atlas_size;
            aopt.padding = padding;
            aopt.gutter = gutter;
            aopt.max_memory = uint64_t(std::min(max_memory, 1.8e19));
            aopt.progress = report_progress;
            aopt.progress_user = &progress;
            progress.begin("atlas");
            const cpc_result ar = cpc_atlas_create(ctx, mesh, &aopt, &atlas);
            progress.end();
            check(ar);
            check(cpc_atlas_get_info(atlas, &ainfo));
            cancel_point();
            for (const std::string& w : atlas_warnings(ainfo)) std::fprintf(stderr, "cpc-bake: warning: %s\n", w.c_str());
            cpc_bake_options bopt;
            cpc_bake_options_init(&bopt);
            bopt.mode = bake_modes.at(bake_name);
            bopt.progress = report_progress;
            bopt.progress_user = &progress;
            progress.begin("bake");
            const cpc_result br = cpc_image_bake(ctx, field, atlas, &bopt, &image);
            progress.end();
            check(br);
            for (int k = 0; k < 2 && extra_fields[k]; ++k) check(cpc_image_bake(ctx, extra_fields[k], atlas, &bopt, &extra_images[k]));
            check(cpc_image_get_info(image, &iinfo));
        }

        // Every output under a temporary name first; renamed together at the end, or none is.
        const auto t_write = std::chrono::steady_clock::now();
        bake_outputs::OutputSet staging;
        Staged staged(staging);
        cpc_ply_options popt;
        cpc_ply_options_init(&popt);
        popt.ascii = ascii ? 1 : 0;
        if (!colour_map.empty()) popt.colormap = colour_map.c_str();
        cancel_point();
        bake_outputs::StreamedOutput streamed;
        const std::string ply_staged = to_stdout ? stream_path(streamed) : staged.path(output);
        if (atlas)
            staged.check(cpc_atlas_write_ply(atlas, field, ply_staged.c_str(), &popt));
        else
            staged.check(cpc_field_write_ply(field, ply_staged.c_str(), &popt));
        if (!atlas_path.empty()) {
            cancel_point();
            cpc_exr_options eopt;
            cpc_exr_options_init(&eopt);
            eopt.channels = channel_bits;
            eopt.half = half ? 1 : 0;
            if (!colour_map.empty()) eopt.colormap = colour_map.c_str();
            const std::string exr_staged = staged.path(atlas_path);
            if (extra_images[1])
                staged.check(cpc_image_write_exr_rgb(image, extra_images[0], extra_images[1], exr_staged.c_str(), &eopt));
            else
                staged.check(cpc_image_write_exr(image, exr_staged.c_str(), &eopt));
            cancel_point();
            // The material's base colour: the colour map as an sRGB PNG (the EXR keeps the data).
            cpc_png_options gopt;
            cpc_png_options_init(&gopt);
            if (!colour_map.empty()) gopt.colormap = colour_map.c_str();
            const std::string colour_staged = staged.path(colour_path);
            if (extra_images[1])
                staged.check(cpc_image_write_png_rgb(image, extra_images[0], extra_images[1], colour_staged.c_str(), &gopt));
            else
                staged.check(cpc_image_write_png(image, colour_staged.c_str(), &gopt));
            cancel_point();
            const std::string texture = std::filesystem::path(colour_path).filename().string();
            const std::string obj_staged = staged.path(obj_path);
            staging.stage_beside(obj_staged, mtl_path);
            staged.check(cpc_atlas_write_obj(atlas, obj_staged.c_str(), texture.c_str()));
        }
        if (!preview_path.empty()) {
            cancel_point();
            cpc_preview_options vopt;
            cpc_preview_options_init(&vopt);
            vopt.view_size = view_size;
            vopt.views = views;
            vopt.max_memory = uint64_t(std::min(max_memory, 1.8e19));
            vopt.up = up_axes.at(!up_name.empty() ? up_name : mesh_path.empty() ? "y" : "auto");
            if (!colour_map.empty()) vopt.colormap = colour_map.c_str();
            vopt.progress = report_progress;
            vopt.progress_user = &progress;
            progress.begin("preview");
            const std::string png_staged = staged.path(preview_path);
            if (extra_images[1])
                staged.check(cpc_image_write_preview_rgb(image, extra_images[0], extra_images[1], atlas,
                                                         png_staged.c_str(), &vopt));
            else
                staged.check(cpc_image_write_preview(image, atlas, png_staged.c_str(), &vopt));
            progress.end();
        }
        if (!gltf_path.empty()) {
            cancel_point();
            cpc_gltf_options gopt;
            cpc_gltf_options_init(&gopt);
            if (!colour_map.empty()) gopt.colormap = colour_map.c_str();
            const std::string glb_staged = staged.path(gltf_path);
            staged.check(cpc_field_write_gltf(field, atlas, image, glb_staged.c_str(), &gopt));
        }
        if (!save_preset_path.empty()) staged.text(save_preset_path, preset_text);
        cancel_point();
        if (to_stdout) send(streamed);
        staged.commit();
        const double seconds_write = seconds_since(t_write);

        cpc_field_report rep;
        cpc_field_report_init(&rep);
        check(cpc_field_get_report(field, &rep));
        strategy.amend(rep);
        cpc_field_stats st;
        cpc_field_stats_init(&st);
        check(cpc_field_get_stats(field, CPC_QUANTITY_LNQ, &st));
        double p1 = 0, p99 = 0;
        check(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 1.0, &p1));
        check(cpc_field_get_percentile(field, CPC_QUANTITY_LNQ, 99.0, &p99));
        const double seconds_total = seconds_since(t_start);
        bake_report::Facts facts{};
        facts.params = params, facts.info = info, facts.rep = rep, facts.st = st, facts.ainfo = ainfo, facts.iinfo = iinfo;
        facts.atlas = atlas != nullptr;
        facts.p1 = p1, facts.p99 = p99;
        facts.law = law_name, facts.pattern = pattern_name, facts.metric = metric_name, facts.centres = centres_name;
        facts.bake = bake_name, facts.mesh_path = mesh_path, facts.mesh_name = mesh_name;
        facts.ply = output, facts.atlas_path = atlas_path, facts.obj_path = obj_path, facts.colour_path = colour_path;
        facts.preview_path = preview_path, facts.gltf_path = gltf_path;
        facts.curvature_density = curvature_density, facts.displace = displace, facts.engine_text = engine_text;
        facts.seconds_context = seconds_context, facts.seconds_load = seconds_load, facts.seconds_write = seconds_write;
        facts.seconds_total = seconds_total;
        strategy.describe(facts);
        bake_report::print(to_stdout ? stderr : stdout, facts, json, quiet);  // stdout holds the PLY alone
        std::cout.flush();
        if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
            throw Failure{CPC_ERROR_FILE_WRITE, std::string("the outputs are written, but the summary could not be "
                                                            "written to standard output: ") + std::strerror(errno)};
    } catch (const Done&) {
    } catch (Failure& f) {
        if (f.code == CPC_ERROR_CANCELLED && bake_outputs::interrupted())
            f.message = std::string("cancelled by ") + (bake_outputs::interrupting_signal() == SIGINT ? "SIGINT" : "SIGTERM") +
                        ": no output written";
        if (f.code == CPC_ERROR_TOO_MUCH_WORK)
            f.message += f.message.find("memory") != std::string::npos
                             ? "; --max-memory raises the limit"
                             : "; --max-work and --max-multipliers raise the limits";
        if (f.message.find("l must be smaller than L") != std::string::npos && !(l_absolute && L_absolute))
            f.message += ": for this mesh, lower --l-edges or raise --L-frac (or give --l and --L in mesh units)";
        // Every rank of an MPI job fails together; the one that failed and rank 0 say so.
        if (root || f.message.find("another rank") == std::string::npos)
            say("%s", f.message.c_str());
        exit_code = exit_code_for(f.code);
    } catch (const std::exception& e) {
        say("%s", e.what());
        exit_code = kFailure;
    }
    cpc_image_destroy(&image);
    for (int k = 0; k < 2; ++k) cpc_image_destroy(&extra_images[k]), cpc_field_destroy(&extra_fields[k]);
    cpc_atlas_destroy(&atlas);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
    return exit_code;
}

}  // namespace bake_run
