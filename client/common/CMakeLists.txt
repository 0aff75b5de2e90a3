# lugre_common: what the client programs share (lugre, the controllers, the benchmarks) on top
# of the toolkit below them (common/: options, JSON, number format, clocks): the trace CSV
# writer, the lugre.v1.Sample message and the MCAP writer with the trace recording on top of
# it, the trace sink that writes either, whole-file reads and the descriptor limit.
add_library(lugre_common STATIC
  trace_csv.c
  mcap.c
  sample_msg.c
  trace_mcap.c
  trace_sink.c
  read_file.c
  fd_limit.c)
target_include_directories(lugre_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lugre_common PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lugre_common PUBLIC lugre_toolkit lugre_client lugre_descriptor lugre_proto m)
