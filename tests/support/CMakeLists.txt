# lugre_test_support: what the tests and the benchmarks share instead of copying it, one concern
# a file (include them as "support/NAME.h"):
#   proc.c        programs as processes: run to completion, lugred on free ports until ready
#   fs.c          temporary directories, rm -rf, a whole file (or waited on for a text), files
#                 counted, a line from a pipe
#   clock.c       now_s and sleep_s: the monotonic clock in seconds
#   approx.h      cmocka assertions on doubles (assert_close, assert_rel, assert_nan), EXPECT
#   replies.h     cmocka checks on a Reply: reply_code, assert_ok, assert_error
#   client.h      cmocka helpers on the client library: a client ready or patient, steps
#                 checked, a worker thread's client ended
#   json_check.c  JSON read strictly (RFC 8259) through cJSON (Debian: libcjson-dev)
#   fake_peer.c   a fake lugred (ROUTER on a thread) for the client library's tests
#   netfault.c    real network faults in a namespace of the test's own (unshare, nftables)
#   flood.c       connection floods on loopback; descriptors, CPU and memory of a process
#   pty.c         a program on a pseudo-terminal of the test's own: spawned, its screen read
find_package(Threads REQUIRED)
add_library(lugre_test_support STATIC proc.c fs.c clock.c json_check.c fake_peer.c netfault.c
  flood.c pty.c)
target_include_directories(lugre_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(lugre_test_support PUBLIC lugre_proto PkgConfig::ZMQ Threads::Threads)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
target_link_libraries(lugre_test_support PUBLIC PkgConfig::CJSON)

# lugre_test_service: for the tests of the server's modules (they see server/'s headers)
#   requests.c    a service in process (req_config, req_service_new), Step and SessionRef
#                 requests built, a Request through the dispatch table, its Reply unpacked
if(TARGET lugre_server)
  add_library(lugre_test_service STATIC requests.c)
  target_link_libraries(lugre_test_service PUBLIC lugre_test_support lugre_server
                        lugre_server_headers)
endif()
