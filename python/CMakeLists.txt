# SPDX-License-Identifier: Apache-2.0
# The Python package: libcpc (found installed, else built from this repository) and the
# preprocessed public header that cffi reads, installed into the package (component "python").
cmake_minimum_required(VERSION 3.25)
project(cpc_python LANGUAGES C CXX)

find_package(cpc 0.2 CONFIG QUIET)
if(cpc_FOUND)
  message(STATUS "cpc: using the installed libcpc (${cpc_DIR})")
  get_target_property(CPC_HEADER_DIR cpc::cpc INTERFACE_INCLUDE_DIRECTORIES)
  foreach(config "" _RELEASE _NONE _RELWITHDEBINFO _MINSIZEREL _DEBUG)
    get_target_property(CPC_SONAME cpc::cpc IMPORTED_SONAME${config})
    if(CPC_SONAME)
      break()
    endif()
  endforeach()
else()
  message(STATUS "cpc: building libcpc from ${CMAKE_CURRENT_SOURCE_DIR}/..")
  set(CPC_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  # Only the library is built (the tools and their install rules are left out).
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. libcpc EXCLUDE_FROM_ALL)
  set(CPC_HEADER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../include ${CMAKE_CURRENT_BINARY_DIR}/libcpc/generated/include)
  get_target_property(soversion cpc SOVERSION)
  set(CPC_SONAME libcpc.so.${soversion})
endif()

# cffi parses declarations, not preprocessor directives: the header run through the C
# preprocessor without system headers or compiler macros, its integer #defines kept.
# The header and the generated version header it includes, wherever the include directories hold them.
find_file(CPC_HEADER cpc.h PATHS ${CPC_HEADER_DIR} NO_DEFAULT_PATH NO_CACHE REQUIRED)
find_file(CPC_VERSION_HEADER cpc_version.h PATHS ${CPC_HEADER_DIR} NO_DEFAULT_PATH NO_CACHE REQUIRED)
set(CPC_CDEF ${CMAKE_CURRENT_BINARY_DIR}/cpc_cdef.h)
add_custom_command(OUTPUT ${CPC_CDEF}
  COMMAND ${CMAKE_COMMAND} -DHEADER=${CPC_HEADER} -DVERSION_HEADER=${CPC_VERSION_HEADER} -DOUTPUT=${CPC_CDEF}
          -DCC=${CMAKE_C_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/cdef.cmake
  DEPENDS ${CPC_HEADER} ${CPC_VERSION_HEADER} ${CMAKE_CURRENT_SOURCE_DIR}/cdef.cmake VERBATIM)
add_custom_target(cpc_cdef ALL DEPENDS ${CPC_CDEF})
if(TARGET cpc)
  add_dependencies(cpc_cdef cpc)
endif()

install(FILES ${CPC_CDEF} ${CPC_HEADER} ${CPC_VERSION_HEADER} DESTINATION cpc/_lib COMPONENT python)
# Under its soname, so programs linked against it (the tests' C reference) find it too.
install(FILES $<TARGET_FILE:cpc::cpc> DESTINATION cpc/_lib RENAME ${CPC_SONAME} COMPONENT python)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../tools/presets/ DESTINATION cpc/presets COMPONENT python)
