# Benchmarks (only with LUGRE_BUILD_BENCH, default ON; the sanitize preset turns it off).
# Nothing here is installed. Build them optimised: the default preset is RelWithDebInfo.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
  message(WARNING "bench: CMAKE_BUILD_TYPE is '${CMAKE_BUILD_TYPE}'; timings are only "
                  "meaningful in an optimised build (Release or RelWithDebInfo)")
endif()

# The helpers the tests share (lugred as a process, a line from a pipe, network faults); built
# here too when the tests are not.
if(NOT TARGET lugre_test_support)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/support ${CMAKE_CURRENT_BINARY_DIR}/support)
endif()

# bench_core: project vs. a minimal CVODE program vs. scipy on the paper's Figure 4 case.
add_executable(bench_core bench_core.c cvode_floor.c)
target_link_libraries(bench_core PRIVATE lugre_common lugre_sim
  SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
# Where bench_core finds scipy_baseline.py by default (--scipy-script overrides it).
target_compile_definitions(bench_core PRIVATE BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# bench_service: lugred over TCP loopback (Step round trip vs a bare REQ/REP echo, stream
# throughput, 10,000 sessions) and where a session's memory goes.
if(TARGET lugred)
  add_executable(bench_service bench_service.c bench_proc.c service_latency.c bench_tenancy.c)
  target_link_libraries(bench_service PRIVATE lugre_common lugre_sim lugre_proto PkgConfig::ZMQ
    SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
  # batch_step, gapped round trips, ipc and the embedded inproc server (service_latency.c)
  find_package(Threads REQUIRED)
  target_link_libraries(bench_service PRIVATE lugre_server Threads::Threads lugre_test_support)
  target_compile_definitions(bench_service PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>")
  add_dependencies(bench_service lugred)
endif()

# bench_control: the controllers' loop against lugred: lockstep cycle time beside the bare
# Step round trip, and the pacing of a real-time session (JSON lines; see bench_control.c).
if(TARGET lugred AND TARGET lugre_ctlrun)
  add_executable(bench_control bench_control.c)
  target_link_libraries(bench_control PRIVATE lugre_ctlrun lugre_server lugre_common lugre_test_support)
  target_compile_definitions(bench_control PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>")
  add_dependencies(bench_control lugred)
endif()

# bench_load: 50 clients stepping their own sessions against lugred dropping 1 % of replies
# (every final index exact, requests/s, p50/p99) and a subscriber stalled meanwhile,
# --soak-seconds for the resident set over time, --checkpoint-sessions for a --state-dir
# checkpoint of many sessions (see the files).
if(TARGET lugred AND TARGET lugre_client)
  find_package(Threads REQUIRED)
  add_executable(bench_load bench_load.c bench_proc.c load_stall.c load_checkpoint.c
                 load_faults.c)
  # --faults: the nftables helper the network fault test uses (support/netfault.c)
  target_link_libraries(bench_load PRIVATE lugre_common lugre_client Threads::Threads m
                        lugre_test_support)
  target_compile_definitions(bench_load PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>")
  add_dependencies(bench_load lugred)
endif()

# bench_fmu: the FMU's fmi3DoStep (dlopened from the unpacked lugre-capsule.fmu, as an importer
# does) against the core's lugre_sim_step for the same steps, ratios in one run.
if(TARGET lugre_fmus)
  add_executable(bench_fmu bench_fmu.c ${PROJECT_SOURCE_DIR}/tests/fmu_import.c)
  target_include_directories(bench_fmu PRIVATE ${PROJECT_SOURCE_DIR}/fmu ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(bench_fmu PRIVATE lugre_sim lugre_test_support ${CMAKE_DL_LIBS} m)
  target_compile_definitions(bench_fmu PRIVATE LUGRE_FMU3_PATH="${LUGRE_FMU3}"
                             LUGRE_CMAKE="${CMAKE_COMMAND}")
  add_dependencies(bench_fmu lugre_fmus)
endif()

# bench_fit: a six-parameter fit of a 20 s trace, the sensitivity Jacobian of lugre fit
# against finite differences in the same run (seconds, model runs; see bench/README.md).
if(TARGET lugre_fit)
  add_executable(bench_fit bench_fit.c)
  target_link_libraries(bench_fit PRIVATE lugre_fit lugre_common)
  target_include_directories(bench_fit PRIVATE ${PROJECT_SOURCE_DIR}/sim)
endif()

# bench_flood: lugred's descriptors, CPU and a new client's Hello latency before, during and
# after a flood of 2000 silent connections, as shipped and at a hard limit of 1024 (floods,
# docs/security.md; JSON lines).
if(TARGET lugred AND TARGET lugre_client)
  add_executable(bench_flood bench_flood.c)
  target_link_libraries(bench_flood PRIVATE lugre_client lugre_test_support)
  target_compile_definitions(bench_flood PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>")
  add_dependencies(bench_flood lugred)
endif()

# bench_matlab: the Octave client's Step round trip against the C client's, one lugred, one run
# (octave-cli runs bench_matlab_step.m on the build tree's client/matlab).
if(TARGET lugred AND TARGET lugre_matlab)
  add_executable(bench_matlab bench_matlab.c bench_proc.c)
  target_link_libraries(bench_matlab PRIVATE lugre_client lugre_test_support m)
  target_compile_definitions(bench_matlab PRIVATE LUGRED_PATH="$<TARGET_FILE:lugred>"
    LUGRE_MATLAB_DIR="${LUGRE_MATLAB_DIR}" BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(bench_matlab lugred lugre_matlab)
endif()

# bench_fit_service: Step round trips with and without a fit job running beside them on the
# daemon (lugre fit in the daemon, docs/fit.md), and how long a cancel takes.
if(TARGET lugre_server AND TARGET lugre_fit)
  add_executable(bench_fit_service bench_fit_service.c)
  target_link_libraries(bench_fit_service PRIVATE lugre_client lugre_server PkgConfig::ZMQ m)
endif()
