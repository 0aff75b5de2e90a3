# liblugre-client: REQ with Lazy Pirate retries, SUB with gap recovery, key files.
find_package(Threads REQUIRED)

add_library(lugre_client STATIC
  client.c
  calls.c
  calls_batch.c
  calls_fit.c
  keys.c
  link.c
  subscriber.c)
target_include_directories(lugre_client
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_client PUBLIC lugre_wire lugre_proto lugre_sim lugre_cert PkgConfig::ZMQ
                      PRIVATE lugre_clock PkgConfig::SODIUM)
set_target_properties(lugre_client PROPERTIES POSITION_INDEPENDENT_CODE ON)
