// SPDX-License-Identifier: Apache-2.0
// Versions, result names, contexts and error reporting.
#include <cstdio>
#include <thread>

#include "api/boundary.hpp"
#include "opencl/auto_engine.hpp"
#include "opencl/runtime.hpp"

namespace cpc::api {
namespace {
thread_local std::string t_last_error;  // failures of calls given no usable context
}

cpc_result record_failure(cpc_context context, cpc_result code, const char* message) {
    std::string text = std::string(cpc_result_name(code)) + ": " + message;
    try {
        t_last_error = text;
        if (context) {
            {
                std::lock_guard<std::mutex> lock(context->error_mutex);
                context->last_error[std::this_thread::get_id()] = text;
            }
            if (context->options.error_callback)
                context->options.error_callback(context->options.error_user, code, text.c_str());
        }
    } catch (...) {
        // Out of memory while recording: the code still tells the caller.
    }
    return code;
}

const char* last_error(cpc_context context) {
    if (!context) return t_last_error.c_str();
    std::lock_guard<std::mutex> lock(context->error_mutex);
    auto it = context->last_error.find(std::this_thread::get_id());
    if (it == context->last_error.end()) return "";
    // Copied to thread-local storage so the string outlives the lock.
    thread_local std::string copy;
    copy = it->second;
    return copy.c_str();
}

}  // namespace cpc::api

extern "C" {

unsigned cpc_version_number(void) { return CPC_VERSION_NUMBER; }

const char* cpc_version_string(void) {
#define CPC_STR2(x) #x
#define CPC_STR(x) CPC_STR2(x)
    return CPC_STR(CPC_VERSION_MAJOR) "." CPC_STR(CPC_VERSION_MINOR) "." CPC_STR(CPC_VERSION_PATCH);
}

namespace {
struct ResultText {
    const char* name;
    const char* message;
};
const ResultText kResults[] = {
    {"CPC_SUCCESS", "success"},
    {"CPC_ERROR_NULL_ARGUMENT", "a required pointer or handle is NULL"},
    {"CPC_ERROR_STRUCT_SIZE", "a struct's size field is not set by its _init function"},
    {"CPC_ERROR_INVALID_PARAMETER", "a parameter is out of range"},
    {"CPC_ERROR_EMPTY_MESH", "the mesh has no vertices or no triangles"},
    {"CPC_ERROR_NONFINITE_VALUE", "a position or uv is NaN or infinite"},
    {"CPC_ERROR_INDEX_OUT_OF_RANGE", "a triangle names a vertex that does not exist"},
    {"CPC_ERROR_FILE_NOT_FOUND", "file not found"},
    {"CPC_ERROR_FILE_READ", "the file cannot be read"},
    {"CPC_ERROR_FILE_FORMAT", "unknown file format or malformed content"},
    {"CPC_ERROR_FILE_WRITE", "the output could not be written"},
    {"CPC_ERROR_OUT_OF_MEMORY", "out of memory"},
    {"CPC_ERROR_CANCELLED", "cancelled by the progress callback"},
    {"CPC_ERROR_UNSUPPORTED", "not supported by this build or device"},
    {"CPC_ERROR_BUFFER_TOO_SMALL", "the caller's buffer is too small"},
    {"CPC_ERROR_TOO_MUCH_WORK", "the expected work or memory exceeds a limit"},
    {"CPC_ERROR_NO_DEVICE", "no OpenCL platform or device matches the request"},
    {"CPC_ERROR_DEVICE", "an OpenCL call or program build failed"},
    {"CPC_ERROR_INTERNAL", "internal error"},
};
const ResultText* find_result(cpc_result r) {
    if (r < 0 || size_t(r) >= sizeof(kResults) / sizeof(kResults[0])) return nullptr;
    return &kResults[r];
}
}  // namespace

const char* cpc_result_name(cpc_result result) {
    const ResultText* t = find_result(result);
    return t ? t->name : "CPC_ERROR_UNKNOWN";
}

const char* cpc_result_message(cpc_result result) {
    const ResultText* t = find_result(result);
    return t ? t->message : "unknown result code";
}

static cpc_context_options default_context_options() {
    cpc_context_options o = cpc::api::sized<cpc_context_options>();
    o.engine = CPC_ENGINE_AUTO;
    o.threads = 0;
    o.device_index = -1;
    o.devices = nullptr;
    o.device_count = 0;
    return o;
}

cpc_result cpc_context_options_init(cpc_context_options* options) {
    return cpc::api::init_struct(options, default_context_options(), "options");
}

// The engine over options.devices: OpenCL on each, no fallback (the caller named them).
static std::unique_ptr<cpc::Engine> make_listed_engine(const cpc_context_options& o) {
    if (!o.devices) cpc::fail(CPC_ERROR_NULL_ARGUMENT, "options.devices is NULL but device_count is not 0");
    if (o.device_count > 64) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options.device_count is above 64");
    if (o.engine == CPC_ENGINE_REFERENCE)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options.devices names OpenCL devices but engine is REFERENCE");
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    for (size_t i = 0; i < o.device_count; ++i) {
        if (o.devices[i] < 0) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "options.devices holds a negative index");
        for (size_t j = 0; j < i; ++j)
            if (o.devices[j] == o.devices[i])
                cpc::fail(CPC_ERROR_INVALID_PARAMETER,
                          "options.devices names device " + std::to_string(o.devices[i]) + " twice");
        cpc::OpenCLTuning tuning;
        tuning.reference_for_metrics = o.engine == CPC_ENGINE_AUTO;
        engines.push_back(cpc::make_opencl_engine(o.devices[i], tuning));
    }
    return o.device_count == 1 ? std::move(engines.front()) : cpc::make_multi_engine(std::move(engines));
}

cpc_result cpc_context_create(const cpc_context_options* options, cpc_context* context) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    *context = nullptr;
    const cpc_context_options o =
        options ? cpc::api::read_struct(options, default_context_options(), "options") : default_context_options();
    if (o.engine != CPC_ENGINE_AUTO && o.engine != CPC_ENGINE_REFERENCE && o.engine != CPC_ENGINE_OPENCL)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "unknown engine kind " + std::to_string(o.engine));
    if (o.threads < 0 || o.threads > 4096)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "threads must be in [0, 4096] (0 = all hardware threads)");
    if (o.device_index < -1) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "device_index must be -1 (automatic) or >= 0");
    auto ctx = std::make_unique<cpc_context_s>();
    ctx->options = o;
    std::string fallback;
    if (o.device_count > 0) {
        ctx->engine = make_listed_engine(o);
    } else if (o.engine == CPC_ENGINE_OPENCL) {
        ctx->engine = cpc::make_opencl_engine(o.device_index);
    } else if (o.engine == CPC_ENGINE_AUTO) {
        // A device the caller named that is not there is their mistake, not a machine without OpenCL.
        if (o.device_index >= 0) cpc::ocl::require_device(cpc::ocl::list_devices(), o.device_index);
        try {
            // auto: each synthesis on the engine this machine's measured figures say is faster
            ctx->engine = cpc::make_auto_engine(cpc::make_opencl_engine(o.device_index), o.threads);
        } catch (const cpc::Error& e) {
            if (e.code() == CPC_ERROR_OUT_OF_MEMORY) throw;
            fallback = e.what();  // no usable OpenCL: the reference engine serves
        }
    }
    if (!ctx->engine) ctx->engine = cpc::make_reference_engine(o.threads);
    ctx->description = ctx->engine->description() + (fallback.empty() ? "" : " (" + fallback + ")");
    *context = ctx.release();
    CPC_END(nullptr)
}

cpc_result cpc_context_destroy(cpc_context* context) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    delete *context;
    *context = nullptr;
    CPC_END(nullptr)
}

const char* cpc_context_last_error(cpc_context context) {
    try {
        return cpc::api::last_error(context);
    } catch (...) {
        return "";
    }
}

cpc_result cpc_context_describe(cpc_context context, const char** text) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(text, "text");
    *text = context->description.c_str();
    CPC_END(context)
}

cpc_result cpc_device_get_count(size_t* count) {
    CPC_BEGIN
    cpc::api::require_handle(count, "count");
    *count = cpc::ocl::list_devices().size();
    CPC_END(nullptr)
}

cpc_result cpc_device_info_init(cpc_device_info* info) {
    return cpc::api::init_struct(info, cpc::api::sized<cpc_device_info>(), "info");
}

cpc_result cpc_device_get_info(size_t index, cpc_device_info* info) {
    CPC_BEGIN
    const auto devices = cpc::ocl::list_devices();
    if (index >= devices.size())
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "device " + std::to_string(index) + " does not exist (" +
                                                   std::to_string(devices.size()) + " found)");
    const auto& d = devices[index];
    cpc_device_info out = cpc::api::sized<cpc_device_info>();
    std::snprintf(out.name, sizeof out.name, "%s", d.name.c_str());
    std::snprintf(out.platform, sizeof out.platform, "%s", d.platform_name.c_str());
    std::snprintf(out.driver, sizeof out.driver, "%s", d.driver_version.c_str());
    out.is_gpu = d.gpu ? 1 : 0;
    out.supported = d.supported ? 1 : 0;
    cpc::api::write_struct(info, out, "info");
    CPC_END(nullptr)
}

const char* cpc_last_error(void) { return cpc_context_last_error(nullptr); }

cpc_result cpc_context_get_engine_name(cpc_context context, const char** name) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(name, "name");
    *name = context->engine->name();
    CPC_END(context)
}

}  // extern "C"
