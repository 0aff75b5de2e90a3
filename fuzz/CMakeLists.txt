# libFuzzer targets (only with -DLUGRE_FUZZ=ON and clang; scripts/fuzz.sh configures them with
# -fsanitize=fuzzer-no-link,address,undefined on everything and runs each for a bounded time):
#   fuzz_request       request bytes -> decode -> validate -> dispatch, against a live registry
#   fuzz_snapshot      Snapshot blob bytes -> decode -> simulator restore -> steps
#   fuzz_session_file  --state-dir session file bytes -> the daemon's load path -> requests
# gen_corpus writes the seed corpus (fuzz/corpus/<target>/).
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LUGRE_FUZZ needs clang (libFuzzer): configure with CC=clang, "
                      "or run scripts/fuzz.sh")
endif()

add_library(lugre_fuzz_common STATIC fuzz_common.c)
target_include_directories(lugre_fuzz_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_fuzz_common PUBLIC lugre_server lugre_server_headers)

foreach(target fuzz_request fuzz_snapshot fuzz_session_file)
  add_executable(${target} ${target}.c)
  target_link_libraries(${target} PRIVATE lugre_fuzz_common)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(gen_corpus gen_corpus.c)
target_link_libraries(gen_corpus PRIVATE lugre_fuzz_common)
