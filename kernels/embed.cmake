# SPDX-License-Identifier: Apache-2.0
# Turns the OpenCL sources into a C++ file of string constants, at build time,
# so the library never reads the source tree when it runs.
# Usage: cmake -DOUTPUT=<file.cpp> -DINPUTS="a.cl|b.cl" -P embed.cmake
set(body "// Generated from kernels/*.cl by kernels/embed.cmake; do not edit.\n")
string(APPEND body "#include \"opencl/kernel_sources.hpp\"\n\nnamespace cpc {\n\n")
string(APPEND body "const std::vector<KernelSource>& kernel_sources() {\n")
string(APPEND body "    static const std::vector<KernelSource> sources = {\n")
string(REPLACE "|" ";" inputs "${INPUTS}")
foreach(input IN LISTS inputs)
  file(READ "${input}" text)
  get_filename_component(name "${input}" NAME)
  string(APPEND body "        {\"${name}\", R\"cpc_kernel(${text})cpc_kernel\"},\n")
endforeach()
string(APPEND body "    };\n    return sources;\n}\n\n}  // namespace cpc\n")
file(WRITE "${OUTPUT}.tmp" "${body}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
