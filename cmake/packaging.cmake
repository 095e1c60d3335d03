# SPDX-License-Identifier: Apache-2.0
# Debian packages, built by `cpack -G DEB` (tools/package.sh): libcpc0 (the library),
# libcpc-dev (header, CMake package, pkg-config, ABI baseline), cpc-tools and, when MPI is found,
# cpc-tools-mpi.  Runtime dependencies are computed by dpkg-shlibdeps.
set(CPC_PACKAGE_CONTACT "libcpc maintainers <libcpc@example.org>" CACHE STRING
  "Maintainer of the Debian packages (name <address>)")

set(cpc_packages runtime libcpc${CPC_SOVERSION} dev libcpc-dev tools cpc-tools)
if(TARGET cpc-bake-mpi)
  list(APPEND cpc_packages mpi cpc-tools-mpi)
endif()

# Each package's /usr/share/doc: the copyright, and a Debian changelog pointing to CHANGELOG.md.
string(TIMESTAMP CPC_PACKAGE_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC)
set(cpc_debian ${CMAKE_CURRENT_BINARY_DIR}/debian)
configure_file(packaging/debian/copyright.in ${cpc_debian}/copyright @ONLY)
configure_file(packaging/debian/changelog.in ${cpc_debian}/changelog @ONLY)
execute_process(COMMAND gzip -9nc ${cpc_debian}/changelog OUTPUT_FILE ${cpc_debian}/changelog.gz
  RESULT_VARIABLE cpc_gzip_status)
if(NOT cpc_gzip_status EQUAL 0)
  message(FATAL_ERROR "gzip failed on ${cpc_debian}/changelog")
endif()
set(cpc_components)
while(cpc_packages)
  list(POP_FRONT cpc_packages component package)
  list(APPEND cpc_components ${component})
  string(TOUPPER ${component} c)
  set(CPACK_DEBIAN_${c}_PACKAGE_NAME ${package})
  install(FILES ${cpc_debian}/copyright ${cpc_debian}/changelog.gz
    DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/${package} COMPONENT ${component})
endwhile()
install(FILES packaging/debian/README.Debian DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/libcpc${CPC_SOVERSION}
  COMPONENT runtime)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME libcpc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "The libcpc authors")
set(CPACK_PACKAGE_CONTACT "${CPC_PACKAGE_CONTACT}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_COMPONENTS_ALL ${cpc_components})
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# libcpc.so.0 itself is found in the build tree; the packages' own dependencies are stated below.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${CMAKE_CURRENT_BINARY_DIR})
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS_POLICY ">=")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Component dependencies become Depends: libcpc0 (= version).
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)

# Descriptions: a synopsis, then what every package says, then what this one holds.
set(cpc_about "libcpc paints multifractal compound Poisson cascade textures directly on
triangle meshes, without a UV mapping, on OpenCL devices or on the CPU.")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION libs)
# The ldconfig trigger Debian asks of a shared library package (CPack also calls ldconfig itself).
file(WRITE ${cpc_debian}/triggers "activate-noawait ldconfig\n")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA ${cpc_debian}/triggers)
# Without an OpenCL driver the library runs its CPU reference engine: the ICD is recommended.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "pocl-opencl-icd | opencl-icd")
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION "compound Poisson cascade textures on triangle meshes
${cpc_about}

This package holds the shared library.")
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_COMPONENT_DEV_DEPENDS runtime)
set(CPACK_COMPONENT_DEV_DESCRIPTION "compound Poisson cascade textures on meshes (development files)
${cpc_about}

This package holds the C header, the CMake package (cpc::cpc), the
pkg-config file and the ABI baseline of the library.")
set(CPACK_DEBIAN_TOOLS_PACKAGE_SECTION graphics)
set(CPACK_COMPONENT_TOOLS_DEPENDS runtime)
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "command-line tools of libcpc (bake, analyze, bench)
${cpc_about}

This package holds cpc-bake (PLY, EXR atlases, OBJ, PNG previews),
cpc-analyze (statistics against the theory), cpc-bench and the presets.")
set(CPACK_DEBIAN_MPI_PACKAGE_SECTION graphics)
set(CPACK_COMPONENT_MPI_DEPENDS runtime)
set(CPACK_DEBIAN_MPI_PACKAGE_RECOMMENDS "openmpi-bin")
set(CPACK_COMPONENT_MPI_DESCRIPTION "MPI driver of libcpc's cpc-bake
${cpc_about}

This package holds cpc-bake-mpi, which makes one texture over several
processes, identical to the one-process texture.")
include(CPack)
