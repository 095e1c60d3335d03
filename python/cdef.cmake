# cpc.h as cffi declarations: #include lines dropped (cffi knows size_t and the
# stdint types), then `cc -E -P -undef -dD` (no __GNUC__, so CPC_API is empty;
# #defines kept for the result codes).  Usage: -DHEADER= -DOUTPUT= -DCC= -P cdef.cmake
file(READ ${HEADER} text)
string(REGEX REPLACE "#include[^\n]*" "" text "${text}")
file(WRITE ${OUTPUT}.in.h "${text}")
execute_process(COMMAND ${CC} -E -P -undef -dD -x c ${OUTPUT}.in.h
  OUTPUT_VARIABLE out RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "preprocessing ${HEADER} failed: ${err}")
endif()
file(WRITE ${OUTPUT} "${out}")
