# CURVE certificates in the czmq file format: read by lugred (its key, the allowlist) and by
# the clients, written by `lugre keygen`. A library of its own so that neither the server nor
# the client library depends on the other.
add_library(lugre_cert STATIC cert.c)
target_include_directories(lugre_cert PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(lugre_cert PUBLIC PkgConfig::ZMQ PRIVATE PkgConfig::SODIUM)
set_target_properties(lugre_cert PROPERTIES POSITION_INDEPENDENT_CODE ON)
