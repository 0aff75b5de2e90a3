# lugre.v1: C code generated into the build tree by protoc-c.
find_program(PROTOC_C NAMES protoc-c REQUIRED)
set(LUGRE_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/lugre/v1/lugre.proto)
set(LUGRE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(LUGRE_PROTO_C ${LUGRE_PROTO_OUT}/lugre/v1/lugre.pb-c.c)
set(LUGRE_PROTO_H ${LUGRE_PROTO_OUT}/lugre/v1/lugre.pb-c.h)
add_custom_command(
  OUTPUT ${LUGRE_PROTO_C} ${LUGRE_PROTO_H}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LUGRE_PROTO_OUT}
  COMMAND ${PROTOC_C} --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --c_out=${LUGRE_PROTO_OUT} ${LUGRE_PROTO}
  DEPENDS ${LUGRE_PROTO}
  COMMENT "protoc-c lugre/v1/lugre.proto"
  VERBATIM)
add_library(lugre_proto STATIC ${LUGRE_PROTO_C})
target_include_directories(lugre_proto PUBLIC ${LUGRE_PROTO_OUT})
target_link_libraries(lugre_proto PUBLIC PkgConfig::PROTOBUFC)
set_target_properties(lugre_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The lugre.v1 wire in C, defined once for the daemon and the client library (wire/wire.h):
# the protocol version, the error map both ways, and every conversion between the core's
# types and the lugre.v1 messages, both ways.
add_library(lugre_wire STATIC
  wire/wire_errors.c   # lugre_err <-> ErrorCode
  wire/wire_sim.c      # state, inputs, outputs, metrics, events, solver settings
  wire/wire_params.c   # the parameter table <-> repeated Param, "name=value" assignments
  wire/wire_session.c  # sessions, limits, Hello, counters, stats, Create
  wire/wire_step.c     # step results, Step, trace samples, linearizations
  wire/wire_fit.c)     # Fit from lugre_fit_opts, FitStatusReply <-> lugre_fit_status
target_include_directories(lugre_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/wire
                           ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(lugre_wire PUBLIC lugre_proto lugre_sim m)
set_target_properties(lugre_wire PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The daemon's checked reading of a Fit into the fit engine's types (wire/wire_fit_spec.h):
# apart, since the client library (and liblugre-client) carries no fit engine.
if(TARGET lugre_fit)
  add_library(lugre_wire_fit STATIC wire/wire_fit_spec.c)
  target_link_libraries(lugre_wire_fit PUBLIC lugre_wire lugre_fit)
  set_target_properties(lugre_wire_fit PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# The FileDescriptorSet of lugre.v1 (with its imports), the schema that viewers and MCAP
# recordings carry for lugre.v1.Sample, embedded as a C array by embed.cmake.
find_program(PROTOC NAMES protoc REQUIRED)
set(LUGRE_FDS ${LUGRE_PROTO_OUT}/lugre.fds)
set(LUGRE_FDS_C ${LUGRE_PROTO_OUT}/lugre_descriptor.c)
add_custom_command(
  OUTPUT ${LUGRE_FDS} ${LUGRE_FDS_C}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LUGRE_PROTO_OUT}
  COMMAND ${PROTOC} --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --include_imports
          --descriptor_set_out=${LUGRE_FDS} ${LUGRE_PROTO}
  COMMAND ${CMAKE_COMMAND} -DIN=${LUGRE_FDS} -DOUT=${LUGRE_FDS_C}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${LUGRE_PROTO} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "protoc --descriptor_set_out lugre/v1/lugre.proto"
  VERBATIM)
add_library(lugre_descriptor STATIC ${LUGRE_FDS_C})
target_include_directories(lugre_descriptor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(lugre_descriptor PROPERTIES POSITION_INDEPENDENT_CODE ON)
