// SPDX-License-Identifier: Apache-2.0
#include "opencl/program.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "io/atomic_file.hpp"
#include "util/error.hpp"

namespace cpc::ocl {
namespace {

uint64_t fnv1a(const std::string& text, uint64_t h = 1469598103934665603ull) {
    for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    return h;
}

cl_program try_binary(cl_context context, const DeviceEntry& device, const std::string& path,
                      const std::string& options) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return nullptr;
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.empty()) return nullptr;
    const unsigned char* data = bytes.data();
    const size_t size = bytes.size();
    cl_int status = CL_SUCCESS, binary_status = CL_SUCCESS;
    cl_program p = clCreateProgramWithBinary(context, 1, &device.device, &size, &data, &binary_status, &status);
    if (status != CL_SUCCESS || binary_status != CL_SUCCESS) {
        if (p) clReleaseProgram(p);
        return nullptr;
    }
    if (clBuildProgram(p, 1, &device.device, options.c_str(), nullptr, nullptr) != CL_SUCCESS) {
        clReleaseProgram(p);
        return nullptr;  // a stale or foreign binary: rebuild from source
    }
    return p;
}

void store_binary(cl_program program, const std::string& path) {
    size_t size = 0;
    if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) != CL_SUCCESS || !size)
        return;
    std::vector<unsigned char> bytes(size);
    unsigned char* data = bytes.data();
    if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof data, &data, nullptr) != CL_SUCCESS) return;
    try {
        std::filesystem::create_directories(std::filesystem::path(path).parent_path());
        write_file_atomically(path, [&](std::FILE* f) { return std::fwrite(data, 1, size, f) == size; });
    } catch (...) {
        // The cache is an optimisation: a read-only home must not fail a synthesis.
    }
}

}  // namespace

std::string build_log(cl_program program, cl_device_id device) {
    size_t size = 0;
    clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
    std::string log(size, '\0');
    if (size) clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, size, log.data(), nullptr);
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
}

std::string cache_directory() {
    if (const char* dir = std::getenv("CPC_CACHE_DIR")) {
        const std::string d = dir;
        if (d == "off" || d == "0" || d.empty()) return "";
        return d;
    }
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::string(xdg) + "/libcpc";
    if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/libcpc";
    return "";
}

BuildResult build_program(cl_context context, const DeviceEntry& device, const std::string& source,
                          const std::string& defines, const std::string& options) {
    BuildResult result;
    const std::string full = defines + source;
    const std::string dir = cache_directory();
    if (!dir.empty()) {
        uint64_t key = fnv1a(device.platform_name + '\n' + device.platform_version + '\n' + device.name + '\n' +
                             device.driver_version + '\n' + options + '\n');
        key = fnv1a(full, key);
        char name[32];
        std::snprintf(name, sizeof name, "%016llx.bin", (unsigned long long)key);
        result.cache_path = dir + "/" + name;
        if (cl_program p = try_binary(context, device, result.cache_path, options)) {
            result.program = p;
            result.from_cache = true;
            return result;
        }
    }
    const char* text = full.c_str();
    cl_int status = CL_SUCCESS;
    cl_program p = clCreateProgramWithSource(context, 1, &text, nullptr, &status);
    check(status, "clCreateProgramWithSource");
    status = clBuildProgram(p, 1, &device.device, options.c_str(), nullptr, nullptr);
    if (status != CL_SUCCESS) {
        const std::string log = build_log(p, device.device);
        clReleaseProgram(p);
        fail(CPC_ERROR_DEVICE, std::string("OpenCL program build failed (") + status_name(status) + ") on " +
                                   device.name + ":\n" + log);
    }
    if (!result.cache_path.empty()) store_binary(p, result.cache_path);
    result.program = p;
    return result;
}

}  // namespace cpc::ocl
