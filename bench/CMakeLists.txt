# Benchmarks (only with LUGRE_BUILD_BENCH, default ON; the sanitize preset turns it off).
# Nothing here is installed. Build them optimised: the default preset is RelWithDebInfo.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
  message(WARNING "bench: CMAKE_BUILD_TYPE is '${CMAKE_BUILD_TYPE}'; timings are only "
                  "meaningful in an optimised build (Release or RelWithDebInfo)")
endif()

# bench_core: project vs. a minimal CVODE program vs. scipy on the paper's Figure 4 case.
add_executable(bench_core bench_core.c cvode_floor.c)
target_link_libraries(bench_core PRIVATE lugre_sim
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
# Where bench_core finds scipy_baseline.py by default (--scipy-script overrides it).
target_compile_definitions(bench_core PRIVATE BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
