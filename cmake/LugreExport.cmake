# The installed tree: the libraries an outside program links (shared with SONAME and static),
# the public headers, the programs, pkg-config files and the CMake package `lugre`.
#
# In the build tree the programs and tests link the internal static libraries (lugre_sim,
# lugre_client, lugre_server, lugre_proto, lugre_cert). The installed libraries are made from
# the same object files, so nothing is compiled twice:
#   liblugre-sim     the numerical core                          (lugre::sim)
#   liblugre-client  client library + lugre.v1 codec + key files (lugre::client)
#   liblugre-server  the embeddable daemon + codec + key files   (lugre::server)
# A shared library exports exactly the functions its public headers declare (a version script
# made from include/lugre/*.h), so the internal modules (registry, codec, handlers, ...) are
# not part of its ABI.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
find_package(Threads REQUIRED)

set(LUGRE_SOVERSION 0)
set(LUGRE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/lugre)
# The .pc files find the prefix from where they lie, so an installed tree can be moved
# (cmake --install --prefix P, a .deb, a container) and still be found.
file(RELATIVE_PATH LUGRE_PC_TO_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)

# s_version_script(OUT HEADERS...): a linker version script exporting the lugre_* functions
# declared in HEADERS (and nothing else).
function(s_version_script out)
  set(names "")
  foreach(h IN LISTS ARGN)
    file(READ ${PROJECT_SOURCE_DIR}/include/lugre/${h} text)
    string(REGEX MATCHALL "[a-z_ *]lugre_[a-z0-9_]+[ ]*\\(" decls "${text}")
    foreach(d IN LISTS decls)
      string(REGEX REPLACE "^.*(lugre_[a-z0-9_]+).*$" "\\1" name "${d}")
      list(APPEND names ${name})
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES names)
  list(SORT names)
  list(JOIN names ";\n    " body)
  # written only when it changes: every shared library relinks when its script is newer, and
  # a configure that rewrote it each time made a no-op build relink them all
  file(WRITE ${out}.new "/* generated from include/lugre/{${ARGN}} */\nLUGRE_${LUGRE_SOVERSION} {\n  global:\n    ${body};\n  local: *;\n};\n")
  file(COPY_FILE ${out}.new ${out} ONLY_IF_DIFFERENT)
  file(REMOVE ${out}.new)
endfunction()

# s_export_library(NAME name OBJECTS targets... HEADERS h... PUBLIC_DEPS t... PRIVATE_DEPS t...)
function(s_export_library)
  cmake_parse_arguments(A "" "NAME" "OBJECTS;HEADERS;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(objs "")
  foreach(t IN LISTS A_OBJECTS)
    list(APPEND objs $<TARGET_OBJECTS:${t}>)
  endforeach()
  set(map ${PROJECT_BINARY_DIR}/cmake/lugre-${A_NAME}.map)
  s_version_script(${map} ${A_HEADERS})
  add_library(lugre_${A_NAME}_shared SHARED ${objs})
  add_library(lugre_${A_NAME}_static STATIC ${objs})
  set_target_properties(lugre_${A_NAME}_shared PROPERTIES
    OUTPUT_NAME lugre-${A_NAME} VERSION ${PROJECT_VERSION} SOVERSION ${LUGRE_SOVERSION}
    EXPORT_NAME ${A_NAME} LINK_DEPENDS ${map}
    INSTALL_RPATH "$ORIGIN") # liblugre-client finds liblugre-sim beside it, wherever installed
  target_link_options(lugre_${A_NAME}_shared PRIVATE "LINKER:--version-script=${map}"
                      "LINKER:--no-undefined")
  set_target_properties(lugre_${A_NAME}_static PROPERTIES
    OUTPUT_NAME lugre-${A_NAME} EXPORT_NAME ${A_NAME}_static)
  foreach(kind shared static)
    set(t lugre_${A_NAME}_${kind})
    target_include_directories(${t} PUBLIC
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    foreach(d IN LISTS A_PUBLIC_DEPS)
      target_link_libraries(${t} PUBLIC lugre_${d}_${kind})
    endforeach()
    target_link_libraries(${t} PRIVATE ${A_PRIVATE_DEPS})
    set_target_properties(${t} PROPERTIES ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
                                          LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
  endforeach()
  install(TARGETS lugre_${A_NAME}_shared lugre_${A_NAME}_static EXPORT lugreTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  configure_file(${PROJECT_SOURCE_DIR}/cmake/pkgconfig/lugre-${A_NAME}.pc.in
                 ${PROJECT_BINARY_DIR}/cmake/lugre-${A_NAME}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/cmake/lugre-${A_NAME}.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endfunction()

set(LUGRE_SUNDIALS_LIBS SUNDIALS::cvodes SUNDIALS::arkode SUNDIALS::nvecserial
    SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
s_export_library(NAME sim OBJECTS lugre_sim HEADERS error.h sim.h
                 PRIVATE_DEPS ${LUGRE_SUNDIALS_LIBS})
s_export_library(NAME client OBJECTS lugre_client lugre_clock lugre_wire lugre_proto lugre_cert
                 HEADERS client.h cert.h PUBLIC_DEPS sim
                 PRIVATE_DEPS PkgConfig::ZMQ PkgConfig::PROTOBUFC PkgConfig::SODIUM m)
if(TARGET lugre_server)
  # the fit jobs carry the fit engine and the core's sensitivities (internal to lugre-sim)
  # lugred's "did you mean" (config.c) needs common's suggester, hidden by the version script
  s_export_library(NAME server OBJECTS lugre_server lugre_fit lugre_sim lugre_clock lugre_wire lugre_wire_fit lugre_proto
                                       lugre_cert lugre_suggest
                   HEADERS server.h PUBLIC_DEPS sim
                   PRIVATE_DEPS PkgConfig::ZMQ PkgConfig::PROTOBUFC PkgConfig::SODIUM
                                PkgConfig::CMINPACK ${LUGRE_SUNDIALS_LIBS} Threads::Threads m)
endif()

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/lugre DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_SOURCE_DIR}/proto/lugre/v1/lugre.proto
        DESTINATION ${CMAKE_INSTALL_DATADIR}/lugre/proto/lugre/v1)
foreach(p lugred lugre lugre-dwell lugre-position)
  if(TARGET ${p})
    install(TARGETS ${p} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

install(EXPORT lugreTargets NAMESPACE lugre:: DESTINATION ${LUGRE_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/lugreConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/lugreConfig.cmake INSTALL_DESTINATION ${LUGRE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/lugreConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/lugreConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/lugreConfigVersion.cmake
        DESTINATION ${LUGRE_CMAKE_DIR})
