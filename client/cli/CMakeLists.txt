# The lugre program: global options and dispatch (lugre.c, cli_*.c), one file per command in
# commands/, and the monitor, plot and paper parts in their own folders. With the server
# library in the tree it embeds a server (inproc://) for the commands that need no daemon.
# `lugre bridge` is a front end of the bridge library (client/bridge/).
find_package(Threads REQUIRED)

set(LUGRE_CLI_SOURCES
  lugre.c
  cli_opt.c
  cli_out.c
  cli_conn.c
  cli_advance.c
  cli_interrupt.c
  commands/cmd_session.c
  commands/cmd_batch.c
  commands/cmd_snapshot.c
  commands/cmd_params.c
  commands/cmd_trace.c
  commands/cmd_simulate.c
  commands/cmd_sweep.c
  commands/cmd_sweep_gather.c
  commands/shard_env.c
  commands/sweep_files.c
  commands/cmd_linearize.c
  commands/cmd_keygen.c
  commands/cmd_monitor.c
  commands/cmd_plot.c
  commands/cmd_paper.c
  commands/cmd_bridge.c
  commands/cmd_fit.c
  fit/fit_out.c
  fit/fit_plot.c
  fit/fit_remote.c
  monitor/monitor.c
  monitor/monitor_series.c
  monitor/monitor_canvas.c
  monitor/monitor_view.c
  monitor/monitor_record.c
  plot/plot.c
  plot/plot_csv.c
  plot/plot_mcap.c
  plot/plot_sweep.c
  paper/paper_run.c
  paper/paper_claims.c
  paper/paper_report.c
  paper/paper_figures.c)
if(TARGET lugre_server)
  list(APPEND LUGRE_CLI_SOURCES cli_embed.c)
else()
  list(APPEND LUGRE_CLI_SOURCES cli_embed_none.c)
endif()
add_executable(lugre ${LUGRE_CLI_SOURCES})
target_include_directories(lugre PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/monitor
  ${CMAKE_CURRENT_SOURCE_DIR}/plot ${CMAKE_CURRENT_SOURCE_DIR}/paper
  ${CMAKE_CURRENT_SOURCE_DIR}/fit)
target_compile_definitions(lugre PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lugre PRIVATE lugre_client lugre_common lugre_fit lugre_bridge
                      Threads::Threads m)
if(TARGET lugre_server)
  target_link_libraries(lugre PRIVATE lugre_server)
endif()
set_target_properties(lugre PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
