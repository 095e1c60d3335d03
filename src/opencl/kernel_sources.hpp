// SPDX-License-Identifier: Apache-2.0
// The OpenCL C sources of kernels/, embedded into the library at build time
// (kernels/embed.cmake), in the order they are compiled.
#pragma once

#include <string>
#include <vector>

namespace cpc {

struct KernelSource {
    const char* name;  // file name in kernels/
    const char* text;
};

const std::vector<KernelSource>& kernel_sources();

}  // namespace cpc
