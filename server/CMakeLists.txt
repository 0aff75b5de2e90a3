# The daemon as a library (embeddable: the lugre CLI serves inproc with it) and lugred.
add_library(lugre_server STATIC
  log.c
  log_limit.c
  arena.c
  config.c
  codec.c
  ring.c
  stream.c
  session.c
  retry_cache.c
  budget.c
  deadline_heap.c
  registry.c
  snapshot.c
  hash.c
  service.c
  dispatch.c
  handlers_session.c
  handlers_sim.c
  handlers_data.c
  frame.c
  persist_record.c
  persist_files.c
  persist_writer.c
  handlers_batch.c
  step_apply.c
  workers.c
  persist.c
  checkpoint.c
  security.c
  handshake_log.c
  fd_limit.c
  rt_priority.c
  fault.c
  server.c
  server_thread.c)
target_include_directories(lugre_server
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_server PUBLIC lugre_toolkit lugre_sim lugre_wire lugre_proto lugre_cert PkgConfig::ZMQ
                      PkgConfig::SODIUM)
# persistence: the state directory's writer thread (persist.c)
find_package(Threads REQUIRED)
target_link_libraries(lugre_server PUBLIC Threads::Threads)
set_target_properties(lugre_server PROPERTIES POSITION_INDEPENDENT_CODE ON)

# lugred's readiness for systemd (lugred.service, Type=notify): sd_notify from libsystemd when
# its development files are there; without them lugri_sd_ready does nothing.
pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)
add_library(lugre_sd_ready STATIC sd_ready.c)
if(SYSTEMD_FOUND)
  target_compile_definitions(lugre_sd_ready PRIVATE LUGRI_HAVE_SYSTEMD)
  target_link_libraries(lugre_sd_ready PRIVATE PkgConfig::SYSTEMD)
endif()

# lugred's --help, man page and completion from config.c's rows, by the toolkit's writers;
# apart from lugre_server so that the embeddable library takes none of them.
add_library(lugre_config_doc STATIC config_doc.c)
target_include_directories(lugre_config_doc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_config_doc PUBLIC lugre_server lugre_toolkit)

add_executable(lugred main.c)
target_include_directories(lugred PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugred PRIVATE lugre_server lugre_config_doc lugre_sd_ready)
set_target_properties(lugred PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
