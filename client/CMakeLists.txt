# The client library (REQ with Lazy Pirate retries, SUB with gap recovery) and the `lugre` CLI.
find_package(Threads REQUIRED)

add_library(lugre_client STATIC
  client.c
  calls.c
  calls_batch.c
  convert.c
  keys.c
  subscriber.c)
target_include_directories(lugre_client
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_client PUBLIC lugre_proto lugre_sim lugre_cert PkgConfig::ZMQ
                      PRIVATE PkgConfig::SODIUM)
set_target_properties(lugre_client PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The CLI. With the server library in the tree it embeds a server (inproc://) when no
# --server is given; without it, --server is required.
set(LUGRE_CLI_SOURCES
  lugre.c
  cli_opt.c
  cli_out.c
  cli_model.c
  cli_conn.c
  cli_advance.c
  cmd_session.c
  cmd_batch.c
  cmd_snapshot.c
  cmd_params.c
  cmd_trace.c
  cmd_simulate.c
  cmd_sweep.c
  cmd_linearize.c
  cmd_keygen.c
  cmd_monitor.c
  monitor.c
  monitor_series.c
  monitor_canvas.c
  monitor_view.c
  monitor_record.c
  cmd_plot.c
  plot.c
  plot_csv.c
  cmd_paper.c
  paper_run.c
  paper_claims.c
  paper_report.c
  paper_figures.c)
if(TARGET lugre_server)
  list(APPEND LUGRE_CLI_SOURCES cli_embed.c)
else()
  list(APPEND LUGRE_CLI_SOURCES cli_embed_none.c)
endif()
add_executable(lugre ${LUGRE_CLI_SOURCES})
target_compile_definitions(lugre PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lugre PRIVATE lugre_client Threads::Threads m)
if(TARGET lugre_server)
  target_link_libraries(lugre PRIVATE lugre_server)
endif()
add_subdirectory(python)
add_subdirectory(controllers)
