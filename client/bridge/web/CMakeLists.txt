# The page of lugre bridge, built at build time into the build tree's share/lugre/web (where the
# bridge finds it beside bin/) and installed to share/lugre/web: uPlot and protobufjs from npm,
# pinned by package-lock.json, bundled with esbuild (build.cmake). Nothing of it is committed.
# Without npm the bridge still builds and serves "page not built".
find_program(LUGRE_NPM npm)
set(LUGRE_WEB_OUT ${PROJECT_BINARY_DIR}/share/lugre/web)
if(LUGRE_NPM)
  set(web_src package.json package-lock.json page.js index.html)
  list(TRANSFORM web_src PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web.stamp
    COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work
            -DOUT=${LUGRE_WEB_OUT} -DNPM=${LUGRE_NPM} -P ${CMAKE_CURRENT_SOURCE_DIR}/build.cmake
    COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/web.stamp
    DEPENDS ${web_src} ${CMAKE_CURRENT_SOURCE_DIR}/build.cmake
    COMMENT "lugre bridge: the web page (npm ci, esbuild)"
    VERBATIM)
  add_custom_target(lugre_web ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/web.stamp)
else()
  message(STATUS "lugre bridge: npm not found, the web page is not built (the bridge says so)")
endif()
install(DIRECTORY ${LUGRE_WEB_OUT} DESTINATION ${CMAKE_INSTALL_DATADIR}/lugre OPTIONAL)
