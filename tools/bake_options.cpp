// SPDX-License-Identifier: Apache-2.0
// cpc-bake's flags and presets into Options, checked before any work.
#include "bake_options.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "bake_outputs.hpp"

namespace bake_options {

const model_flags::Names kUvSources = {{"auto", CPC_UV_AUTO}, {"mesh", CPC_UV_MESH}, {"generate", CPC_UV_GENERATE}};
const model_flags::Names kBakeModes = {{"vertex", CPC_BAKE_VERTEX}, {"texel", CPC_BAKE_TEXEL}};
const model_flags::Names kUpAxes = {{"auto", CPC_UP_AUTO}, {"x", CPC_UP_X}, {"y", CPC_UP_Y}, {"z", CPC_UP_Z}};
const model_flags::Names kExrCompressions = {
    {"auto", CPC_EXR_COMPRESSION_AUTO}, {"none", CPC_EXR_COMPRESSION_NONE}, {"zip", CPC_EXR_COMPRESSION_ZIP}};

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

namespace {

using bake_run::kFailure;
using bake_run::kUsage;
using bake_run::say;
using model_flags::kAtLeastOne;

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
// preview pixel and 4 MiB for a preview.  Peak RSS measured 29 and 3.1 to 3.9 (README, "Limits").
double image_memory(int atlas_size, int channels, int view_size, int views) {
    const double texels = double(atlas_size) * atlas_size;
    const double preview = view_size > 0 && views > 0 ? 5.0 * double(view_size) * view_size * views + 4.0 * 1048576 : 0.0;
    return texels * (32.0 + 5.0 * (channels - 1)) + preview;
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

// The mesh, the engine and the model.
void add_model_flags(CLI::App& app, Options& o, bake_run::SynthesisStrategy& strategy) {
    // A missing mesh is the loader's to report (exit 3, as any unreadable mesh).
    app.add_option("mesh", o.mesh_path, "Input mesh (OBJ, PLY, OFF, STL); omitted: a built-in mesh");
    app.add_option("-o,--output", o.output,
                   "Output PLY (default: <mesh name>.cpc.ply in the current folder); - writes it to standard "
                   "output, alone: the summary and --json then go to standard error");
    app.add_option("--builtin", o.builtin, "Built-in mesh when no MESH is given")
        ->check(CLI::IsMember({"torus", "icosphere"}))
        ->capture_default_str();
    app.add_option("--subdivisions", o.subdivisions, "Subdivisions of the built-in icosphere (20 * 4^n triangles)")
        ->check(CLI::Range(0, 10))
        ->capture_default_str();
    model_flags::add_flags(app, o.model, model_flags::kWithEvery);
    app.add_flag("--curvature-density", o.curvature_density,
                 "Adapt the multiplier density to the Gaussian curvature, so geodesic balls on curved parts "
                 "cover each point as on the plane");
    app.add_option("--seed", o.seed_text, "Random seed, an integer from 0 to 18446744073709551615")->default_str("1");
    app.add_option("--threads", o.threads, "Worker threads (0 = all hardware threads)")
        ->check(CLI::Range(0, 4096))
        ->capture_default_str();
    app.add_option("--device", o.device,
                   "Engine: auto (OpenCL GPU, else OpenCL CPU, else reference), reference, or OpenCL "
                   "device numbers from --list-devices (several, e.g. 0,1: one texture shared out among them)")
        ->capture_default_str();
    strategy.add_flags(app);
    app.add_flag("--list-devices", o.list_devices, "List the OpenCL devices and exit");
}

// The parameter maps, the colours and the orientation.
void add_texture_flags(CLI::App& app, Options& o) {
    for (const char* name : {"c", "sigma", "l", "L"}) {
        const std::string what = std::string(name) == "c" ? "the intensity c" : std::string(name) == "sigma"
                                                                                      ? "the log-normal sigma"
                                                                                      : "the scale " + std::string(name);
        app.add_option(std::string("--") + name + "-map", o.map_specs[name],
                       "Vary " + what + " over the surface by a factor from a map: height:AXIS:LOW:HIGH, "
                       "distance:X,Y,Z:LOW:HIGH, property:NAME:LOW:HIGH (a per-vertex PLY scalar) or "
                       "curvature:mean:LOW:HIGH")
            ->group("Parameter maps");
    }
    app.add_option("--channels", o.channels,
                   "1, or 3 for a colour texture: three correlated cascades baked as the EXR's R, G, B and the "
                   "preview's colours (the PLY holds the first)")
        ->check(CLI::IsMember({1, 3}))
        ->capture_default_str()
        ->group("Colour");
    app.add_option("--correlation", o.correlation, "Correlation of ln Q between the channels (shared multipliers)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str()
        ->group("Colour");
    app.add_option("--colormap", o.colour_map,
                   "Colours of the PLY, the EXR's rgb and the preview: flame, sea, earth, ice, grey, or a gradient "
                   "#rrggbb,#rrggbb[,...] (default flame)");
    app.add_option("--anisotropy", o.model.params.anisotropy,
                   "Oriented patterns: ellipses of the disk's area, this ratio of long to short axis (>= 1)")
        ->check(CLI::Range(1.0, 1000.0))
        ->capture_default_str()
        ->group("Orientation");
    app.add_option("--orientation-axis", o.orientation_axis,
                   "X,Y,Z: the direction the ellipses follow, projected on the surface (default 1,0,0)")
        ->group("Orientation");
    auto* opt_op = app.add_option("--orientation-property", o.orientation_property,
                                  "NX,NY,NZ: per-vertex PLY properties holding the direction field (instead of an axis)")
                       ->group("Orientation");
    app.add_option("--orientation-curvature", o.orientation_curvature,
                   "min or max: the principal curvature directions as the field (least or most bending)")
        ->check(CLI::IsMember({"min", "max"}))
        ->excludes(opt_op)
        ->group("Orientation");
}

// The relief, the atlas, the preview and the glTF.
void add_image_flags(CLI::App& app, Options& o) {
    app.add_option("--displace", o.displace,
                   "Displace the vertices along their normals by this fraction of the bounding-box diagonal times "
                   "ln Q normalised to [0, 1] (the PLY, OBJ and preview show the relief)")
        ->capture_default_str();
    auto* atlas_group = "Texture atlas";
    app.add_option("--atlas", o.atlas_path,
                   "Bake the texture into an EXR atlas; also writes the mesh with its uvs beside it "
                   "(<atlas name>.obj + .mtl), and the PLY gains s, t")
        ->group(atlas_group);
    app.add_option("--atlas-size", o.atlas_size, "Atlas texels per side")
        ->check(CLI::Range(16, 16384))->capture_default_str()->group(atlas_group);
    app.add_option("--uv", o.uv_name, "UVs: auto (the mesh's, else generated charts), mesh, generate")
        ->check(CLI::IsMember(kUvSources))->capture_default_str()->group(atlas_group);
    app.add_option("--bake", o.bake_name,
                   "vertex (interpolate the vertex texture) or texel (evaluate each texel's own surface point: "
                   "detail below the triangle size)")
        ->check(CLI::IsMember(kBakeModes))->capture_default_str()->group(atlas_group);
    app.add_option("--padding", o.padding, "Free texels between generated charts")
        ->check(CLI::Range(0, 64))->capture_default_str()->group(atlas_group);
    app.add_option("--gutter", o.gutter, "Texels each chart is dilated by")
        ->check(CLI::Range(0, 256))->capture_default_str()->group(atlas_group);
    app.add_option("--exr-channels", o.exr_channels, "Comma-separated EXR channels: q (Y), lnq, rgb")
        ->capture_default_str()->group(atlas_group);
    app.add_flag("--half", o.half, "16-bit half floats in the EXR instead of 32-bit")->group(atlas_group);
    app.add_option("--exr-compression", o.exr_compression,
                   "EXR compression: auto (zip for --half or rgb, which it shrinks by about half; none for "
                   "32-bit q and lnq alone, whose low bytes do not compress), none, zip")
        ->check(CLI::IsMember(kExrCompressions))->capture_default_str()->group(atlas_group);
    app.add_option("--preview", o.preview_path, "Write a PNG render of the textured mesh (needs no --atlas)")
        ->group(atlas_group);
    app.add_option("--gltf", o.gltf_path,
                   "Write binary glTF 2.0 (.glb): with --atlas or --preview the colour texture and Q embedded, "
                   "else vertex colours")
        ->group(atlas_group);
    app.add_option("--up", o.up_name,
                   "The mesh's up axis in the preview: auto (a flat base, else feet under the centre, else a relief's thin axis, else y), x, y, z; "
                   "default auto for files, y for built-ins")
        ->check(CLI::IsMember(kUpAxes))->group(atlas_group);
    app.add_option("--preview-size", o.view_size, "Pixels of each preview view")
        ->check(CLI::Range(16, 8192))->capture_default_str()->group(atlas_group);
    app.add_option("--views", o.views, "Preview views side by side")
        ->check(CLI::Range(1, 8))->capture_default_str()->group(atlas_group);
}

// Presets, limits and the summary.
void add_run_flags(CLI::App& app, Options& o) {
    // Presets: every model parameter and map as JSON; flags given beside --preset win.
    app.add_option("--preset", o.preset_path, "Read the model parameters from a JSON preset (flags given here win)")
        ->group("Presets");
    app.add_option("--save-preset", o.save_preset_path, "Write the model parameters in force as a JSON preset")
        ->group("Presets");
    // Limits on what a run may take, checked before it starts.
    app.add_option("--max-work", o.max_work, "Refuse runs expecting more vertex updates than this (raise to allow)")
        ->check(kAtLeastOne)
        ->capture_default_str()
        ->group("Limits");
    app.add_option("--max-multipliers", o.max_multipliers, "Refuse runs expecting more multipliers than this")
        ->check(kAtLeastOne)
        ->capture_default_str()
        ->group("Limits");
    app.add_option("--max-memory", o.max_memory_text,
                   "Refuse atlases and previews needing more memory than this (bytes, or with K, M, G, T)")
        ->capture_default_str()
        ->group("Limits");
    app.add_flag("--json", o.json, "Print a machine-readable summary on stdout");
    app.add_flag("--ascii", o.ascii, "Write ascii PLY instead of binary little endian");
    app.add_flag("-q,--quiet", o.quiet, "No progress bar and no human-readable summary");
    app.add_flag("--progress", o.show_progress,
                 "A progress line on stderr every second when it is not a terminal (without: every five seconds "
                 "once a phase has run that long)");
    app.set_version_flag("--version", std::string(bake_run::program()) + " " + cpc_version_string());
}

struct PresetKey {
    const char* name;
    std::function<void(const nlohmann::json&)> load;
    std::function<nlohmann::json()> save;
};

// The preset's keys, each bound to the option it sets.
std::vector<PresetKey> preset_keys(Options& o) {
    cpc_params& params = o.model.params;
    model_flags::Model& m = o.model;
    auto key = [](const char* name, auto& variable) {
        return PresetKey{name, [&variable](const nlohmann::json& j) { j.get_to(variable); },
                         [&variable]() { return nlohmann::json(variable); }};
    };
    return {
        key("law", m.law), key("sigma", params.sigma), key("lp_lambda", params.lp_lambda),
        key("lp_beta", params.lp_beta), key("gamma_k", params.gamma_k), key("uniform_a", params.uniform_a),
        key("w1", params.tp_w1), key("w2", params.tp_w2), key("pattern", m.pattern), key("metric", m.metric),
        key("centres", m.centres), key("c", params.c),
        {"seed", [&](const nlohmann::json& j) { params.seed = seed_of_json(j); },
         [&]() { return nlohmann::json(params.seed); }},
        key("curvature_density", o.curvature_density), key("displace", o.displace),
        key("anisotropy", params.anisotropy), key("orientation_axis", o.orientation_axis),
        key("orientation_curvature", o.orientation_curvature), key("channels", o.channels),
        key("correlation", o.correlation), key("colormap", o.colour_map), key("bake", o.bake_name),
        key("c_map", o.map_specs["c"]), key("sigma_map", o.map_specs["sigma"]), key("l_map", o.map_specs["l"]),
        key("L_map", o.map_specs["L"]),
        {"l", [&](const nlohmann::json& j) { j.get_to(m.l), m.l_absolute = true; },
         [&]() { return m.l_absolute ? nlohmann::json(m.l) : nlohmann::json(); }},
        {"l_edges", [&](const nlohmann::json& j) { j.get_to(m.l_edges), m.l_absolute = false; },
         [&]() { return m.l_absolute ? nlohmann::json() : nlohmann::json(m.l_edges); }},
        {"L", [&](const nlohmann::json& j) { j.get_to(m.L), m.L_absolute = true; },
         [&]() { return m.L_absolute ? nlohmann::json(m.L) : nlohmann::json(); }},
        {"L_frac", [&](const nlohmann::json& j) { j.get_to(m.L_frac), m.L_absolute = false; },
         [&]() { return m.L_absolute ? nlohmann::json() : nlohmann::json(m.L_frac); }}};
}

// The preset file's keys into the options; false (said on stderr) when it cannot be read.
bool load_preset(const std::string& path, const std::vector<PresetKey>& preset_keys) {
    std::error_code exists_error;
    if (!std::filesystem::is_regular_file(path, exists_error)) {
        if (std::filesystem::exists(path, exists_error))
            say("preset '%s' is not a regular file", path.c_str());
        else
            say("preset file not found: %s", path.c_str());
        return false;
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
        return false;
    }
    return true;
}

// Every --preset on the command line, before the flags are parsed so that they override it.
bool load_presets(int argc, char** argv, const std::vector<PresetKey>& preset_keys) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        std::string path;
        if (arg == "--preset" && i + 1 < argc) path = argv[i + 1];
        if (arg.rfind("--preset=", 0) == 0) path = arg.substr(9);
        if (path.empty()) continue;
        if (!load_preset(path, preset_keys)) return false;
    }
    return true;
}

// The values no flag's own check covers (a preset's among them); false when one is refused.
// --builtin and --subdivisions shape the built-in mesh: with a mesh file, or --subdivisions with the
// torus, they did nothing without a word.
bool check_builtin_flags(const CLI::App& app, const Options& o) {
    const bool builtin = app.count("--builtin") > 0, subdivisions = app.count("--subdivisions") > 0;
    if (!o.mesh_path.empty() && (builtin || subdivisions)) {
        say("%s shapes the built-in mesh made when none is given: with the mesh '%s' it would do nothing",
            builtin ? "--builtin" : "--subdivisions", o.mesh_path.c_str());
        return false;
    }
    if (subdivisions && o.builtin != "icosphere") {
        say("--subdivisions refines the built-in icosphere (--builtin icosphere): the torus has none");
        return false;
    }
    return true;
}

bool check_values(CLI::App& app, Options& o, const std::vector<PresetKey>& preset_keys) {
    cpc_params& params = o.model.params;
    if (app.count("--seed")) {
        std::string why;
        if (!parse_seed(o.seed_text, params.seed, why)) {
            say("--seed: %s", why.c_str());
            return false;
        }
    }
    params.max_vertex_updates = uint64_t(o.max_work);
    params.max_multipliers = uint64_t(o.max_multipliers);
    const bool images = !o.atlas_path.empty() || !o.preview_path.empty();
    if (const std::string why = check_memory(o.max_memory_text, images ? o.atlas_size : 0, o.channels,
                                             o.preview_path.empty() ? 0 : o.view_size, o.views, o.max_memory);
        !why.empty()) {
        say("%s", why.c_str());
        return false;
    }
    model_flags::read_units(o.model);
    struct Named {
        const char* what;
        const std::string& value;
        const model_flags::Names& table;
    };
    for (const Named& n : {Named{"law", o.model.law, model_flags::kLaws},
                           Named{"pattern", o.model.pattern, model_flags::kPatterns},
                           Named{"metric", o.model.metric, model_flags::kMetrics},
                           Named{"centres", o.model.centres, model_flags::kCentres},
                           Named{"bake", o.bake_name, kBakeModes}}) {
        if (!n.table.count(n.value)) {  // a preset's names (the flags' are checked as parsed)
            say("%s '%s' is unknown", n.what, n.value.c_str());
            return false;
        }
    }
    if (o.channels != 1 && o.channels != 3) {
        say("channels must be 1 or 3");
        return false;
    }
    if (!o.save_preset_path.empty()) {
        nlohmann::json preset = nlohmann::json::object();
        for (const PresetKey& k : preset_keys) {
            const nlohmann::json value = k.save();
            if (!value.is_null() && !(value.is_string() && value.get<std::string>().empty())) preset[k.name] = value;
        }
        o.preset_text = preset.dump(2) + "\n";
    }
    return true;
}

// --device into the engine and its devices; false when it names none.
bool read_devices(Options& o) {
    if (o.device == "reference") {
        o.engine_kind = CPC_ENGINE_REFERENCE;
    } else if (o.device != "auto") {
        for (const std::string& item : split(o.device, ',')) {
            char* end = nullptr;
            const long index = std::strtol(item.c_str(), &end, 10);
            if (item.empty() || *end != '\0' || index < 0 || index > 1 << 20) {
                say("--device: expected auto, reference or device numbers, got '%s'", o.device.c_str());
                return false;
            }
            o.device_list.push_back(int32_t(index));
        }
        o.engine_kind = CPC_ENGINE_OPENCL;
        o.device_index = o.device_list.front();
        if (o.device_list.size() == 1) o.device_list.clear();
    }
    return true;
}

// --exr-channels into CPC_EXR_* bits; false when it names none or an unknown one.
bool read_exr_channels(Options& o) {
    std::string rest = o.exr_channels;
    while (!rest.empty()) {
        const size_t comma = rest.find(',');
        const std::string name = rest.substr(0, comma);
        rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
        if (name == "q") o.exr_bits |= CPC_EXR_Q;
        else if (name == "lnq") o.exr_bits |= CPC_EXR_LNQ;
        else if (name == "rgb") o.exr_bits |= CPC_EXR_RGB;
        else {
            say("--exr-channels: '%s' is not one of q, lnq, rgb", name.c_str());
            return false;
        }
    }
    if (o.exr_bits == 0) {
        say("--exr-channels: name at least one of q, lnq, rgb");
        return false;
    }
    return true;
}

// The outputs' paths: the PLY's default, the atlas's OBJ, MTL and colour texture beside it.
void name_outputs(Options& o) {
    o.baking = !o.atlas_path.empty() || !o.preview_path.empty();
    o.mesh_name = o.mesh_path.empty() ? "builtin-" + o.builtin : std::filesystem::path(o.mesh_path).stem().string();
    if (o.output.empty()) o.output = o.mesh_name + ".cpc.ply";
    o.to_stdout = o.output == "-";
    o.obj_path = o.atlas_path.empty() ? "" : std::filesystem::path(o.atlas_path).replace_extension(".obj").string();
    o.mtl_path = o.obj_path.empty() ? "" : std::filesystem::path(o.obj_path).replace_extension(".mtl").string();
    if (!o.atlas_path.empty()) {
        std::filesystem::path colour_png = o.atlas_path;
        colour_png.replace_filename(colour_png.stem().string() + "_colour.png");
        o.colour_path = colour_png.string();
    }
}

}  // namespace

int parse(int argc, char** argv, bake_run::SynthesisStrategy& strategy, Options& o) {
    CLI::App app{"cpc-bake: paint a multifractal compound Poisson cascade texture on a triangle mesh.\n"
                 "Writes a PLY with per-vertex float q, float lnq and uchar red green blue; with --atlas, an EXR\n"
                 "texture atlas and the mesh with its uvs (OBJ + MTL); with --preview, a PNG render."};
    app.footer("Exit codes: 0 success, 1 failure, 2 bad flags or parameters (a device that is not there, an output\n"
               "that is not a regular file or names an input, work or memory above the limits), 3 missing,\n"
               "unreadable or invalid mesh, 4 output not written, 5 cancelled (SIGINT, SIGTERM).");
    add_model_flags(app, o, strategy);
    add_texture_flags(app, o);
    add_image_flags(app, o);
    add_run_flags(app, o);
    model_flags::refuse_flags_as_values(app);
    const std::vector<PresetKey> keys = preset_keys(o);
    if (!load_presets(argc, argv, keys)) return kUsage;
    if (const int code = model_flags::parse(app, argc, argv, kUsage); code >= 0) return code;
    if (!check_values(app, o, keys) || !check_builtin_flags(app, o)) return kUsage;
    if (cpc_version_number() != CPC_VERSION_NUMBER) {
        say("built for libcpc %d but linked with %u", CPC_VERSION_NUMBER, cpc_version_number());
        return kFailure;
    }
    if (o.list_devices) return kGoOn;
    if (!read_devices(o)) return kUsage;
    if (const std::string why = strategy.refusal(o.channels); !why.empty()) {
        say("%s", why.c_str());
        return kUsage;
    }
    if (!strategy.root()) o.quiet = true, o.json = false;
    if (!read_exr_channels(o)) return kUsage;
    name_outputs(o);
    return kGoOn;
}

}  // namespace bake_options
