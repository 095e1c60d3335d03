// SPDX-License-Identifier: Apache-2.0
// cpc-bake's flags and presets: what a run is asked to do, read and checked
// before any work, with what follows from it (the engine, the output paths).
#pragma once

#include <cpc.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bake_run.hpp"
#include "model_flags.hpp"

namespace bake_options {

extern const model_flags::Names kUvSources, kBakeModes, kUpAxes, kExrCompressions;

struct Options {
    // The flags' values (and a preset's).
    std::string mesh_path, output, builtin = "torus";
    int subdivisions = 6;
    model_flags::Model model;  // the model's flags, shared with the other tools
    bool curvature_density = false;
    std::string seed_text;  // read exactly: an integer 0..2^64-1, nothing that wraps or rounds
    int threads = 0;
    std::string device = "auto";
    bool list_devices = false;
    std::map<std::string, std::string> map_specs;  // "c", "sigma", "l", "L": --NAME-map
    int channels = 1;
    double correlation = 0.5;
    std::string colour_map, orientation_axis, orientation_property, orientation_curvature;
    double displace = 0;
    std::string atlas_path, preview_path, uv_name = "auto", bake_name = "vertex", exr_channels = "q";
    std::string exr_compression = "auto";
    int atlas_size = 2048, padding = 4, gutter = 16, view_size = 512, views = 3;
    bool half = false;
    std::string gltf_path, up_name, preset_path, save_preset_path;
    // Tighter than the library's limits (2^30, 2^31): on a 2-core CPU, fronts update about 10^6 to
    // 10^7 vertices a second and a multiplier costs a few microseconds, so these are minutes.
    double max_work = double(uint64_t(1) << 28), max_multipliers = double(uint64_t(1) << 24);
    std::string max_memory_text = "2G";
    bool json = false, ascii = false, quiet = false, show_progress = false;

    // What follows from them.
    double max_memory = 0;  // bytes
    int32_t engine_kind = CPC_ENGINE_AUTO, device_index = -1;
    std::vector<int32_t> device_list;  // with several devices; empty for one
    int32_t exr_bits = 0;              // CPC_EXR_* of --exr-channels
    bool baking = false;               // an atlas or a preview is made
    bool to_stdout = false;            // `-o -`
    std::string mesh_name, obj_path, mtl_path, colour_path;  // colour_path: the material's PNG, beside the EXR
    std::string preset_text;  // --save-preset's content, written with the other outputs, all or none

    Options() = default;
    Options(const Options&) = delete;  // the parser and the presets hold its fields' addresses
    Options& operator=(const Options&) = delete;
};

constexpr int kGoOn = -1;  // parse: the run goes on

// Fills `options` from the command line (a --preset first, the flags over it) and checks
// them; kGoOn when the run goes on, else the exit code (help, version, a refusal said on stderr).
// With --list-devices it stops before reading the engine and the outputs.
int parse(int argc, char** argv, bake_run::SynthesisStrategy& strategy, Options& options);

// "a:b::c" split at each separator: {"a", "b", "", "c"}.
std::vector<std::string> split(const std::string& text, char separator);

// "height:y:0.5:2", "distance:0,0,1:1:3", "property:quality:0.5:2" into a map description
// (d.property points into `property`); false (with a message) when the text is not one of these.
bool parse_map(const std::string& text, cpc_map_desc& d, std::string& property, std::string& error);

}  // namespace bake_options
