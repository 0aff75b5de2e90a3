# The helpers the tests and the benchmarks share (support/CMakeLists.txt lists them).
add_subdirectory(support)

# One cmocka test file per module. lugre_test(NAME SOURCE LIBS...) adds a test executable.
function(lugre_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} lugre_test_support PkgConfig::CMOCKA)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/sim)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endfunction()

lugre_test(test_params test_params.c lugre_sim)
lugre_test(test_friction test_friction.c lugre_sim)
lugre_test(test_plant test_plant.c lugre_sim)
lugre_test(test_integrator test_integrator.c lugre_sim)
lugre_test(test_simulator test_simulator.c lugre_sim)
lugre_test(test_analysis test_analysis.c lugre_sim)
lugre_test(test_paper test_paper.c lugre_sim)
# Counts allocations by interposing malloc: AddressSanitizer owns malloc, so not there.
if(NOT LUGRE_SANITIZE)
  lugre_test(test_noalloc test_noalloc.c lugre_sim)
endif()

# proto/wire: the protocol version from the .proto, the error map both ways, every conversion
# between a core type and its message (round trips, every field covered)
lugre_test(test_wire test_wire.c lugre_wire lugre_wire_fit)
set_tests_properties(test_wire PROPERTIES LABELS unit)

# the tests' own JSON checker (support/json_check.c): RFC 8259 strictly, over cJSON
lugre_test(test_json_check test_json_check.c)
set_tests_properties(test_json_check PROPERTIES LABELS unit)

# the paper cited by its title, never by a path outside the repository
add_test(NAME check_paper_citation
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_paper_citation.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(check_paper_citation PROPERTIES LABELS unit)

# the man pages and bash completions generated from the option tables (cmake/docs.cmake)
if(TARGET lugre_docs)
  add_test(NAME check_docs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_docs.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(check_docs PROPERTIES LABELS unit TIMEOUT 120)
endif()

# the programs' shared parts: option parser, "did you mean", JSON and trace CSV writers
if(TARGET lugre_common)
  lugre_test(test_opt test_opt.c lugre_common)
  set_tests_properties(test_opt PROPERTIES LABELS unit)
  # numbers as the shortest text that reads back bit for bit (issue 23, common/numfmt.c)
  lugre_test(test_numfmt test_numfmt.c lugre_toolkit)
  set_tests_properties(test_numfmt PROPERTIES LABELS unit)
endif()

# client
if(TARGET lugre_client)
  find_package(Threads REQUIRED)
  # lugre_client_exe(NAME SOURCES...): a client test program; add_test is the caller's.
  function(lugre_client_exe name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE lugre_client lugre_proto PkgConfig::ZMQ PkgConfig::CMOCKA
                          Threads::Threads m lugre_test_support)
  endfunction()
  lugre_client_exe(test_client test_client.c)
  add_test(NAME test_client COMMAND test_client)
  lugre_client_exe(test_subscriber test_subscriber.c)
  add_test(NAME test_subscriber COMMAND test_subscriber)
  set_tests_properties(test_client test_subscriber PROPERTIES TIMEOUT 300)
  if(TARGET lugre_server AND TARGET lugred AND TARGET lugre)
    # the CLI binary with its embedded server
    lugre_client_exe(test_cli test_cli.c)
    add_dependencies(test_cli lugre lugred)
    add_test(NAME test_cli COMMAND test_cli $<TARGET_FILE:lugre> $<TARGET_FILE:lugred>)
    # lugred as a process on loopback and the embedded server; the library and the CLI on them
    lugre_client_exe(test_client_server test_client_server.c)
    target_link_libraries(test_client_server PRIVATE lugre_server)
    target_link_libraries(test_client_server PRIVATE lugre_server_headers)
    add_dependencies(test_client_server lugred lugre)
    add_test(NAME test_client_server
             COMMAND test_client_server $<TARGET_FILE:lugred> $<TARGET_FILE:lugre>)
    set_tests_properties(test_cli test_client_server PROPERTIES TIMEOUT 600)
    # lugre watch: every sample owed comes from the ring when the stream brings nothing
    lugre_client_exe(test_cli_watch test_cli_watch.c)
    add_dependencies(test_cli_watch lugre lugred)
    add_test(NAME test_cli_watch COMMAND test_cli_watch $<TARGET_FILE:lugre> $<TARGET_FILE:lugred>)
    set_tests_properties(test_cli_watch PROPERTIES TIMEOUT 120 LABELS integration)
    # pyrestore (#23): the trace after `restore --into` reads monotone t; `lugre run ID` with
    # no --until runs until Ctrl-C and says where the session stopped
    lugre_client_exe(test_cli_run_restore test_cli_run_restore.c)
    add_dependencies(test_cli_run_restore lugre lugred)
    add_test(NAME test_cli_run_restore
             COMMAND test_cli_run_restore $<TARGET_FILE:lugre> $<TARGET_FILE:lugred>)
    set_tests_properties(test_cli_run_restore PROPERTIES TIMEOUT 300 LABELS integration)
    # lugre_server_thread: the server in a thread of the test, on inproc://
    lugre_client_exe(test_server_thread test_server_thread.c)
    target_link_libraries(test_server_thread PRIVATE lugre_server)
    add_test(NAME test_server_thread COMMAND test_server_thread)
    set_tests_properties(test_server_thread PROPERTIES TIMEOUT 120 LABELS unit)
  endif()
endif()

# server
if(TARGET lugre_server)
  find_package(Threads REQUIRED)
  # lugre_server_test(NAME LIBS...): a server module test that sees server/'s private headers
  # (every room's: lugre_server_headers).
  function(lugre_server_test name)
    lugre_test(${name} ${name}.c lugre_server lugre_test_service ${ARGN})
    target_link_libraries(${name} PRIVATE lugre_server_headers)
  endfunction()
  lugre_server_test(test_config lugre_config_doc) # lugred's --help, man page, completion
  lugre_server_test(test_codec)
  lugre_server_test(test_dispatch)
  lugre_server_test(test_registry)
  lugre_server_test(test_retry_cache)
  lugre_server_test(test_log_limit)
  lugre_server_test(test_session)
  lugre_server_test(test_stream)
  lugre_server_test(test_snapshot)
  # pyrestore (#23 item 7): the trace ring cut where a Restore into a session goes back
  lugre_server_test(test_trace_cut)
  set_tests_properties(test_trace_cut PROPERTIES LABELS unit)
  lugre_server_test(test_realtime)
  set_tests_properties(test_realtime PROPERTIES LABELS unit)
  lugre_server_test(test_batch_step m)
  set_tests_properties(test_batch_step PROPERTIES LABELS unit)
  lugre_server_test(test_workers Threads::Threads)
  set_tests_properties(test_workers PROPERTIES LABELS unit)
  # lugred as a separate process over TCP, and lugre_server_* in a thread over inproc
  lugre_server_test(test_server_sockets Threads::Threads)
  target_compile_definitions(test_server_sockets PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>")
  add_dependencies(test_server_sockets lugred)
endif()

# the memory budget (#19 part 1, docs/tenancy.md): budget.c alone and through the service
if(TARGET lugre_server)
  lugre_server_test(test_budget lugre_config_doc)
  set_tests_properties(test_budget PROPERTIES LABELS unit)
endif()
if(TARGET lugre_client AND TARGET lugred)
  # lugred as a process under an adversary: RSS within the budget, inside a memory cgroup too
  lugre_client_exe(test_budget_proc test_budget_proc.c)
  add_dependencies(test_budget_proc lugred)
  add_test(NAME test_budget_proc COMMAND test_budget_proc $<TARGET_FILE:lugred>)
  set_tests_properties(test_budget_proc PROPERTIES TIMEOUT 600 LABELS slow RUN_SERIAL TRUE)
endif()

# controllers
if(TARGET lugre_control)
  # the laws alone, against a plant integrated in the test
  lugre_test(test_control_laws test_control_laws.c lugre_control)
endif()
if(TARGET lugre_control AND TARGET lugre-dwell AND TARGET lugre-position AND TARGET lugred)
  # the programs as processes against lugred as a process, over TCP loopback
  add_executable(test_controllers test_controllers.c)
  target_link_libraries(test_controllers PRIVATE lugre_client PkgConfig::CMOCKA m
    lugre_test_support)
  target_compile_definitions(test_controllers PRIVATE
    LUGRED_PATH="$<TARGET_FILE:lugred>"
    LUGRE_DWELL_PATH="$<TARGET_FILE:lugre-dwell>"
    LUGRE_POSITION_PATH="$<TARGET_FILE:lugre-position>")
  add_dependencies(test_controllers lugred lugre-dwell lugre-position)
  target_link_libraries(test_controllers PRIVATE Threads::Threads) # --embed --pub's subscriber
  if(TARGET lugre) # --embed --rpc: lugre monitor records the embedded server's session
    target_compile_definitions(test_controllers PRIVATE LUGRE_PATH="$<TARGET_FILE:lugre>")
    add_dependencies(test_controllers lugre)
  endif()
  add_test(NAME test_controllers COMMAND test_controllers)
  set_tests_properties(test_controllers PROPERTIES TIMEOUT 300)
endif()

# ---- the model and solver options declared once (issue 22, common/opt_model.h, opt_solver.h) ----
# The solver rows against the core's bounds and defaults in process; then lugre create,
# simulate, sweep, lugre-dwell and lugre-position as processes (embedded servers, and one
# lugred on loopback for create): the same refusals, help rows and accepted values.
if(TARGET lugre AND TARGET lugred AND TARGET lugre-dwell AND TARGET lugre-position)
  lugre_test(test_shared_rows test_shared_rows.c lugre_toolkit)
  target_compile_definitions(test_shared_rows PRIVATE
    LUGRE_PATH="$<TARGET_FILE:lugre>" LUGRED_PATH="$<TARGET_FILE:lugred>"
    LUGRE_DWELL_PATH="$<TARGET_FILE:lugre-dwell>"
    LUGRE_POSITION_PATH="$<TARGET_FILE:lugre-position>")
  add_dependencies(test_shared_rows lugre lugred lugre-dwell lugre-position)
  set_tests_properties(test_shared_rows PROPERTIES LABELS integration)
endif()

# persistence
# The state directory in-process (persist.c, checkpoint.c, corrupt files), and the crash test:
# lugred as a process killed with SIGKILL while clients step, then restarted.
if(TARGET lugre_server AND TARGET lugre_client AND TARGET lugred)
  find_package(Threads REQUIRED)
  lugre_test(test_persist test_persist.c lugre_server lugre_test_service)
  target_link_libraries(test_persist PRIVATE lugre_server_headers)
  # a realloc that fails on demand (ENOMEM on the test's thread): removal without memory
  target_link_options(test_persist PRIVATE "LINKER:--wrap=realloc")
  # exact state (docs/state.md): fork, restart, in-place restore and Step sizes, bit for bit,
  # one test per method
  add_executable(test_exact test_exact.c)
  target_link_libraries(test_exact PRIVATE lugre_test_service PkgConfig::CMOCKA)
  target_link_libraries(test_exact PRIVATE lugre_server_headers)
  foreach(method bdf dopri5 dirk rk4)
    add_test(NAME test_exact_${method} COMMAND test_exact ${method})
    set_tests_properties(test_exact_${method} PROPERTIES TIMEOUT 300 LABELS integration)
  endforeach()
  add_executable(test_crash test_crash.c)
  target_link_libraries(test_crash PRIVATE lugre_server lugre_client PkgConfig::CMOCKA
                        Threads::Threads m lugre_test_support)
  target_link_libraries(test_crash PRIVATE lugre_server_headers)
  add_dependencies(test_crash lugred)
  add_test(NAME test_crash COMMAND test_crash $<TARGET_FILE:lugred>)
  # faults: exactly-once Steps under 20 % dropped replies; a subscriber stopped with SIGSTOP
  add_executable(test_faults test_faults.c)
  target_link_libraries(test_faults PRIVATE lugre_client PkgConfig::CMOCKA Threads::Threads m
    lugre_test_support)
  add_dependencies(test_faults lugred)
  add_test(NAME test_faults COMMAND test_faults $<TARGET_FILE:lugred>)
  set_tests_properties(test_crash test_faults PROPERTIES TIMEOUT 300)
  # real network faults in a network namespace of the test's own (unshare -n, nftables on
  # lugred's ports): random drops, a 10 s partition, TCP resets; 77 (skipped) without them
  add_executable(test_netfaults test_netfaults.c)
  target_link_libraries(test_netfaults PRIVATE lugre_client PkgConfig::CMOCKA Threads::Threads m
    lugre_test_support)
  add_dependencies(test_netfaults lugred)
  add_test(NAME test_netfaults COMMAND test_netfaults $<TARGET_FILE:lugred>)
  set_tests_properties(test_netfaults PROPERTIES TIMEOUT 600 LABELS slow SKIP_RETURN_CODE 77)
  # --state-dir on a 1 MiB tmpfs that fills up, in a mount namespace of the test's own
  # (unshare -m); a read-only state dir is exit status 2; 77 (skipped) without namespaces
  add_executable(test_diskfaults test_diskfaults.c)
  target_link_libraries(test_diskfaults PRIVATE lugre_test_support lugre_client PkgConfig::CMOCKA m)
  add_dependencies(test_diskfaults lugred)
  add_test(NAME test_diskfaults COMMAND test_diskfaults $<TARGET_FILE:lugred>)
  set_tests_properties(test_diskfaults PROPERTIES TIMEOUT 300 LABELS slow SKIP_RETURN_CODE 77)
  # BatchStep exactly once under dropped replies
  add_executable(test_batch_faults test_batch_faults.c)
  target_link_libraries(test_batch_faults PRIVATE lugre_client PkgConfig::CMOCKA Threads::Threads m
    lugre_test_support)
  add_dependencies(test_batch_faults lugred)
  add_test(NAME test_batch_faults COMMAND test_batch_faults $<TARGET_FILE:lugred>)
  set_tests_properties(test_batch_faults PROPERTIES TIMEOUT 300 LABELS integration)
  # the fuzz targets' seed corpus and past findings (fuzz/regressions/), replayed without
  # libFuzzer: a fixed finding stays fixed
  foreach(target fuzz_request fuzz_snapshot fuzz_session_file)
    add_executable(replay_${target} fuzz_replay.c ${PROJECT_SOURCE_DIR}/fuzz/${target}.c
                   ${PROJECT_SOURCE_DIR}/fuzz/fuzz_common.c)
    target_link_libraries(replay_${target} PRIVATE lugre_server lugre_test_support)
    target_link_libraries(replay_${target} PRIVATE lugre_server_headers)
    target_include_directories(replay_${target} PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
    add_test(NAME replay_${target} COMMAND replay_${target}
             ${PROJECT_SOURCE_DIR}/fuzz/corpus/${target}
             ${PROJECT_SOURCE_DIR}/fuzz/regressions/${target})
  endforeach()
endif()

# security
# The certificate files, the allowlist, the ZAP decision, the loopback rule and the access
# checks of dispatch, without sockets.
if(TARGET lugre_server AND TARGET lugre_cert)
  lugre_test(test_security_certs test_security_certs.c lugre_server lugre_cert lugre_test_service)
  target_link_libraries(test_security_certs PRIVATE lugre_server_headers)
endif()
# lugred with CURVE as a process on loopback: keys from `lugre keygen`, roles, owners,
# quotas per key, SIGHUP reloads, the bind rule, the CLI's key options.
if(TARGET lugre_server AND TARGET lugred AND TARGET lugre AND TARGET lugre_client)
  add_executable(test_security test_security.c)
  target_link_libraries(test_security PRIVATE lugre_client lugre_cert PkgConfig::ZMQ
                        PkgConfig::CMOCKA m lugre_test_support)
  add_dependencies(test_security lugred lugre)
  add_test(NAME test_security COMMAND test_security $<TARGET_FILE:lugred> $<TARGET_FILE:lugre>)
  set_tests_properties(test_security PROPERTIES TIMEOUT 300)
endif()

# monitor
if(TARGET lugre AND TARGET lugred)
  # lugre monitor / plot / paper as processes against lugred as a process, over TCP loopback
  add_executable(test_monitor test_monitor.c)
  target_link_libraries(test_monitor PRIVATE lugre_common lugre_test_support lugre_client
                        PkgConfig::CMOCKA m)
  target_compile_definitions(test_monitor PRIVATE
    LUGRED_PATH="$<TARGET_FILE:lugred>"
    LUGRE_PATH="$<TARGET_FILE:lugre>")
  add_dependencies(test_monitor lugred lugre)
  if(TARGET lugre-dwell)
    # a controller process of its own, recorded by the monitor
    target_compile_definitions(test_monitor PRIVATE LUGRE_DWELL_PATH="$<TARGET_FILE:lugre-dwell>")
    add_dependencies(test_monitor lugre-dwell)
  endif()
  add_test(NAME test_monitor COMMAND test_monitor)
  set_tests_properties(test_monitor PROPERTIES TIMEOUT 600)
endif()

# viewers: the MCAP writer; the bridge's protocol parts (the bridge library, client/bridge)
if(TARGET lugre_common AND TARGET lugre)
  lugre_test(test_mcap test_mcap.c lugre_common)
  pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
  lugre_test(test_bridge_proto test_bridge_proto.c lugre_bridge lugre_client lugre_descriptor
             PkgConfig::CJSON)
  set_tests_properties(test_mcap test_bridge_proto PROPERTIES LABELS unit)
endif()
# the viewers' own code against lugre bridge and the MCAP recordings (node, Chromium, Python)
add_subdirectory(viewers)

# sweep shards
# The shard contract (client/cli/commands/shard_env.c) row by row, without the process
# environment; and `lugre sweep` with the engines' variables, --out-dir and sweep-gather as
# processes.
if(TARGET lugre)
  lugre_test(test_shard_env test_shard_env.c)
  target_sources(test_shard_env PRIVATE ${PROJECT_SOURCE_DIR}/client/cli/commands/shard_env.c)
  target_include_directories(test_shard_env PRIVATE ${PROJECT_SOURCE_DIR}/client/cli/commands)
  set_tests_properties(test_shard_env PROPERTIES LABELS unit)
endif()
if(TARGET lugre AND TARGET lugre_client)
  add_executable(test_sweep_shards test_sweep_shards.c)
  target_link_libraries(test_sweep_shards PRIVATE lugre_test_support PkgConfig::CMOCKA)
  add_dependencies(test_sweep_shards lugre)
  add_test(NAME test_sweep_shards COMMAND test_sweep_shards $<TARGET_FILE:lugre>)
  set_tests_properties(test_sweep_shards PROPERTIES TIMEOUT 300 LABELS integration)
endif()

# ---- lugre fit (#20): the fitting engine, the sensitivities under it, and the command ----
if(TARGET lugre_fit)
  lugre_test(test_fit test_fit.c lugre_fit)
  set_tests_properties(test_fit PROPERTIES LABELS unit)
  # the 20 s six-parameter fit of docs/fit.md's worked example
  add_test(NAME test_fit_six COMMAND test_fit slow)
  set_tests_properties(test_fit_six PROPERTIES LABELS slow TIMEOUT 600)
  if(TARGET lugre)
    add_test(NAME test_fit_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_fit_cli.sh
                                       $<TARGET_FILE:lugre>)
    set_tests_properties(test_fit_cli PROPERTIES LABELS integration TIMEOUT 300)
  endif()
endif()

# sched: the order of work (real time, then requests, then batch) and the fair share between
# clients, on a fake clock (server/service.c, registry.c; docs/scheduling.md)
if(TARGET lugre_server)
  lugre_server_test(test_sched)
  set_tests_properties(test_sched PROPERTIES LABELS unit)
endif()

# floods (issue 24, docs/security.md): lugred and lugre bridge as processes under a soft
# descriptor limit of 1024; connection floods on loopback, plaintext and CURVE
if(TARGET lugre AND TARGET lugred)
  add_executable(test_flood test_flood.c)
  target_link_libraries(test_flood PRIVATE lugre_client lugre_test_support PkgConfig::ZMQ
                        PkgConfig::CMOCKA m)
  add_dependencies(test_flood lugred lugre)
  add_test(NAME test_flood COMMAND test_flood $<TARGET_FILE:lugred> $<TARGET_FILE:lugre>)
  set_tests_properties(test_flood PROPERTIES TIMEOUT 600 LABELS slow)
endif()

# ---- fit jobs in the daemon (#20 part 4): Fit, FitStatus, FitCancel ----
if(TARGET lugre_server AND TARGET lugre_fit)
  lugre_server_test(test_fit_jobs)
  set_tests_properties(test_fit_jobs PROPERTIES LABELS unit)
  if(TARGET lugre)
    # lugre fit --server against a lugred, Ctrl-C cancelling the job
    add_test(NAME test_fit_server COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_fit_server.sh
                                          $<TARGET_FILE:lugre> $<TARGET_FILE:lugred>)
    set_tests_properties(test_fit_server PROPERTIES LABELS integration TIMEOUT 300)
  endif()
endif()

# Labels, for a fast inner loop (`ctest --preset default -L unit`):
#   unit         one module in-process, no daemon process (seconds in all)
#   integration  programs as processes on loopback (lugred, lugre, controllers)
#   slow         the longest of those: crash, faults, persistence, monitor
# A new test names its label where it is added; scripts/test.sh fails on a test without one.
set(s_unit test_params test_friction test_plant test_integrator test_simulator test_analysis
    test_paper test_noalloc test_client test_subscriber test_config test_codec test_dispatch
    test_registry test_retry_cache test_log_limit test_session test_stream test_snapshot test_control_laws
    test_security_certs replay_fuzz_request replay_fuzz_snapshot replay_fuzz_session_file)
set(s_integration test_cli test_client_server test_server_sockets test_controllers test_security)
set(s_slow test_persist test_crash test_faults test_monitor)
foreach(label unit integration slow)
  foreach(t IN LISTS s_${label})
    if(TEST ${t})
      set_tests_properties(${t} PROPERTIES LABELS ${label})
    endif()
  endforeach()
endforeach()

# docs/controllers.md cannot rot: its C block is built here against the build tree's library,
# and docs_controllers runs every block of the guide against lugred (tests/docs/).
if(TARGET lugred AND TARGET lugre AND LUGRE_PYTHON_CLIENT)
  set(s_guide ${PROJECT_SOURCE_DIR}/docs/controllers.md)
  set(s_guide_dir ${CMAKE_CURRENT_BINARY_DIR}/docs)
  add_custom_command(
    OUTPUT ${s_guide_dir}/controller.c
    COMMAND ${LUGRE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/extract_blocks.py ${s_guide}
            ${s_guide_dir} --only controller.c
    DEPENDS ${s_guide} ${CMAKE_CURRENT_SOURCE_DIR}/docs/extract_blocks.py
    COMMENT "docs/controllers.md: extracting controller.c"
    VERBATIM)
  add_executable(docs_controller ${s_guide_dir}/controller.c)
  target_link_libraries(docs_controller PRIVATE lugre_client)
  # the default preset installs the build tree into a temporary prefix and builds the guide's
  # controller from it too; under the sanitizers only the build tree is used
  if(LUGRE_SANITIZE)
    set(s_guide_install 0)
  else()
    set(s_guide_install 1)
  endif()
  add_test(NAME docs_controllers
           COMMAND ${LUGRE_PYTHON3} -B ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_docs_controllers.py -v)
  set_tests_properties(docs_controllers PROPERTIES TIMEOUT 1200 LABELS integration
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/docs:${PROJECT_SOURCE_DIR}/client/python/tests;LUGRED=$<TARGET_FILE:lugred>;LUGRE=$<TARGET_FILE:lugre>;DOCS_C_BIN=$<TARGET_FILE:docs_controller>;LUGRE_SOURCE_DIR=${PROJECT_SOURCE_DIR};LUGRE_BUILD_DIR=${PROJECT_BINARY_DIR};LUGRE_DOCS_INSTALL=${s_guide_install};PYTHONDONTWRITEBYTECODE=1")
endif()

# Names: what include/lugre does not declare is lugri_*/LUGRI_* (tests/tools/rename_internal.sh
# renames it; --check fails while something is left). Needs the git checkout's file list.
find_program(LUGRE_GIT git)
if(LUGRE_GIT AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  add_test(NAME rename_internal_check
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tools/rename_internal.sh --no-build
                   --build-dir ${PROJECT_BINARY_DIR} --check)
  set_tests_properties(rename_internal_check PROPERTIES LABELS unit)
endif()

# ---- fmu (issue 21): the FMUs through the project's own importer (fmu_import.c) ----------------
# test_fmu dlopens the binaries unpacked from the FMUs; in the sanitize preset the binaries are
# instrumented too and resolve the sanitizer runtime from this test program.
if(TARGET lugre_fmus)
  find_program(LUGRE_XMLLINT xmllint REQUIRED) # Debian: libxml2-utils (scripts/deps.sh)
  add_executable(test_fmu test_fmu.c fmu_import.c)
  target_include_directories(test_fmu PRIVATE ${PROJECT_SOURCE_DIR}/fmu)
  target_link_libraries(test_fmu PRIVATE lugre_test_support PkgConfig::CMOCKA ${CMAKE_DL_LIBS} m)
  if(LUGRE_SANITIZE)
    set(s_fmu_sanitized 1)
  else()
    set(s_fmu_sanitized 0)
  endif()
  target_compile_definitions(test_fmu PRIVATE
    LUGRE_FMU3_PATH="${LUGRE_FMU3}" LUGRE_FMU2_PATH="${LUGRE_FMU2}"
    LUGRE_CMAKE="${CMAKE_COMMAND}" LUGRE_NM="${CMAKE_NM}" LUGRE_OBJDUMP="${CMAKE_OBJDUMP}"
    LUGRE_XMLLINT="${LUGRE_XMLLINT}"
    LUGRE_CLI="$<TARGET_FILE:lugre>" LUGRE_SANITIZED=${s_fmu_sanitized}
    LUGRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_fmu lugre_fmus lugre)
  add_test(NAME test_fmu COMMAND test_fmu)
  set_tests_properties(test_fmu PROPERTIES TIMEOUT 300 LABELS unit)
  # the trace against `lugre simulate` (the CLI and its embedded server as a process)
  add_test(NAME test_fmu_simulate COMMAND test_fmu simulate)
  set_tests_properties(test_fmu_simulate PROPERTIES TIMEOUT 300 LABELS integration)
endif()

# lugred's readiness for systemd (server/sd_ready.c; the deb helper's, #25)
if(TARGET lugre_sd_ready)
  lugre_test(test_sd_ready test_sd_ready.c lugre_sd_ready)
  target_link_libraries(test_sd_ready PRIVATE lugre_server_headers)
  if(SYSTEMD_FOUND)
    target_compile_definitions(test_sd_ready PRIVATE LUGRI_HAVE_SYSTEMD)
  endif()
  set_tests_properties(test_sd_ready PROPERTIES LABELS unit)
endif()

# ---- runtime (#23): what happens when things go wrong at run time ----
# every follower of a daemon SIGKILLed under it says "lugred at EP stopped answering"
if(TARGET lugre AND TARGET lugred AND TARGET lugre-dwell)
  add_executable(test_dead_daemon test_dead_daemon.c)
  target_link_libraries(test_dead_daemon PRIVATE lugre_test_support lugre_client
                        PkgConfig::CMOCKA m)
  target_compile_definitions(test_dead_daemon PRIVATE
    LUGRED_PATH="$<TARGET_FILE:lugred>"
    LUGRE_PATH="$<TARGET_FILE:lugre>"
    LUGRE_DWELL_PATH="$<TARGET_FILE:lugre-dwell>")
  add_dependencies(test_dead_daemon lugred lugre lugre-dwell)
  add_test(NAME test_dead_daemon COMMAND test_dead_daemon)
  set_tests_properties(test_dead_daemon PROPERTIES TIMEOUT 600 LABELS integration)
endif()
# lugred's last lines and exit status tell what is on disk when its state dir turned read-only
if(TARGET lugred)
  add_executable(test_shutdown_truth test_shutdown_truth.c)
  target_link_libraries(test_shutdown_truth PRIVATE lugre_test_support lugre_client
                        PkgConfig::CMOCKA m)
  add_dependencies(test_shutdown_truth lugred)
  add_test(NAME test_shutdown_truth COMMAND test_shutdown_truth $<TARGET_FILE:lugred>)
  set_tests_properties(test_shutdown_truth PROPERTIES TIMEOUT 300 LABELS slow
                       SKIP_RETURN_CODE 77)
endif()

# ---- the trace sink and lugre plot on MCAP and sweep CSVs (#22, #23 item 7) ----
# The sink every recording command writes through (CSV or MCAP, FILE.part renamed when whole);
# `lugre plot` on an MCAP recording and a sweep CSV, as processes, with a fake gnuplot that
# keeps what it was given (and the real one for the PNG when installed).
if(TARGET lugre_common)
  lugre_test(test_trace_sink test_trace_sink.c lugre_common)
  set_tests_properties(test_trace_sink PROPERTIES LABELS unit)
endif()
if(TARGET lugre AND TARGET lugre_common)
  lugre_test(test_plot test_plot.c lugre_common)
  target_compile_definitions(test_plot PRIVATE LUGRE_PATH="$<TARGET_FILE:lugre>")
  add_dependencies(test_plot lugre)
  set_tests_properties(test_plot PROPERTIES LABELS integration)
endif()

# ---- the stream's slow subscribers against the memory budget (#19) ----
add_executable(test_stream_budget test_stream_budget.c)
target_link_libraries(test_stream_budget PRIVATE lugre_test_support lugre_client PkgConfig::ZMQ PkgConfig::CMOCKA m)
add_dependencies(test_stream_budget lugred)
add_test(NAME test_stream_budget COMMAND test_stream_budget $<TARGET_FILE:lugred>)
set_tests_properties(test_stream_budget PROPERTIES LABELS slow TIMEOUT 300)
