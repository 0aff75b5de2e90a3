# Runs PROG with ARGS (separated by |) and writes its stdout to OUT; removes OUT and fails
# when PROG fails. Used by docs.cmake: cmake -DPROG=... -DARGS=a|b -DOUT=... -P doc_run.cmake
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${PROG} ${args} OUTPUT_FILE ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(REMOVE ${OUT})
  message(FATAL_ERROR "${PROG} ${args}: exit status ${rc}")
endif()
