// SPDX-License-Identifier: Apache-2.0
// cpc-bake's pipeline: a user of the public C API only (cpc.h).  Each phase is a
// function; a failure is thrown as Failure and becomes the exit code in run().
#include "bake_pipeline.hpp"

#include <cpc.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <malloc.h>
#include <unistd.h>

#include "bake_outputs.hpp"
#include "bake_report.hpp"

namespace bake_pipeline {

namespace {

using bake_options::Options;
using bake_run::kCancelled;
using bake_run::kFailure;
using bake_run::kInput;
using bake_run::kOk;
using bake_run::kOutput;
using bake_run::kUsage;
using bake_run::say;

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

struct Done {};  // nothing more for this process to do

void check(cpc_result r) {
    if (r != CPC_SUCCESS) throw Failure{r, cpc_last_error()};
}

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
            std::fprintf(stderr, "%s: %s %d%% (%.0f s)\n", bake_run::program(), p->phase, percent,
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
        if (r != CPC_SUCCESS) check(r, cpc_last_error());
    }
    // A failure whose message was taken on the thread that made the call.
    void check(cpc_result r, std::string message) {
        if (r == CPC_SUCCESS) return;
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

// The run's handles, destroyed together whatever way the run ends.
struct Handles {
    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    cpc_field field = nullptr;
    cpc_atlas atlas = nullptr;
    cpc_image image = nullptr;
    cpc_field extra_fields[2] = {nullptr, nullptr};  // channels 2 and 3 of a colour texture
    cpc_image extra_images[2] = {nullptr, nullptr};

    Handles() = default;
    Handles(const Handles&) = delete;
    Handles& operator=(const Handles&) = delete;
    ~Handles() {
        cpc_image_destroy(&image);
        for (int k = 0; k < 2; ++k) cpc_image_destroy(&extra_images[k]), cpc_field_destroy(&extra_fields[k]);
        cpc_atlas_destroy(&atlas);
        cpc_field_destroy(&field);
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    }
};

// What the run learnt and measured on its way, for the report.
struct Measures {
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    const char* engine_text = "";
    double seconds_context = 0, seconds_load = 0, seconds_write = 0;
    cpc_mesh_info info;
    std::size_t coincident_vertices = 0;
    double unmapped_share = 0;
    cpc_atlas_info ainfo;
    cpc_image_info iinfo;
    Measures() {
        cpc_mesh_info_init(&info);
        cpc_atlas_info_init(&ainfo);
        cpc_image_info_init(&iinfo);
    }
};

// The per-vertex arrays the parameters point into, alive until the run ends.
struct VertexInputs {
    std::vector<double> directions;
    std::map<std::string, std::vector<double>> maps;
};

// Every output checked before any work: none replaces a device, a folder or an input.
// kGoOn, or the exit code of a refusal.
int check_outputs(const Options& o, bool root) {
    try {
        const std::vector<bake_outputs::Output> outputs = {{"the PLY", o.to_stdout ? "" : o.output, ".ply"},
                                                           {"the EXR atlas", o.atlas_path, ".exr"},
                                                           {"the atlas's OBJ", o.obj_path},
                                                           {"the atlas's MTL", o.mtl_path},
                                                           {"the atlas's colour texture", o.colour_path},
                                                           {"the preview", o.preview_path, ".png"},
                                                           {"the glTF", o.gltf_path, ".glb"},
                                                           {"the saved preset", o.save_preset_path}};
        bake_outputs::check_outputs(outputs, bake_outputs::inputs_of(o.mesh_path, o.preset_path));
        if (root) bake_outputs::recover(outputs);
    } catch (const bake_outputs::MissingFolder& r) {
        say("%s", r.message.c_str());
        return kOutput;
    } catch (const bake_outputs::Refusal& r) {
        say("%s", r.message.c_str());
        return kUsage;
    }
    if (const std::string why = bake_outputs::check_mesh_file(o.mesh_path); !why.empty()) {
        say("%s", why.c_str());
        return kInput;
    }
    return bake_options::kGoOn;
}

// The mesh, read or built on a context of the reference engine of its own: the load needs no
// engine, and the mesh outlives that context (cpc.h), so it can run beside the real context's
// creation (the OpenCL platform and its program cache, on the calling thread).
struct MeshLoad {
    cpc_result result = CPC_SUCCESS;
    std::string message;
    cpc_mesh mesh = nullptr;
    double seconds = 0;

    void run(const Options& o) {
        const auto t0 = std::chrono::steady_clock::now();
        cpc_context_options copt;
        cpc_context_options_init(&copt);
        copt.engine = CPC_ENGINE_REFERENCE;
        copt.threads = o.threads;
        cpc_context ctx = nullptr;
        result = cpc_context_create(&copt, &ctx);
        if (result == CPC_SUCCESS) {
            if (o.mesh_path.empty())
                result = o.builtin == "torus" ? cpc_mesh_create_torus(ctx, 1.0, 0.4, 320, 128, &mesh)
                                              : cpc_mesh_create_icosphere(ctx, 1.0, uint32_t(o.subdivisions), &mesh);
            else
                result = cpc_mesh_load(ctx, o.mesh_path.c_str(), &mesh);
        }
        if (result != CPC_SUCCESS) message = cpc_last_error();
        cpc_context_destroy(&ctx);
        seconds = seconds_since(t0);
    }
};

// The context and, where this process holds it, the mesh and its facts: the mesh loaded on a
// thread of its own meanwhile (here, when no thread is to be had).  A failed context is the
// failure reported, as when the load came after it.
void open(Handles& h, const Options& o, bool holds_mesh, Measures& m) {
    MeshLoad load;
    std::thread loader;
    if (holds_mesh) {
        try {
            loader = std::thread([&load, &o] { load.run(o); });
        } catch (const std::system_error&) {
        }
    }
    cpc_context_options copt;
    cpc_context_options_init(&copt);
    copt.threads = o.threads;
    copt.engine = o.engine_kind;
    copt.device_index = o.device_index;
    copt.devices = o.device_list.empty() ? nullptr : o.device_list.data();
    copt.device_count = o.device_list.size();
    const cpc_result made = cpc_context_create(&copt, &h.ctx);
    const std::string made_message = made == CPC_SUCCESS ? "" : cpc_last_error();
    m.seconds_context = seconds_since(m.start);
    if (loader.joinable())
        loader.join();
    else if (holds_mesh)
        load.run(o);
    h.mesh = load.mesh;
    if (made != CPC_SUCCESS) throw Failure{made, made_message};
    check(cpc_context_describe(h.ctx, &m.engine_text));
    cancel_point();
    if (load.result != CPC_SUCCESS) throw Failure{load.result, load.message};
    m.seconds_load = load.seconds;
    if (!holds_mesh) return;
    check(cpc_mesh_get_info(h.mesh, &m.info));
    m.coincident_vertices = bake_report::coincident_vertices(h.mesh, m.info);
}

// The orientation field's directions into the parameters (kept in `in`).
void set_orientation(Options& o, cpc_mesh mesh, const cpc_mesh_info& info, bool holds_mesh, VertexInputs& in) {
    cpc_params& params = o.model.params;
    if (!o.orientation_axis.empty()) {
        char extra = 0;
        if (std::sscanf(o.orientation_axis.c_str(), "%lf,%lf,%lf%c", &params.orientation_axis[0],
                        &params.orientation_axis[1], &params.orientation_axis[2], &extra) != 3)
            throw Failure{CPC_ERROR_INVALID_PARAMETER, "--orientation-axis: expected X,Y,Z"};
    }
    std::vector<double>& directions = in.directions;
    if (!o.orientation_property.empty() && holds_mesh) {
        const std::vector<std::string> names = bake_options::split(o.orientation_property, ',');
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
    if (!o.orientation_curvature.empty()) {
        if (o.orientation_curvature != "min" && o.orientation_curvature != "max")
            throw Failure{CPC_ERROR_INVALID_PARAMETER, "orientation_curvature must be min or max"};
        directions.resize(3 * info.vertex_count);
        check(cpc_mesh_get_curvature_directions(mesh, o.orientation_curvature == "max" ? CPC_CURVATURE_MAX : CPC_CURVATURE_MIN,
                                            directions.data(), directions.size()));
        params.orientation = directions.data();
        params.map_length = info.vertex_count;
    }
}

// The model's parameters with the mesh's maps and orientation (kept in `in`).
void set_parameters(Options& o, cpc_mesh mesh, const cpc_mesh_info& info, bool holds_mesh, VertexInputs& in) {
    cpc_params& params = o.model.params;
    model_flags::apply(o.model);
    params.curvature_density = o.curvature_density ? 1 : 0;
    set_orientation(o, mesh, info, holds_mesh, in);
    std::map<std::string, std::vector<double>>& maps = in.maps;
    for (const auto& [name, spec] : o.map_specs) {
        if (spec.empty() || !holds_mesh) continue;
        cpc_map_desc md;
        std::string property, error;
        if (!bake_options::parse_map(spec, md, property, error))
            throw Failure{CPC_ERROR_INVALID_PARAMETER, "--" + name + "-map: " + error};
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
    if (o.displace != 0 && o.channels != 1)
        throw Failure{CPC_ERROR_INVALID_PARAMETER, "--displace takes a one-channel texture"};
}

// The texture by the strategy; then, with --displace, the field on its relief.  Done
// on the processes that do not write the outputs.
void synthesize(Handles& h, Options& o, bake_run::SynthesisStrategy& strategy, Progress& progress,
                const cpc_mesh_info& info) {
    cancel_point();
    progress.begin("synthesis");
    cpc_field channel_fields[3] = {nullptr, nullptr, nullptr};
    std::string failure;
    const cpc_result sr =
        strategy.synthesize(h.ctx, h.mesh, &o.model.params, o.channels, o.correlation, channel_fields, failure);
    progress.end();
    h.field = channel_fields[0];  // the first channel stands for the texture in the PLY and the summary
    h.extra_fields[0] = channel_fields[1];
    h.extra_fields[1] = channel_fields[2];
    if (sr != CPC_SUCCESS) throw Failure{sr, failure};
    if (!strategy.root()) throw Done{};  // rank 0 writes the outputs
    if (o.displace != 0) {  // from here on the field lies on its relief
        cpc_displace_options dopt;
        cpc_displace_options_init(&dopt);
        dopt.amount = o.displace * info.bbox_diagonal;
        cpc_field moved = nullptr;
        check(cpc_field_displace(h.field, &dopt, &moved));
        cpc_field_destroy(&h.field);
        h.field = moved;
        cpc_mesh moved_mesh = nullptr;
        check(cpc_field_get_mesh(h.field, &moved_mesh));
        cpc_mesh_destroy(&h.mesh);
        h.mesh = moved_mesh;
    }
}

// The run's atlas options; no progress callback.
cpc_atlas_options atlas_options(const Options& o) {
    cpc_atlas_options aopt;
    cpc_atlas_options_init(&aopt);
    aopt.uv_source = bake_options::kUvSources.at(o.uv_name);
    aopt.resolution = o.atlas_size;
    aopt.padding = o.padding;
    aopt.gutter = o.gutter;
    aopt.max_memory = uint64_t(std::min(o.max_memory, 1.8e19));
    return aopt;
}

// The atlas built on a thread of its own while the texture is synthesised: it depends on
// the mesh alone, and much of it runs on one thread.  Its progress lines are its own; on a
// terminal its bar shows once the synthesis is done.  Asked to stop and joined, whatever
// way the run ends, before the handles go.
class AtlasJob {
public:
    AtlasJob() = default;
    AtlasJob(const AtlasJob&) = delete;
    AtlasJob& operator=(const AtlasJob&) = delete;
    ~AtlasJob() {
        stop_ = true;
        if (thread_.joinable()) thread_.join();
        cpc_atlas_destroy(&atlas_);
    }

    void start(cpc_context ctx, cpc_mesh mesh, const Options& o, const Progress& like) {
        progress_.lines = like.lines;
        progress_.eager = like.eager;
        wants_bar_ = like.bar;
        cpc_atlas_options aopt = atlas_options(o);
        aopt.progress = heard;
        aopt.progress_user = this;
        try {
            thread_ = std::thread([this, ctx, mesh, aopt] {
                progress_.begin("atlas");
                result_ = cpc_atlas_create(ctx, mesh, &aopt, &atlas_);
                if (result_ != CPC_SUCCESS) message_ = cpc_last_error();
                // What the atlas freed goes back now: this thread's malloc arena would keep it.
                malloc_trim(0);
                progress_.end();
            });
        } catch (const std::system_error&) {  // no thread to be had: bake() builds it
        }
    }
    bool started() const { return thread_.joinable(); }

    // The atlas, owned by the caller from here on; its failure thrown.
    cpc_atlas finish() {
        bar_ = wants_bar_;
        thread_.join();
        if (result_ != CPC_SUCCESS) throw Failure{result_, message_};
        cpc_atlas atlas = atlas_;
        atlas_ = nullptr;
        return atlas;
    }

private:
    static int heard(void* user, double fraction) {
        auto* job = static_cast<AtlasJob*>(user);
        if (job->stop_) return 1;
        job->progress_.bar = job->bar_;
        return report_progress(&job->progress_, fraction);
    }

    Progress progress_;  // the job's thread's alone
    bool wants_bar_ = false;
    std::atomic<bool> bar_{false}, stop_{false};
    cpc_result result_ = CPC_SUCCESS;
    std::string message_;
    cpc_atlas atlas_ = nullptr;
    std::thread thread_;
};

// Whether the atlas can be built while the texture is synthesised: this process bakes and
// holds the mesh, and the texture stays on the mesh it was given.
bool atlas_alongside(const Options& o, const bake_run::SynthesisStrategy& strategy) {
    return o.baking && o.displace == 0 && strategy.holds_mesh() && strategy.root();
}

// The atlas (the job's, where it was started), its warnings said.
void take_atlas(Handles& h, const Options& o, AtlasJob& job, Progress& progress, Measures& m) {
    cancel_point();
    if (job.started()) {
        h.atlas = job.finish();
    } else {
        cpc_atlas_options aopt = atlas_options(o);
        aopt.progress = report_progress;
        aopt.progress_user = &progress;
        progress.begin("atlas");
        const cpc_result ar = cpc_atlas_create(h.ctx, h.mesh, &aopt, &h.atlas);
        progress.end();
        check(ar);
    }
    check(cpc_atlas_get_info(h.atlas, &m.ainfo));
    cancel_point();
    if (!m.ainfo.generated) m.unmapped_share = bake_report::unmapped_share(h.atlas, h.mesh, m.info);
    for (const std::string& w : bake_report::atlas_warnings(m.ainfo, m.unmapped_share))
        std::fprintf(stderr, "cpc-bake: warning: %s\n", w.c_str());
}

// Each channel's baked image.
void bake_images(Handles& h, const Options& o, Progress& progress, Measures& m) {
    cancel_point();
    cpc_bake_options bopt;
    cpc_bake_options_init(&bopt);
    bopt.mode = bake_options::kBakeModes.at(o.bake_name);
    bopt.progress = report_progress;
    bopt.progress_user = &progress;
    progress.begin("bake");
    const cpc_result br = cpc_image_bake(h.ctx, h.field, h.atlas, &bopt, &h.image);
    progress.end();
    check(br);
    for (int k = 0; k < 2 && h.extra_fields[k]; ++k)
        check(cpc_image_bake(h.ctx, h.extra_fields[k], h.atlas, &bopt, &h.extra_images[k]));
    check(cpc_image_get_info(h.image, &m.iinfo));
}

// Outputs written at once in lanes, each lane on a thread of its own and its writes one
// after the other: the texel images (EXR, glTF, a colour PNG of three channels) in one, so that
// no two of their larger buffers are held at once (the memory estimates count one), one image's
// colour PNG in another where the EXR holds no colours (its bytes, 3 a texel, fit beside the
// EXR's Q within the estimate), the PLY and the OBJ in one each (started while the texture is
// baked: they need the atlas and the field alone; on a large scan either takes as long as the
// bake), the preview in a fifth.  Every call's result and message kept, the first failure in
// the order added thrown once all have ended; the lanes joined whatever way the run ends.
class Writers {
public:
    enum Lane { kTexels, kColour, kPly, kObj, kPreview, kLanes };

    Writers() = default;
    Writers(const Writers&) = delete;
    Writers& operator=(const Writers&) = delete;
    ~Writers() { join(); }

    void add(Lane lane, std::function<cpc_result()> write) {
        lanes_[lane].push_back(writes_.size());
        writes_.push_back(std::move(write));
    }

    // The lane's writes begun on a thread of their own (here, when none is to be had); every
    // write is added before the first lane starts.
    void start(Lane lane) {
        results_.resize(writes_.size(), {CPC_SUCCESS, ""});
        started_[lane] = true;
        if (lanes_[lane].empty()) return;
        try {
            threads_.emplace_back([this, lane] { write_lane(lane); });
        } catch (const std::system_error&) {
            write_lane(lane);
        }
    }

    // The lanes not started, the texel images' here; then every write's end awaited.
    void finish(Staged& staged) {
        results_.resize(writes_.size(), {CPC_SUCCESS, ""});
        for (int lane = kColour; lane < kLanes; ++lane)
            if (!started_[lane]) start(Lane(lane));
        write_lane(kTexels);
        join();
        for (auto& [r, message] : results_) staged.check(r, std::move(message));
    }

private:
    void write_lane(int lane) {
        for (std::size_t i : lanes_[lane]) {
            const cpc_result r = writes_[i]();
            if (r != CPC_SUCCESS) results_[i] = {r, cpc_last_error()};
        }
    }
    void join() {
        for (std::thread& t : threads_)
            if (t.joinable()) t.join();
        threads_.clear();
    }

    std::vector<std::function<cpc_result()>> writes_;
    std::vector<std::size_t> lanes_[kLanes];
    std::vector<std::pair<cpc_result, std::string>> results_;
    bool started_[kLanes] = {};
    std::vector<std::thread> threads_;
};

// The atlas's EXR, its colour texture and its OBJ + MTL, staged.
void write_atlas_files(const Handles& h, const Options& o, bake_outputs::OutputSet& staging, Staged& staged,
                       Writers& writers) {
    cpc_exr_options eopt;
    cpc_exr_options_init(&eopt);
    eopt.channels = o.exr_bits;
    eopt.half = o.half ? 1 : 0;
    eopt.compression = bake_options::kExrCompressions.at(o.exr_compression);
    if (!o.colour_map.empty()) eopt.colormap = o.colour_map.c_str();
    const std::string exr_staged = staged.path(o.atlas_path);
    writers.add(Writers::kTexels, [&h, exr_staged, eopt] {
        return h.extra_images[1]
                   ? cpc_image_write_exr_rgb(h.image, h.extra_images[0], h.extra_images[1], exr_staged.c_str(), &eopt)
                   : cpc_image_write_exr(h.image, exr_staged.c_str(), &eopt);
    });
    // The material's base colour: the colour map as an sRGB PNG (the EXR keeps the data).
    cpc_png_options gopt;
    cpc_png_options_init(&gopt);
    if (!o.colour_map.empty()) gopt.colormap = o.colour_map.c_str();
    const std::string colour_staged = staged.path(o.colour_path);
    // Beside the EXR only where both hold their smallest buffers: one image, no colours in the EXR.
    const bool beside = !h.extra_fields[1] && !(o.exr_bits & CPC_EXR_RGB);
    writers.add(beside ? Writers::kColour : Writers::kTexels, [&h, colour_staged, gopt] {
        return h.extra_images[1] ? cpc_image_write_png_rgb(h.image, h.extra_images[0], h.extra_images[1],
                                                           colour_staged.c_str(), &gopt)
                                 : cpc_image_write_png(h.image, colour_staged.c_str(), &gopt);
    });
    const std::string texture = std::filesystem::path(o.colour_path).filename().string();
    const std::string obj_staged = staged.path(o.obj_path);
    staging.stage_beside(obj_staged, o.mtl_path);
    writers.add(Writers::kObj, [&h, obj_staged, texture] { return cpc_atlas_write_obj(h.atlas, obj_staged.c_str(), texture.c_str()); });
}

// The preview's PNG, staged; its progress the only one shown while the outputs are written.
void write_preview(const Handles& h, const Options& o, Progress& progress, Staged& staged, Writers& writers) {
    cpc_preview_options vopt;
    cpc_preview_options_init(&vopt);
    vopt.view_size = o.view_size;
    vopt.views = o.views;
    vopt.max_memory = uint64_t(std::min(o.max_memory, 1.8e19));
    vopt.up = bake_options::kUpAxes.at(!o.up_name.empty() ? o.up_name : o.mesh_path.empty() ? "y" : "auto");
    if (!o.colour_map.empty()) vopt.colormap = o.colour_map.c_str();
    vopt.progress = report_progress;
    vopt.progress_user = &progress;
    const std::string png_staged = staged.path(o.preview_path);
    writers.add(Writers::kPreview, [&h, &progress, png_staged, vopt] {
        progress.begin("preview");
        const cpc_result r = h.extra_images[1] ? cpc_image_write_preview_rgb(h.image, h.extra_images[0], h.extra_images[1],
                                                                             h.atlas, png_staged.c_str(), &vopt)
                                               : cpc_image_write_preview(h.image, h.atlas, png_staged.c_str(), &vopt);
        progress.end();
        return r;
    });
}

// The texture baked and every output written: each under a temporary name first, written at
// once (the mesh's files while the texture is baked); renamed together at the end, or none is.
// The write's seconds run from the first output's start to the last one's end.
void bake_and_write(Handles& h, const Options& o, Progress& progress, Measures& m) {
    bake_outputs::OutputSet staging;
    Staged staged(staging);
    Writers writers;
    cpc_ply_options popt;
    cpc_ply_options_init(&popt);
    popt.ascii = o.ascii ? 1 : 0;
    if (!o.colour_map.empty()) popt.colormap = o.colour_map.c_str();
    cancel_point();
    bake_outputs::StreamedOutput streamed;
    const std::string ply_staged = o.to_stdout ? stream_path(streamed) : staged.path(o.output);
    writers.add(Writers::kPly, [&h, ply_staged, popt] {
        return h.atlas ? cpc_atlas_write_ply(h.atlas, h.field, ply_staged.c_str(), &popt)
                       : cpc_field_write_ply(h.field, ply_staged.c_str(), &popt);
    });
    if (!o.atlas_path.empty()) write_atlas_files(h, o, staging, staged, writers);
    if (!o.preview_path.empty()) write_preview(h, o, progress, staged, writers);
    if (!o.gltf_path.empty()) {
        cpc_gltf_options gopt;
        cpc_gltf_options_init(&gopt);
        if (!o.colour_map.empty()) gopt.colormap = o.colour_map.c_str();
        const std::string glb_staged = staged.path(o.gltf_path);
        writers.add(Writers::kTexels, [&h, glb_staged, gopt] { return cpc_field_write_gltf(h.field, h.atlas, h.image, glb_staged.c_str(), &gopt); });
    }
    const auto t_write = std::chrono::steady_clock::now();
    writers.start(Writers::kPly);
    writers.start(Writers::kObj);
    if (o.baking) bake_images(h, o, progress, m);
    writers.finish(staged);
    m.seconds_write = seconds_since(t_write);
    if (!o.save_preset_path.empty()) staged.text(o.save_preset_path, o.preset_text);
    cancel_point();
    if (o.to_stdout) send(streamed);
    staged.commit();
}

// The summary of the run, on stdout (stderr when stdout holds the PLY).
void report(const Handles& h, const Options& o, const bake_run::SynthesisStrategy& strategy, const Measures& m) {
    cpc_field_report rep;
    cpc_field_report_init(&rep);
    check(cpc_field_get_report(h.field, &rep));
    strategy.amend(rep);
    cpc_field_stats st;
    cpc_field_stats_init(&st);
    check(cpc_field_get_stats(h.field, CPC_QUANTITY_LNQ, &st));
    double p1 = 0, p99 = 0;
    check(cpc_field_get_percentile(h.field, CPC_QUANTITY_LNQ, 1.0, &p1));
    check(cpc_field_get_percentile(h.field, CPC_QUANTITY_LNQ, 99.0, &p99));
    const double seconds_total = seconds_since(m.start);
    bake_report::Facts facts{};
    facts.params = o.model.params, facts.info = m.info, facts.rep = rep, facts.st = st, facts.ainfo = m.ainfo;
    facts.iinfo = m.iinfo;
    facts.atlas = h.atlas != nullptr;
    facts.p1 = p1, facts.p99 = p99;
    facts.law = o.model.law, facts.pattern = o.model.pattern, facts.metric = o.model.metric;
    facts.centres = o.model.centres;
    facts.bake = o.bake_name, facts.mesh_path = o.mesh_path, facts.mesh_name = o.mesh_name;
    facts.ply = o.output, facts.atlas_path = o.atlas_path, facts.obj_path = o.obj_path;
    facts.colour_path = o.colour_path;
    facts.preview_path = o.preview_path, facts.gltf_path = o.gltf_path;
    facts.curvature_density = o.curvature_density, facts.displace = o.displace, facts.engine_text = m.engine_text;
    facts.seconds_context = m.seconds_context, facts.seconds_load = m.seconds_load;
    facts.seconds_write = m.seconds_write;
    facts.seconds_total = seconds_total;
    facts.coincident_vertices = m.coincident_vertices, facts.unmapped_share = m.unmapped_share;
    strategy.describe(facts);
    bake_report::print(o.to_stdout ? stderr : stdout, facts, o.json, o.quiet);  // stdout holds the PLY alone
    for (const std::string& w : bake_report::run_warnings(m.info, m.coincident_vertices, p1, p99))
        std::fprintf(stderr, "cpc-bake: warning: %s\n", w.c_str());
    std::cout.flush();
    if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
        throw Failure{CPC_ERROR_FILE_WRITE, std::string("the outputs are written, but the summary could not be "
                                                        "written to standard output: ") + std::strerror(errno)};
}

// A failure said with its remedy; its exit code.
int failed(Failure& f, const Options& o, bool root) {
    if (f.code == CPC_ERROR_CANCELLED && bake_outputs::interrupted())
        f.message = std::string("cancelled by ") + (bake_outputs::interrupting_signal() == SIGINT ? "SIGINT" : "SIGTERM") +
                    ": no output written";
    if (f.code == CPC_ERROR_TOO_MUCH_WORK)
        f.message += f.message.find("memory") != std::string::npos
                         ? "; --max-memory raises the limit"
                         : "; --max-work and --max-multipliers raise the limits";
    // The hint names the flags of the units in force: `--l 10` is lowered by --l, not --l-edges.
    const bool l_abs = o.model.l_absolute, L_abs = o.model.L_absolute;
    if (f.message.find("l must be smaller than L") != std::string::npos && !(l_abs && L_abs))
        f.message += std::string(": for this mesh, lower ") + (l_abs ? "--l" : "--l-edges") + " or raise " +
                     (L_abs ? "--L" : "--L-frac") + (l_abs || L_abs ? "" : " (or give --l and --L in mesh units)");
    // Every rank of an MPI job fails together; the one that failed and rank 0 say so.
    if (root || f.message.find("another rank") == std::string::npos)
        say("%s", f.message.c_str());
    return exit_code_for(f.code);
}

}  // namespace

int list_devices() {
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

int run(Options& o, bake_run::SynthesisStrategy& strategy) {
    const bool root = strategy.root();
    if (const int refused = check_outputs(o, root); refused != bake_options::kGoOn) return refused;
    Handles h;
    VertexInputs inputs;
    bake_outputs::install_signal_handlers();
    try {
        Measures m;
        open(h, o, strategy.holds_mesh(), m);
        set_parameters(o, h.mesh, m.info, strategy.holds_mesh(), inputs);
        Progress progress;
        progress.bar = !o.quiet && isatty(fileno(stderr));
        progress.lines = !o.quiet && !progress.bar;
        progress.eager = o.show_progress;
        o.model.params.progress = report_progress;
        o.model.params.progress_user = &progress;
        AtlasJob atlas_job;
        if (atlas_alongside(o, strategy)) atlas_job.start(h.ctx, h.mesh, o, progress);
        synthesize(h, o, strategy, progress, m.info);
        if (o.baking) take_atlas(h, o, atlas_job, progress, m);
        bake_and_write(h, o, progress, m);
        report(h, o, strategy, m);
    } catch (const Done&) {
    } catch (Failure& f) {
        return failed(f, o, root);
    } catch (const std::exception& e) {
        say("%s", e.what());
        return kFailure;
    }
    return kOk;
}

}  // namespace bake_pipeline
