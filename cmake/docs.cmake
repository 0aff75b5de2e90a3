# Man pages (lugred.8, lugre.1, lugre-dwell.1, lugre-position.1) and bash completions,
# generated after the build from the programs' own option tables: each program prints them
# with a hidden --help-man / --help-completion (lugred's from server/config.c's rows, on the
# same parser: common/opt.h), so they cannot disagree with what the programs parse.
# Installed by `cmake --install` (component doc) into ${CMAKE_INSTALL_MANDIR} and
# ${CMAKE_INSTALL_DATADIR}/bash-completion/completions.
include(GNUInstallDirs)
set(LUGRE_DOC_DIR ${PROJECT_BINARY_DIR}/doc)
set(_lugre_doc_outs)

# lugre_doc(TARGET MAN_SECTION PROGRAM_NAME MAN_ARGS COMPLETION_ARGS): ARGS separated by |
function(lugre_doc target section name man_args completion_args)
  set(man ${LUGRE_DOC_DIR}/man${section}/${name}.${section})
  set(comp ${LUGRE_DOC_DIR}/completions/${name})
  add_custom_command(
    OUTPUT ${man} ${comp}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LUGRE_DOC_DIR}/man${section}
            ${LUGRE_DOC_DIR}/completions
    COMMAND ${CMAKE_COMMAND} -DPROG=$<TARGET_FILE:${target}> "-DARGS=${man_args}" -DOUT=${man}
            -P ${PROJECT_SOURCE_DIR}/cmake/doc_run.cmake
    COMMAND ${CMAKE_COMMAND} -DPROG=$<TARGET_FILE:${target}> "-DARGS=${completion_args}"
            -DOUT=${comp} -P ${PROJECT_SOURCE_DIR}/cmake/doc_run.cmake
    DEPENDS ${target} ${PROJECT_SOURCE_DIR}/cmake/doc_run.cmake
    COMMENT "man page and bash completion of ${name}"
    VERBATIM)
  install(FILES ${man} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section} COMPONENT doc)
  install(FILES ${comp} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
          COMPONENT doc)
  set(_lugre_doc_outs ${_lugre_doc_outs} ${man} ${comp} PARENT_SCOPE)
endfunction()

foreach(prog lugred lugre lugre-dwell lugre-position)
  if(TARGET ${prog})
    if(prog STREQUAL "lugred")
      lugre_doc(${prog} 8 ${prog} "--help-man" "--help-completion")
    else()
      lugre_doc(${prog} 1 ${prog} "--help-man" "--help-completion")
    endif()
  endif()
endforeach()
if(_lugre_doc_outs)
  add_custom_target(lugre_docs ALL DEPENDS ${_lugre_doc_outs})
endif()
