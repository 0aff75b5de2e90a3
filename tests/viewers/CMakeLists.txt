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
foreach(t ws_protocol mcap page tls rate gone backfill page_backfill)
  add_test(NAME viewers_${t}
           COMMAND ${LUGRE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/run.mjs test_${t}.mjs)
  set_tests_properties(viewers_${t} PROPERTIES LABELS integration TIMEOUT 300
                       SKIP_RETURN_CODE 77 ENVIRONMENT "${viewers_env}")
endforeach()
# the ZMQ view as PlotJuggler reads it: Python with the generated lugre_pb2 (client/python)
if(TARGET lugre_python_proto)
  add_test(NAME viewers_zmq_view
           COMMAND ${LUGRE_PYTHON3} -B ${CMAKE_CURRENT_SOURCE_DIR}/test_zmq_view.py -v)
  set_tests_properties(viewers_zmq_view PROPERTIES LABELS integration TIMEOUT 300
    ENVIRONMENT "${viewers_env};PYTHONPATH=${PROJECT_BINARY_DIR}/client/python/gen:${PROJECT_SOURCE_DIR}/client/python:${PROJECT_SOURCE_DIR}/client/python/tests;PYTHONDONTWRITEBYTECODE=1")
endif()
