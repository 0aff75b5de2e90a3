# What the programs share: the lugre.v1.Sample message and the MCAP writer with the trace
# recording on top of it.
add_library(lugre_common STATIC
  mcap.c
  sample_msg.c
  trace_mcap.c)
target_include_directories(lugre_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lugre_common PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lugre_common PUBLIC lugre_client lugre_descriptor lugre_proto m)
