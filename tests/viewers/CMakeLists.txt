# Tests with the viewers' own code (node): Foxglove's WebSocket client and MCAP reader, the
# page in headless Chromium, and a Python SUB reading the ZMQ view as PlotJuggler does. They
# skip (exit 77) while tests/viewers/node_modules is missing: tests/viewers/setup.sh installs
# it with `npm ci` (CI runs it before the tests).
find_program(LUGRE_NODE node)
if(NOT LUGRE_NODE OR NOT TARGET lugre OR NOT TARGET lugred)
  message(STATUS "tests/viewers: node not found, the viewer tests are not registered")
  return()
endif()
set(viewers_env "LUGRED=$<TARGET_FILE:lugred>;LUGRE=$<TARGET_FILE:lugre>;LUGRE_BUILD_DIR=${PROJECT_BINARY_DIR}")
foreach(t ws_protocol mcap page)
  add_test(NAME viewers_${t}
           COMMAND ${LUGRE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/run.mjs test_${t}.mjs)
  set_tests_properties(viewers_${t} PROPERTIES LABELS integration TIMEOUT 300
                       SKIP_RETURN_CODE 77 ENVIRONMENT "${viewers_env}")
endforeach()
