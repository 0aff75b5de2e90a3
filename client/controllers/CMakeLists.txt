# Controller programs: separate processes that close the loop over the client library.
# laws/ (lugre_control): the control laws, pure (no I/O), for the programs, the tests and the
# benchmark. run/ (lugre_ctlrun): the loop (lockstep and real time), options, summaries; the
# option parser and JSON writer are common/'s, the trace CSV writer client/common's (lugre_common).
add_library(lugre_control STATIC
  laws/control.c
  laws/dwell_law.c
  laws/observer.c
  laws/position_law.c
  laws/stations.c
  laws/stats.c)
target_include_directories(lugre_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/laws)
target_link_libraries(lugre_control PUBLIC lugre_sim m)

add_library(lugre_ctlrun STATIC
  run/loop.c
  run/loop_embed.c
  run/loop_lockstep.c
  run/loop_realtime.c
  run/opts.c
  run/summary.c)
target_include_directories(lugre_ctlrun PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/run)
target_link_libraries(lugre_ctlrun PUBLIC lugre_control lugre_common lugre_client PkgConfig::ZMQ)
target_compile_definitions(lugre_ctlrun PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
# --embed: the daemon in the controller's own process (run/loop_embed.c)
if(TARGET lugre_server)
  target_link_libraries(lugre_ctlrun PUBLIC lugre_server)
  target_compile_definitions(lugre_ctlrun PRIVATE LUGRE_CTL_HAVE_SERVER=1)
endif()

add_executable(lugre-dwell dwell.c)
target_link_libraries(lugre-dwell PRIVATE lugre_ctlrun)
add_executable(lugre-position position.c)
target_link_libraries(lugre-position PRIVATE lugre_ctlrun)
set_target_properties(lugre-dwell lugre-position PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
