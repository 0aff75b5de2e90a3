# The daemon as a library (embeddable: the lugre CLI serves inproc with it) and lugred.
# Its rooms by capability (README.md): persist/ (the state directory, snapshots, frames),
# security/ (CURVE, ZAP, handshakes, descriptors), rt/ (real time and the batch threads),
# requests/ (decode, dispatch, handlers, reply); what ties them together stays at the top.
# Headers are included by name from every room: #include lines do not say where a file lives.
set(LUGRI_SERVER_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
foreach(room persist security rt requests)
  list(APPEND LUGRI_SERVER_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/${room})
endforeach()
# the server's internal headers, for what reaches inside (tests, fuzzers, tools); never exported
add_library(lugre_server_headers INTERFACE)
target_include_directories(lugre_server_headers INTERFACE ${LUGRI_SERVER_DIRS})

add_library(lugre_server STATIC
  log.c
  log_limit.c
  requests/arena.c
  config.c
  requests/codec.c
  ring.c
  stream.c
  stream_admit.c
  session.c
  retry_cache.c
  budget.c
  rt/deadline_heap.c
  registry.c
  persist/snapshot.c
  hash.c
  service.c
  requests/dispatch.c
  requests/handlers_session.c
  requests/handlers_sim.c
  requests/handlers_data.c
  persist/frame.c
  persist/persist_record.c
  persist/persist_files.c
  persist/persist_writer.c
  requests/handlers_batch.c
  requests/handlers_fit.c # Fit, FitStatus, FitCancel
  fit_jobs.c              # the fit jobs' threads
  requests/step_apply.c
  rt/workers.c
  persist/persist.c
  persist/checkpoint.c
  security/security.c
  security/handshake_log.c
  security/fd_limit.c
  rt/rt_priority.c
  fault.c
  server.c
  server_thread.c)
target_include_directories(lugre_server
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${LUGRI_SERVER_DIRS})
target_link_libraries(lugre_server PUBLIC lugre_toolkit lugre_sim lugre_wire lugre_proto lugre_cert PkgConfig::ZMQ
                      PkgConfig::SODIUM)
# persistence: the state directory's writer thread (persist.c)
find_package(Threads REQUIRED)
target_link_libraries(lugre_server PUBLIC Threads::Threads)
# Fit jobs run the engine of lugre fit (fit/)
target_link_libraries(lugre_server PUBLIC lugre_fit lugre_wire_fit)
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
target_include_directories(lugre_config_doc PRIVATE ${LUGRI_SERVER_DIRS})
target_link_libraries(lugre_config_doc PUBLIC lugre_server lugre_toolkit)

add_executable(lugred main.c)
target_include_directories(lugred PRIVATE ${LUGRI_SERVER_DIRS})
target_link_libraries(lugred PRIVATE lugre_server lugre_config_doc lugre_sd_ready)
set_target_properties(lugred PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The session's layout is session.c's (session.h): no other server file may include
# session_impl.h (the white-box tests under tests/ may). Checked at configure time.
file(GLOB_RECURSE _lugri_server_srcs ${CMAKE_CURRENT_SOURCE_DIR}/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
foreach(f ${_lugri_server_srcs})
  get_filename_component(n ${f} NAME)
  if(NOT n MATCHES "^session(_impl)?\\.[ch]$")
    file(STRINGS ${f} hit REGEX "#include \"session_impl\\.h\"")
    if(hit)
      message(FATAL_ERROR "${f} includes session_impl.h: use session.h's verbs and accessors")
    endif()
  endif()
endforeach()
