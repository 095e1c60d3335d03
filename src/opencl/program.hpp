// SPDX-License-Identifier: Apache-2.0
// Building the kernels for one device: the embedded sources with generated
// #defines, and a disk cache of built binaries keyed by device, driver,
// sources and options, so a second process does not compile again.
#pragma once

#include <string>

#include "opencl/runtime.hpp"

namespace cpc::ocl {

struct BuildResult {
    cl_program program = nullptr;  // owned by the caller (clReleaseProgram)
    bool from_cache = false;
    std::string cache_path;  // "" when caching is off
};

// The cache folder: $CPC_CACHE_DIR, else $XDG_CACHE_HOME/libcpc, else
// $HOME/.cache/libcpc; CPC_CACHE_DIR=off disables the cache.
std::string cache_directory();

// The device's build log of `program`, trailing newlines dropped ("" when there is none).
std::string build_log(cl_program program, cl_device_id device);

// Builds `source` (with `defines` prepended) for the device.  A build failure
// throws cpc::Error(CPC_ERROR_DEVICE) whose message carries the build log.
BuildResult build_program(cl_context context, const DeviceEntry& device, const std::string& source,
                          const std::string& defines, const std::string& options);

}  // namespace cpc::ocl
