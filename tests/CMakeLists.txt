# SPDX-License-Identifier: Apache-2.0
find_package(Catch2 REQUIRED)
include(Catch)

# Real scans live beside the repository; tests that need them skip when absent.
get_filename_component(CPC_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" ABSOLUTE)

# White-box tests of the internals, grouped by the module each tests: a group compiles against
# that module's headers and those of the modules below it, nothing else.
set(cpc_unit_defs CPC_SHARED_MESHES="${CPC_SHARED_MESHES}" CPC_KERNELS_DIR="${PROJECT_SOURCE_DIR}/kernels"
  CPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set(cpc_unit_groups)
function(cpc_unit_group module)
  add_library(cpc_unit_${module} OBJECT ${ARGN})
  target_link_libraries(cpc_unit_${module} PRIVATE cpc_${module} Catch2::Catch2)
  target_compile_definitions(cpc_unit_${module} PRIVATE ${cpc_unit_defs})
  set(cpc_unit_groups ${cpc_unit_groups} cpc_unit_${module} PARENT_SCOPE)
endfunction()
cpc_unit_group(util
  test_percentile.cpp
)
cpc_unit_group(mesh
  test_loader.cpp
)
cpc_unit_group(process
  test_process.cpp
)
cpc_unit_group(geodesic
  test_geodesic.cpp
  test_front_angles.cpp
)
cpc_unit_group(engine
  test_statistics.cpp
  test_maps.cpp
)
cpc_unit_group(io
  test_mesh.cpp
)
cpc_unit_group(opencl
  test_opencl.cpp
  test_engine.cpp
)
cpc_unit_group(bake
  test_atlas.cpp
  test_bake.cpp
  test_bake_io.cpp
  test_preview.cpp
)
# These also drive the C API, on the internals they check.
cpc_unit_group(api
  test_mesh_handles.cpp
  test_orientation.cpp
  test_curvature.cpp
  test_displace.cpp
)
add_executable(cpc_unit_tests main.cpp support.cpp)
# The tests read PLY files through the library's one PLY reader (mesh/ply_reader.hpp), behind
# support.hpp: the black-box tests still include cpc.h and support.hpp only.
add_library(cpc_test_ply STATIC support_ply.cpp)
target_link_libraries(cpc_test_ply PRIVATE cpc_mesh)
target_link_libraries(cpc_unit_tests PRIVATE cpc_test_ply)
target_link_libraries(cpc_unit_tests PRIVATE ${cpc_unit_groups} cpc_api Catch2::Catch2)
target_compile_definitions(cpc_unit_tests PRIVATE ${cpc_unit_defs})
catch_discover_tests(cpc_unit_tests TEST_PREFIX "unit:")

# Black-box tests through the shared library and the CLI, as users see them.
add_executable(cpc_api_tests main.cpp support.cpp test_api.cpp test_atlas_api.cpp test_cli.cpp test_pieces.cpp
  test_fit.cpp test_limits.cpp)
# OpenEXR to read the atlases back.
target_link_libraries(cpc_api_tests PRIVATE cpc cpc_test_ply Catch2::Catch2 OpenEXR::OpenEXR PNG::PNG)
target_compile_definitions(cpc_api_tests PRIVATE
  CPC_SHARED_MESHES="${CPC_SHARED_MESHES}"
  CPC_BAKE="$<TARGET_FILE:cpc-bake>"
  CPC_PEAK_RSS="$<TARGET_FILE:cpc_peak_rss>"
  CPC_PRESETS="${PROJECT_SOURCE_DIR}/tools/presets")
# Runs a program and reports its own peak resident memory (peak_rss.c).
add_executable(cpc_peak_rss peak_rss.c)
add_dependencies(cpc_api_tests cpc-bake cpc-analyze cpc-fit cpc_peak_rss)
catch_discover_tests(cpc_api_tests TEST_PREFIX "api:")
# PoCL shows two CPU devices when asked: the multi-device engine on real devices.
add_test(NAME "multi-device:a context over two PoCL devices gives one device's texture"
  COMMAND cpc_api_tests "a context over several devices gives one device's texture")
set_tests_properties("multi-device:a context over two PoCL devices gives one device's texture"
  PROPERTIES ENVIRONMENT "POCL_DEVICES=pthread pthread;CPC_TEST_DEVICES=2")

# cpc-bake killed at random (seeded) points of its runs: the previous outputs or the new set, never a mix.
add_test(NAME "chaos:cpc-bake killed by SIGINT, SIGTERM or SIGKILL leaves the old outputs or the whole new set"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/chaos_signals.sh $<TARGET_FILE:cpc-bake> 20 19)
set_tests_properties("chaos:cpc-bake killed by SIGINT, SIGTERM or SIGKILL leaves the old outputs or the whole new set"
  PROPERTIES TIMEOUT 120)

# The layering holds: each entry compiles one include, through the module that makes it, and
# expects the compiler to find (allowed) or not find (forbidden) the header.
set(cpc_layering_cases
  "engine|engine/engine.hpp|allowed" "engine|mesh/mesh_data.hpp|allowed" "api|api/handles.hpp|allowed"
  "mesh|engine/engine.hpp|forbidden" "geodesic|process/cascade.hpp|forbidden" "engine|opencl/runtime.hpp|forbidden"
  "io|bake/atlas.hpp|forbidden" "bake|api/handles.hpp|forbidden" "util|mesh/mesh_data.hpp|forbidden"
  "public|mesh/mesh_data.hpp|forbidden")
foreach(c IN LISTS cpc_layering_cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 module)
  list(GET parts 1 header)
  list(GET parts 2 verdict)
  string(MAKE_C_IDENTIFIER "cpc_layering_${module}_${header}" target)
  add_library(${target} OBJECT EXCLUDE_FROM_ALL layering/include_one.cpp)
  target_compile_definitions(${target} PRIVATE CPC_LAYERING_HEADER="${header}")
  if(module STREQUAL "public")  # what a black-box test or a user sees: the shared library
    target_link_libraries(${target} PRIVATE cpc)
  else()
    target_link_libraries(${target} PRIVATE cpc_${module})
  endif()
  set(name "layering:${module} ${verdict} to include ${header}")
  add_test(NAME "${name}" COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target ${target})
  if(verdict STREQUAL "allowed")
    set_tests_properties("${name}" PROPERTIES FAIL_REGULAR_EXPRESSION "No such file;file not found")
  else()
    # gcc's words, then clang's (the sanitized build)
    set_tests_properties("${name}" PROPERTIES PASS_REGULAR_EXPRESSION
      "${header}: No such file or directory;'${header}' file not found")
  endif()
  set_tests_properties("${name}" PROPERTIES RESOURCE_LOCK cpc_build_tree)
endforeach()

# The public header must be plain C99.
add_executable(cpc_c99 c99_header.c)
target_link_libraries(cpc_c99 PRIVATE cpc)
set_target_properties(cpc_c99 PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(cpc_c99 PRIVATE -Wall -Wextra -pedantic -Werror)
add_test(NAME c99:header_compiles_and_runs COMMAND cpc_c99)

# The installed package, used from outside the tree (CMake package and pkg-config).
add_test(NAME install:consumer_builds_against_the_installed_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
# The README's C API example, as printed, against the installed package.
add_test(NAME install:the_readme_c_example_compiles_and_writes_what_it_names
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/readme_example.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install:the_readme_c_example_compiles_and_writes_what_it_names PROPERTIES
  SKIP_REGULAR_EXPRESSION "SKIP:")

# The ABI against the committed baseline (abigail-tools).
add_test(NAME abi:matches_the_baseline
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/abi/check.sh $<TARGET_FILE:cpc> ${PROJECT_SOURCE_DIR})

# One version, from project(VERSION): each tool prints it, read from the library it runs on.
# The MPI driver's test is named mpi: as the other MPI runs, which the sanitized suite leaves out.
set(cpc_version_regex "${PROJECT_VERSION_MAJOR}\\.${PROJECT_VERSION_MINOR}\\.${PROJECT_VERSION_PATCH}")
foreach(tool cpc-bake cpc-bake-mpi cpc-analyze cpc-bench cpc-fit)
  if(TARGET ${tool})
    set(prefix version)
    if(tool STREQUAL "cpc-bake-mpi")
      set(prefix mpi)
    endif()
    add_test(NAME "${prefix}:${tool} --version prints the project's version" COMMAND ${tool} --version)
    set_tests_properties("${prefix}:${tool} --version prints the project's version" PROPERTIES
      PASS_REGULAR_EXPRESSION "^${tool} ${cpc_version_regex}\n$"
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endif()
endforeach()
add_test(NAME "version:CITATION.cff cites the project's version"
  COMMAND grep -qx "version: \"${PROJECT_VERSION}\"" ${PROJECT_SOURCE_DIR}/CITATION.cff)

# The distributed driver: the same texture on every number of ranks.
if(TARGET cpc-bake-mpi)
  find_program(CPC_MPIRUN NAMES mpirun mpiexec)
  set(cpc_mpi_cases
    "torus|builtin|--L,0.05"
    "icosphere graph vertex centres|builtin|--builtin,icosphere,--subdivisions,6,--metric,graph,--centres,vertex,--L,0.04"
    "bunny with a c map|${CPC_SHARED_MESHES}/bunny.obj|--L,0.04,--c-map,height:y:0.5:2"
    "camel head oriented|${CPC_SHARED_MESHES}/camelhead.obj|--L,0.04,--anisotropy,3")
  foreach(c IN LISTS cpc_mpi_cases)
    string(REPLACE "|" ";" parts "${c}")
    list(GET parts 0 name)
    list(GET parts 1 mesh)
    list(GET parts 2 flags)
    string(REPLACE "," ";" flags "${flags}")
    add_test(NAME "mpi:${name}: 1 to 4 ranks give one process's texture"
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_same_texture.sh $<TARGET_FILE:cpc-bake> $<TARGET_FILE:cpc-bake-mpi>
              ${mesh} ${flags})
    set_tests_properties("mpi:${name}: 1 to 4 ranks give one process's texture" PROPERTIES
      SKIP_REGULAR_EXPRESSION "SKIP:" RUN_SERIAL TRUE)
  endforeach()
endif()

# The table kernels on Oclgrind's simulated device, race and memory checked (tests/oclgrind.sh;
# label oclgrind): one entry per work-group size, one of contention, one of the fmm and euclidean
# fronts and one of the oriented graph fronts, so they run side by side.
foreach(wg 1 7 32 64 contention fmm euclidean oriented_graph)
  set(cpc_oclgrind_case "the table kernels under oclgrind with work-groups of ${wg} give the reference texture")
  if(wg STREQUAL "contention")
    set(cpc_oclgrind_case "the table kernels under oclgrind contend for slots and distances and give the reference texture")
  elseif(wg STREQUAL "oriented_graph")
    set(cpc_oclgrind_case "the oriented graph fronts of the table path under oclgrind give the reference texture")
  elseif(NOT wg MATCHES "^[0-9]+$")
    set(cpc_oclgrind_case "the ${wg} fronts of the table path under oclgrind give the reference texture")
  endif()
  add_test(NAME "oclgrind:${cpc_oclgrind_case}"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/oclgrind.sh $<TARGET_FILE:cpc_unit_tests> "${cpc_oclgrind_case}")
  set_tests_properties("oclgrind:${cpc_oclgrind_case}" PROPERTIES
    LABELS oclgrind SKIP_REGULAR_EXPRESSION "SKIP:" TIMEOUT 300)
  # Every entry runs both passes, --data-races and --uninitialized.  Oclgrind 21.10 sizes a
  # buffer's shadow by the last host store into its slot, so the engine writes buffers whole
  # there (ocl::Memory::whole_host_writes; README, "The kernels on a strict simulator").
endforeach()
# Each mutation of the work-group fronts (a barrier removed, an atomic_min made a plain store, the
# claimed-slot check dropped) fails the contention case (tools/oclgrind-mutations.sh).
add_test(NAME "oclgrind:each mutation of the work-group fronts is caught by the tier"
  COMMAND bash ${CMAKE_SOURCE_DIR}/tools/oclgrind-mutations.sh $<TARGET_FILE:cpc_unit_tests>)
set_tests_properties("oclgrind:each mutation of the work-group fronts is caught by the tier" PROPERTIES
  LABELS oclgrind SKIP_REGULAR_EXPRESSION "SKIP:" TIMEOUT 300)
# A real client: Blender opens the OBJ + MTL and the PLY cpc-bake writes.
add_test(NAME "blender:opens the OBJ with its colour texture and normals, and the PLY"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_opens_outputs.sh $<TARGET_FILE:cpc-bake>
          --builtin icosphere --subdivisions 3)
set_tests_properties("blender:opens the OBJ with its colour texture and normals, and the PLY" PROPERTIES
  SKIP_REGULAR_EXPRESSION "SKIP:")
