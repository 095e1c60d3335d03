# SPDX-License-Identifier: Apache-2.0
# cpc.h as cffi declarations: the generated version header put in place of its
# #include, other #include lines dropped (cffi knows size_t and the stdint types),
# then `cc -E -P -undef -dD` (no __GNUC__, so CPC_API is empty; #defines kept for
# the result codes).  Usage: -DHEADER= -DVERSION_HEADER= -DOUTPUT= -DCC= -P cdef.cmake
file(READ ${HEADER} text)
file(READ ${VERSION_HEADER} version_text)
string(REPLACE "#include \"cpc_version.h\"" "${version_text}" text "${text}")
string(REGEX REPLACE "#include[^\n]*" "" text "${text}")
file(WRITE ${OUTPUT}.in.h "${text}")
execute_process(COMMAND ${CC} -E -P -undef -dD -x c ${OUTPUT}.in.h
  OUTPUT_VARIABLE out RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "preprocessing ${HEADER} failed: ${err}")
endif()
file(WRITE ${OUTPUT} "${out}")
