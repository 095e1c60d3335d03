# SPDX-License-Identifier: Apache-2.0
# Man pages written by help2man from each built tool's --help and --version, so a page shows the
# option table the program parses and never drifts from it.  Without help2man there are none.
find_program(CPC_HELP2MAN help2man)
find_program(CPC_GZIP gzip)
if(NOT CPC_HELP2MAN OR NOT CPC_GZIP)
  message(STATUS "help2man or gzip not found: no man pages")
  return()
endif()

set(cpc_man_names
  "cpc-bake|tools|paint a compound Poisson cascade texture on a triangle mesh"
  "cpc-bake-mpi|mpi|paint a compound Poisson cascade texture over several MPI processes"
  "cpc-analyze|tools|statistics of a texture on a mesh against the cascade theory"
  "cpc-bench|tools|time the synthesis engines of libcpc on standard workloads"
  "cpc-fit|tools|fit a compound Poisson cascade to a texture and write a cpc-bake preset")
set(cpc_man_pages)
foreach(entry IN LISTS cpc_man_names)
  string(REPLACE "|" ";" entry "${entry}")
  list(GET entry 0 tool)
  list(GET entry 1 component)
  list(GET entry 2 summary)
  if(NOT TARGET ${tool})
    continue()
  endif()
  set(page ${CMAKE_CURRENT_BINARY_DIR}/man/${tool}.1)
  # Run by name from PATH, so the usage line says "cpc-bake", not the build folder.  Open MPI's
  # singleton start refuses root unless told (containers build as root), and keeps allocations to
  # its exit that a sanitized build's leak check would report (tools/sanitize.sh checks them
  # elsewhere).
  add_custom_command(OUTPUT ${page}.gz
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
    COMMAND ${CMAKE_COMMAND} -E env "PATH=$<TARGET_FILE_DIR:${tool}>:$ENV{PATH}" CPC_CACHE_DIR=off
            OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ASAN_OPTIONS=detect_leaks=0
            ${CPC_HELP2MAN} --no-info --section=1 --name=${summary} --output=${page} ${tool}
    COMMAND ${CPC_GZIP} -9nf ${page}
    DEPENDS ${tool}
    COMMENT "Man page of ${tool}"
    VERBATIM)
  list(APPEND cpc_man_pages ${page}.gz)
  install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT ${component})
endforeach()
add_custom_target(cpc_man_pages ALL DEPENDS ${cpc_man_pages})
