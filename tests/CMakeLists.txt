# SPDX-License-Identifier: Apache-2.0
find_package(Catch2 REQUIRED)
include(Catch)

# Real scans live beside the repository; tests that need them skip when absent.
get_filename_component(CPC_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" ABSOLUTE)

# White-box tests of the internals, linked with the library's objects.
add_executable(cpc_unit_tests
  main.cpp
  support.cpp
  test_mesh.cpp
  test_loader.cpp
  test_process.cpp
  test_geodesic.cpp
  test_engine.cpp
  test_statistics.cpp
  test_opencl.cpp
  test_atlas.cpp
  test_bake.cpp
  test_bake_io.cpp
  test_preview.cpp
  test_maps.cpp
  test_orientation.cpp
  test_curvature.cpp
  test_displace.cpp
  test_percentile.cpp
)
target_link_libraries(cpc_unit_tests PRIVATE cpc_core Catch2::Catch2)
target_compile_definitions(cpc_unit_tests PRIVATE CPC_SHARED_MESHES="${CPC_SHARED_MESHES}"
  CPC_KERNELS_DIR="${PROJECT_SOURCE_DIR}/kernels" CPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(cpc_unit_tests TEST_PREFIX "unit:")

# Black-box tests through the shared library and the CLI, as users see them.
add_executable(cpc_api_tests main.cpp support.cpp test_api.cpp test_atlas_api.cpp test_cli.cpp test_pieces.cpp
  test_fit.cpp test_limits.cpp)
# OpenEXR to read the atlases back.
target_link_libraries(cpc_api_tests PRIVATE cpc Catch2::Catch2 OpenEXR::OpenEXR PNG::PNG)
target_include_directories(cpc_api_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(cpc_api_tests PRIVATE
  CPC_SHARED_MESHES="${CPC_SHARED_MESHES}"
  CPC_BAKE="$<TARGET_FILE:cpc-bake>"
  CPC_PRESETS="${PROJECT_SOURCE_DIR}/tools/presets")
add_dependencies(cpc_api_tests cpc-bake cpc-analyze cpc-fit)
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

# The public header must be plain C99.
add_executable(cpc_c99 c99_header.c)
target_link_libraries(cpc_c99 PRIVATE cpc)
set_target_properties(cpc_c99 PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(cpc_c99 PRIVATE -Wall -Wextra -pedantic -Werror)
add_test(NAME c99:header_compiles_and_runs COMMAND cpc_c99)

# The installed package, used from outside the tree (CMake package and pkg-config).
add_test(NAME install:consumer_builds_against_the_installed_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})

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
# label oclgrind): one entry per work-group size, so they run side by side.
foreach(wg 1 7 32 64)
  set(cpc_oclgrind_case "the table kernels under oclgrind with work-groups of ${wg} give the reference texture")
  add_test(NAME "oclgrind:${cpc_oclgrind_case}"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/oclgrind.sh $<TARGET_FILE:cpc_unit_tests> "${cpc_oclgrind_case}")
  set_tests_properties("oclgrind:${cpc_oclgrind_case}" PROPERTIES
    LABELS oclgrind SKIP_REGULAR_EXPRESSION "SKIP:" TIMEOUT 300)
endforeach()
# A real client: Blender opens the OBJ + MTL and the PLY cpc-bake writes.
add_test(NAME "blender:opens the OBJ with its colour texture and normals, and the PLY"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_opens_outputs.sh $<TARGET_FILE:cpc-bake>
          --builtin icosphere --subdivisions 3)
set_tests_properties("blender:opens the OBJ with its colour texture and normals, and the PLY" PROPERTIES
  SKIP_REGULAR_EXPRESSION "SKIP:")
