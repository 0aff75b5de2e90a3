# One cmocka test file per module. lugre_test(NAME SOURCE LIBS...) adds a test executable.
function(lugre_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} PkgConfig::CMOCKA)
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

# client
if(TARGET lugre_client)
  find_package(Threads REQUIRED)
  # lugre_client_test(NAME SOURCES...): a client test with the fake peer and the CLI sources'
  # headers at hand.
  function(lugre_client_test name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE lugre_client lugre_proto PkgConfig::ZMQ PkgConfig::CMOCKA
                          Threads::Threads)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/client)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 300)
  endfunction()
  lugre_client_test(test_client test_client.c fake_peer.c)
endif()
