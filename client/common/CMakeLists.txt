# lugre_common: what the programs share (lugre, the controllers, the benchmarks): the option
# parser (one table drives parsing, bounds, environment, --help, man page and completion),
# "did you mean", the JSON writer, the trace CSV writer and the number format; the
# lugre.v1.Sample message and the MCAP writer with the trace recording on top of it.
add_library(lugre_common STATIC
  opt.c
  opt_doc.c
  suggest.c
  json_writer.c
  trace_csv.c
  numfmt.c
  mcap.c
  sample_msg.c
  trace_mcap.c
  read_file.c
  fd_limit.c)
target_include_directories(lugre_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lugre_common PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lugre_common PUBLIC lugre_client lugre_descriptor lugre_proto m)
