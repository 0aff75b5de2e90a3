# lugre_bridge: the bridge of `lugre bridge` as a library of its own (bridge.h is its
# interface): a client of lugred (client/lib) that serves its sessions to viewers, on
# libwebsockets (with OpenSSL) for the WebSocket and HTTP server and cJSON for the clients'
# JSON messages (Debian: libwebsockets-dev, libcjson-dev); and its page (web/).
find_package(Threads REQUIRED)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
include(GNUInstallDirs)

add_library(lugre_bridge STATIC
  bridge.c
  bridge_opts.c
  bridge_addr.c
  bridge_hub.c
  bridge_lugred.c
  bridge_backfill.c
  bridge_decimate.c
  bridge_fox.c
  bridge_ws.c
  bridge_subs.c
  bridge_http.c
  bridge_zmq.c)
target_include_directories(lugre_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lugre_bridge PRIVATE LUGRE_VERSION="${PROJECT_VERSION}")
# public: the front ends name the installed page in their --help
target_compile_definitions(lugre_bridge PUBLIC
                           LUGRE_WEB_ROOT="${CMAKE_INSTALL_FULL_DATADIR}/lugre/web")
# lugre_common public: bridge_internal.h (the tests' view) names its sample_msg.h
target_link_libraries(lugre_bridge PUBLIC lugre_client lugre_common
                      PRIVATE PkgConfig::LWS PkgConfig::CJSON Threads::Threads m)
add_subdirectory(web) # the bridge's page
