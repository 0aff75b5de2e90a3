# Controller programs: separate processes that close the loop over the client library.
# lugre_control: the laws, pure (no I/O), for the programs, the tests and the benchmark.
add_library(lugre_control STATIC
  control.c
  dwell_law.c
  observer.c
  position_law.c
  stations.c
  stats.c)
target_include_directories(lugre_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_control PUBLIC lugre_sim m)

# lugre_ctlrun: the loop (lockstep and real time), options, trace and summaries.
add_library(lugre_ctlrun STATIC
  loop.c
  loop_lockstep.c
  loop_realtime.c
  opts.c
  trace_csv.c
  json_out.c
  summary.c)
target_include_directories(lugre_ctlrun PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_ctlrun PUBLIC lugre_control lugre_client PkgConfig::ZMQ)

add_executable(lugre-dwell dwell.c)
target_link_libraries(lugre-dwell PRIVATE lugre_ctlrun)
add_executable(lugre-position position.c)
target_link_libraries(lugre-position PRIVATE lugre_ctlrun)
