# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(libcpc VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ABI number of libcpc.so; bump when a released signature or struct layout changes.
set(CPC_SOVERSION 0)
# The version above is the only one: the public header, the tools' --version, the CMake and
# pkg-config packages and the Debian packages all read it.
configure_file(cmake/cpc_version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/include/cpc_version.h @ONLY)

option(CPC_BUILD_TESTS "Build the test suite" ON)
option(CPC_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)

find_package(OpenMesh REQUIRED)
# OBJ files are read by tinyobjloader, in double precision (Debian: libtinyobjloader-dev).
find_package(tinyobjloader REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(OpenCL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(Threads REQUIRED)
# Packed meshes carry an xxHash checksum (Debian: libxxhash-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
# The EXR's ZIP chunks are deflated by libdeflate (Debian: libdeflate-dev).
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# OpenCL C sources, embedded as string constants, in the order they are compiled (each uses the
# ones before it).
set(CPC_KERNELS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/cascade.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/metric.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/orientation.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/fronts.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/item.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/group.cl)
set(CPC_KERNELS_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/kernel_sources.cpp)
string(REPLACE ";" "|" CPC_KERNELS_ARG "${CPC_KERNELS}")
add_custom_command(
  OUTPUT ${CPC_KERNELS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CPC_KERNELS_CPP} -DINPUTS=${CPC_KERNELS_ARG}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/kernels/embed.cmake
  VERBATIM
  DEPENDS ${CPC_KERNELS} ${CMAKE_CURRENT_SOURCE_DIR}/kernels/embed.cmake
  COMMENT "Embedding OpenCL kernels")

# The library's code as modules, one static library each, whose links encode the layering
# (ARCHITECTURE.md): a module sees its own headers and those of the modules it links, and no
# others, so an include against the layers fails to build.  Each module's headers are staged
# as <build>/modules/<name>/<name>, a link to src/<name>; src/ itself is on no include path.
# libcpc.so is the modules' objects together; the white-box tests link the modules they test.
set(CPC_MODULES)
function(cpc_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;DEPENDS;LIBRARIES")
  set(stage ${CMAKE_CURRENT_BINARY_DIR}/modules/${name})
  file(MAKE_DIRECTORY ${stage})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/src/${name} ${stage}/${name} SYMBOLIC)
  if(arg_SOURCES)
    add_library(cpc_${name} STATIC ${arg_SOURCES})
    target_include_directories(cpc_${name} PUBLIC ${stage})
    target_link_libraries(cpc_${name} PUBLIC ${arg_DEPENDS} ${arg_LIBRARIES})
    target_compile_definitions(cpc_${name} PRIVATE CPC_BUILDING_LIBRARY)
    # The shared process code must round exactly as OpenCL does with FP_CONTRACT OFF.
    target_compile_options(cpc_${name} PRIVATE -Wall -Wextra -Wno-unused-parameter -ffp-contract=off)
    set_target_properties(cpc_${name} PROPERTIES
      POSITION_INDEPENDENT_CODE ON
      CXX_VISIBILITY_PRESET hidden
      VISIBILITY_INLINES_HIDDEN ON)
    set(CPC_MODULES ${CPC_MODULES} cpc_${name} PARENT_SCOPE)
  else()  # headers only
    add_library(cpc_${name} INTERFACE)
    target_include_directories(cpc_${name} INTERFACE ${stage})
    target_link_libraries(cpc_${name} INTERFACE ${arg_DEPENDS} ${arg_LIBRARIES})
  endif()
endfunction()

# Below everything: errors, threads, random numbers, the kernels' shared C code, the public
# header's types.
cpc_module(util LIBRARIES Threads::Threads)
target_include_directories(cpc_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated/include ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_compile_definitions(cpc_util INTERFACE CL_TARGET_OPENCL_VERSION=120)

cpc_module(mesh DEPENDS cpc_util LIBRARIES OpenMeshCore tinyobjloader::tinyobjloader_double PkgConfig::XXHASH SOURCES
  src/mesh/mesh_data.cpp
  src/mesh/curve.cpp
  src/mesh/corner_angles.cpp
  src/mesh/differential.cpp
  src/mesh/generators.cpp
  src/mesh/loader.cpp
  src/mesh/input_files.cpp
  src/mesh/file_checks.cpp
  src/mesh/ply_reader.cpp
  src/mesh/maps.cpp
  src/mesh/blocks.cpp
  src/mesh/pack.cpp
)
cpc_module(process DEPENDS cpc_util SOURCES
  src/process/law.cpp
  src/process/cascade.cpp
)
cpc_module(geodesic DEPENDS cpc_mesh cpc_util SOURCES
  src/geodesic/bounded_front.cpp
)
cpc_module(engine DEPENDS cpc_geodesic cpc_process cpc_mesh cpc_util SOURCES
  src/engine/reference_engine.cpp
  src/engine/orientation.cpp
  src/engine/multi_engine.cpp
  src/engine/synthesis.cpp
)
cpc_module(io DEPENDS cpc_mesh cpc_util LIBRARIES PNG::PNG TinyGLTF::TinyGLTF OpenEXR::OpenEXR OpenEXR::OpenEXRCore
  PkgConfig::DEFLATE SOURCES
  src/io/atomic_file.cpp
  src/io/colormap.cpp
  src/io/corner_pairs.cpp
  src/io/ply_writer.cpp
  src/io/obj_writer.cpp
  src/io/png_writer.cpp
  src/io/gltf_writer.cpp
  src/io/exr_writer.cpp
  src/io/preview.cpp
)
cpc_module(opencl DEPENDS cpc_engine cpc_io cpc_util LIBRARIES OpenCL::OpenCL SOURCES
  src/opencl/runtime.cpp
  src/opencl/program.cpp
  src/opencl/handles.cpp
  src/opencl/device_mesh.cpp
  src/opencl/auto_engine.cpp
  src/opencl/opencl_engine.cpp
  ${CPC_KERNELS_CPP}
)
cpc_module(bake DEPENDS cpc_engine cpc_geodesic cpc_io cpc_process cpc_mesh cpc_util
  LIBRARIES Eigen3::Eigen OpenEXR::OpenEXR SOURCES
  src/bake/uv_islands.cpp
  src/bake/charts.cpp
  src/bake/flattening.cpp
  src/bake/footprints.cpp
  src/bake/packing.cpp
  src/bake/measure.cpp
  src/bake/atlas.cpp
  src/bake/texel_map.cpp
  src/bake/bake.cpp
)
# LSCM's complex products without C99's recovery of infinities from NaN results (GCC's
# -fcx-fortran-rules): the same bits for finite values, and a non-finite solve is refused either
# way; the flattening's factorisation runs a third fewer instructions without the checks.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fcx-fortran-rules CPC_HAVE_CX_FORTRAN_RULES)
if(CPC_HAVE_CX_FORTRAN_RULES)
  set_source_files_properties(src/bake/flattening.cpp PROPERTIES COMPILE_OPTIONS -fcx-fortran-rules)
endif()
cpc_module(fit DEPENDS cpc_geodesic cpc_io cpc_mesh cpc_util LIBRARIES PNG::PNG OpenEXR::OpenEXR SOURCES
  src/fit/disk_covariance.cpp
  src/fit/laws.cpp
  src/fit/sampling.cpp
  src/fit/fit.cpp
  src/fit/image_input.cpp
)
# The C boundary, over all of them; nothing depends on it but the shared library.
cpc_module(api DEPENDS cpc_bake cpc_fit cpc_opencl cpc_engine cpc_geodesic cpc_io cpc_process cpc_mesh cpc_util
  SOURCES
  src/api/context.cpp
  src/api/mesh.cpp
  src/api/field.cpp
  src/api/atlas.cpp
  src/api/clients.cpp
  src/api/limits.cpp
  src/api/fit.cpp
)
# The ABI check (tests/abi) reads the public types from the debug information of the C boundary.
# Paths in it are relative to the source tree, so the baseline is the same on every machine
# (the staged headers map back to src/ first; ccache's base_dir writes them relative).
set(cpc_debug_maps)
foreach(m util mesh process geodesic engine io opencl bake fit api)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/src/${m})
  list(APPEND cpc_debug_maps "-fdebug-prefix-map=${CMAKE_CURRENT_BINARY_DIR}/modules/${m}/${m}=./src/${m}"
    "-fdebug-prefix-map=modules/${m}/${m}=${rel}")
endforeach()
set_source_files_properties(src/api/context.cpp src/api/mesh.cpp src/api/field.cpp src/api/atlas.cpp src/api/clients.cpp
  src/api/fit.cpp PROPERTIES COMPILE_OPTIONS "-g;-fdebug-prefix-map=${CMAKE_CURRENT_SOURCE_DIR}=.;${cpc_debug_maps}")
# Everything the library is made of, for executables that link the internals whole (the fuzzers).
add_library(cpc_core INTERFACE)
target_link_libraries(cpc_core INTERFACE cpc_api)

list(TRANSFORM CPC_MODULES REPLACE "(.+)" "$<TARGET_OBJECTS:\\1>" OUTPUT_VARIABLE cpc_module_objects)
add_library(cpc SHARED ${cpc_module_objects})
target_include_directories(cpc PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>)
target_link_libraries(cpc PRIVATE OpenMeshCore tinyobjloader::tinyobjloader_double OpenCL::OpenCL Threads::Threads OpenEXR::OpenEXR PNG::PNG
  PkgConfig::XXHASH TinyGLTF::TinyGLTF OpenEXR::OpenEXRCore PkgConfig::DEFLATE)
set_target_properties(cpc PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${CPC_SOVERSION}
  LINKER_LANGUAGE CXX
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/api/export.map)
target_link_options(cpc PRIVATE
  "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/api/export.map"
  "LINKER:--no-undefined")

add_library(cpc::cpc ALIAS cpc)
include(GNUInstallDirs)

foreach(tool cpc-bake cpc-bench cpc-analyze cpc-fit)
  add_executable(${tool} tools/${tool}.cpp)
  target_link_libraries(${tool} PRIVATE cpc CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(${tool} PRIVATE -Wall -Wextra)
  set_target_properties(${tool} PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endforeach()
# cpc-bake's outputs, committed together, and its signals; the model's flags, one table for the tools.
target_sources(cpc-bake PRIVATE tools/bake_run.cpp tools/bake_options.cpp tools/bake_pipeline.cpp tools/bake_outputs.cpp tools/bake_report.cpp tools/model_flags.cpp)
target_sources(cpc-analyze PRIVATE tools/model_flags.cpp)
target_sources(cpc-fit PRIVATE tools/model_flags.cpp)

# The distributed driver: optional, and the library stays free of MPI.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  add_executable(cpc-bake-mpi tools/cpc-bake-mpi.cpp tools/bake_run.cpp tools/bake_options.cpp tools/bake_pipeline.cpp tools/bake_mpi.cpp tools/bake_outputs.cpp tools/bake_report.cpp
    tools/model_flags.cpp)
  target_link_libraries(cpc-bake-mpi PRIVATE cpc CLI11::CLI11 nlohmann_json::nlohmann_json MPI::MPI_C)
  target_compile_options(cpc-bake-mpi PRIVATE -Wall -Wextra)
  set_target_properties(cpc-bake-mpi PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS cpc-bake-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT mpi)
else()
  message(STATUS "MPI not found: cpc-bake-mpi is not built")
endif()

if(CPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(CPC_BUILD_FUZZERS)
  foreach(target fuzz_mesh_load fuzz_mesh_create fuzz_synthesize fuzz_mesh_unpack)
    add_executable(${target} tests/fuzz/${target}.cpp)
    # The library's objects linked in: clang puts the sanitizer runtimes in executables only.
    target_link_libraries(${target} PRIVATE cpc_core)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    # The sanitizer runtime linked in whole: libFuzzer pulls libstdc++ in ahead of a shared one.
    target_link_options(${target} PRIVATE -fsanitize=fuzzer -static-libsan)
  endforeach()
endif()

# Installation: the library, the header, the tools, a CMake package (cpc::cpc) and pkg-config.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
target_include_directories(cpc PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Components: runtime (the library), dev (what builds against it), tools, mpi (cmake/packaging.cmake).
install(TARGETS cpc EXPORT cpcTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS cpc-bake cpc-bench cpc-analyze cpc-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
install(DIRECTORY tools/presets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/libcpc/presets COMPONENT tools)
install(FILES include/cpc.h ${CMAKE_CURRENT_BINARY_DIR}/generated/include/cpc_version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
install(FILES tests/abi/libcpc.so.${CPC_SOVERSION}.abi DESTINATION ${CMAKE_INSTALL_DATADIR}/libcpc/abi COMPONENT dev)
install(EXPORT cpcTargets NAMESPACE cpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpc COMPONENT dev)
# The build tree as a package too (cpc_DIR=build), e.g. for the Python package.
export(EXPORT cpcTargets NAMESPACE cpc:: FILE ${CMAKE_CURRENT_BINARY_DIR}/cpcTargets.cmake)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cpcConfig.cmake.in
  "@PACKAGE_INIT@\ninclude(\"\${CMAKE_CURRENT_LIST_DIR}/cpcTargets.cmake\")\ncheck_required_components(cpc)\n")
configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/cpcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cpcConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpc)
# 0.x: minor versions may break the ABI (the SONAME says so); from 1.0 on, the major.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cpcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cpcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/cpcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpc COMPONENT dev)
# The prefix relative to the .pc file, so that an unpacked or relocated tree works (multiarch
# library folders included).
file(RELATIVE_PATH CPC_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" CPC_PC_TO_PREFIX "${CPC_PC_TO_PREFIX}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cpc.pc.in
  "prefix=\${pcfiledir}/@CPC_PC_TO_PREFIX@\nlibdir=\${prefix}/@CMAKE_INSTALL_LIBDIR@\nincludedir=\${prefix}/@CMAKE_INSTALL_INCLUDEDIR@\n\n"
  "Name: cpc\nDescription: compound Poisson cascade textures on triangle meshes\nVersion: @PROJECT_VERSION@\n"
  "Libs: -L\${libdir} -lcpc\nCflags: -I\${includedir}\n")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/cpc.pc.in ${CMAKE_CURRENT_BINARY_DIR}/cpc.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cpc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)
include(cmake/manpages.cmake)
include(cmake/packaging.cmake)
