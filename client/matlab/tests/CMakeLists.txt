# Tests of the Octave/MATLAB client: Octave scripts (test_matlab_*.m) run by run_octave.py
# against lugred on loopback; trace_ref is the C client doing the requests the trace test does.
if(NOT LUGRE_BUILD_TESTS OR NOT TARGET lugred OR NOT TARGET lugre)
  return()
endif()
set(LUGRE_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Python 3 (Debian's python3)")

add_executable(matlab_trace_ref trace_ref.c)
target_link_libraries(matlab_trace_ref PRIVATE lugre_client)

set(s_env
    "LUGRED=$<TARGET_FILE:lugred>" "LUGRE=$<TARGET_FILE:lugre>"
    "LUGRE_MATLAB_DIR=${LUGRE_MATLAB_DIR}" "LUGRE_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "LUGRE_TRACE_REF=$<TARGET_FILE:matlab_trace_ref>"
    "LUGRE_POSITION=$<TARGET_FILE:lugre-position>"
    "LUGRE_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1"
    "LUGRE_OCTAVE_PRELOAD=${LUGRE_OCTAVE_PRELOAD}")
# s_octave_test(NAME SCRIPT [FLAGS...])
function(s_octave_test name script)
  add_test(NAME ${name}
           COMMAND ${LUGRE_PYTHON3} -B ${CMAKE_CURRENT_SOURCE_DIR}/run_octave.py ${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900 LABELS integration SKIP_RETURN_CODE 77
    ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python/tests;${s_env}")
endfunction()
# every call, the errors and their identifiers, the handles freed
s_octave_test(matlab_client test_matlab_client.m)
# CURVE: keys by file, as Z85 and from the environment, a key the daemon does not know
s_octave_test(matlab_curve test_matlab_curve.m --curve)
# the subscriber: every sample once, in order, gaps filled from the ring, losses counted
s_octave_test(matlab_subscriber test_matlab_subscriber.m)
# the example controller reaches its target, and its trace is lugre-position's bit for bit. In
# the default preset only: it is Octave code over MEX calls the other tests run under the
# sanitizers already, and with their runtimes preloaded its 25 s of control take 7 minutes.
if(NOT LUGRE_SANITIZE)
  s_octave_test(matlab_position test_matlab_position.m)
endif()
# the trace of the same requests equals the C client's bit for bit
s_octave_test(matlab_trace test_matlab_trace.m)
# the installed folder (cmake --install): the MEX finds liblugre-client through $ORIGIN
s_octave_test(matlab_install test_matlab_install.m --install)
# docs/matlab.md cannot rot: every block of the guide runs against lugred (tests/docs/). In the
# default preset only: under LUGRE_SANITIZE every program its shell blocks start would run with
# the sanitizers' runtimes preloaded.
if(LUGRE_SANITIZE)
  return()
endif()
add_test(NAME docs_matlab
         COMMAND ${LUGRE_PYTHON3} -B ${PROJECT_SOURCE_DIR}/tests/docs/test_docs_matlab.py -v)
set_tests_properties(docs_matlab PROPERTIES TIMEOUT 900 LABELS integration SKIP_RETURN_CODE 77
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/tests/docs:${PROJECT_SOURCE_DIR}/client/python/tests;${s_env}")
