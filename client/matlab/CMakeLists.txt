# The Octave/MATLAB client: the classdefs of +lugre and lugre_mex, one MEX file over the shared
# liblugre-client, built with Octave's mkoctfile (Debian: liboctave-dev) when it is there.
# The same C source builds with MATLAB's `mex -R2018a` (docs/matlab.md); CMake drives Octave's.
#
# Two copies of the MEX are linked: one for the build tree, with the build tree's lib/ as its
# run path, laid out beside a copy of +lugre (build/.../client/matlab: addpath it and go), and
# one for `cmake --install` (component matlab) into PREFIX/share/lugre/matlab, whose run path
# is $ORIGIN/<the way to PREFIX/lib>, so the installed tree can be moved.
option(LUGRE_MATLAB_CLIENT "Build and test the Octave/MATLAB client (client/matlab)" ON)
if(NOT LUGRE_MATLAB_CLIENT)
  return()
endif()
find_program(LUGRE_MKOCTFILE mkoctfile)
if(NOT LUGRE_MKOCTFILE OR NOT EXISTS "${LUGRE_MKOCTFILE}")
  message(STATUS "client/matlab: mkoctfile not found (Debian: liboctave-dev): the Octave/MATLAB "
                 "client is not built (scripts/deps.sh installs it)")
  return()
endif()
# Under LUGRE_SANITIZE the MEX is built with the sanitizers too (mkoctfile takes CFLAGS and
# LDFLAGS from the environment) and linked to the sanitized liblugre-client. octave itself is
# not built with AddressSanitizer, so its runtime must come first in the process: the tests
# preload it (LUGRE_OCTAVE_PRELOAD, GCC's libasan and libubsan) into octave-cli.
set(s_mex_env "")
set(LUGRE_OCTAVE_PRELOAD "" CACHE INTERNAL "sanitizer runtimes octave-cli must preload")
if(LUGRE_SANITIZE)
  set(s_rt "")
  foreach(lib libasan.so libubsan.so)
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=${lib}
                    OUTPUT_VARIABLE s_path OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${s_path}" OR NOT EXISTS "${s_path}")
      message(STATUS "client/matlab: not built under LUGRE_SANITIZE: ${CMAKE_C_COMPILER} does not "
                     "name its ${lib} (octave, not built with the sanitizers, must preload it)")
      return()
    endif()
    list(APPEND s_rt ${s_path})
  endforeach()
  list(JOIN s_rt ":" s_preload)
  set(LUGRE_OCTAVE_PRELOAD "${s_preload}" CACHE INTERNAL "sanitizer runtimes octave-cli must preload")
  execute_process(COMMAND ${LUGRE_MKOCTFILE} -p CFLAGS OUTPUT_VARIABLE s_cflags
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${LUGRE_MKOCTFILE} -p LDFLAGS OUTPUT_VARIABLE s_ldflags
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(s_mex_env ${CMAKE_COMMAND} -E env
      "CFLAGS=${s_cflags} -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
      "LDFLAGS=${s_ldflags} -fsanitize=address,undefined")
  message(STATUS "client/matlab: the MEX with ASan and UBSan; its tests preload ${s_preload} "
                 "into octave-cli")
endif()
message(STATUS "client/matlab: the Octave/MATLAB client, with ${LUGRE_MKOCTFILE}")
include(GNUInstallDirs)

set(s_mex_sources lugre_mex.c mex_client.c mex_subscriber.c mex_handles.c mex_util.c)
list(TRANSFORM s_mex_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/mex/)
set(s_mex_deps ${s_mex_sources} ${CMAKE_CURRENT_SOURCE_DIR}/mex/mex_util.h
    ${CMAKE_CURRENT_SOURCE_DIR}/mex/mex_cmds.h ${PROJECT_SOURCE_DIR}/include/lugre/client.h)
set(s_mex_flags -R2018a -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -std=c11
    -D_POSIX_C_SOURCE=200809L -I${PROJECT_SOURCE_DIR}/include)
if(LUGRE_WERROR)
  list(APPEND s_mex_flags -Werror)
endif()
set(s_mex_libs -L$<TARGET_FILE_DIR:lugre_client_shared> -llugre-client -llugre-sim)
set(LUGRE_MATLAB_DIR ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL
    "the build tree's Octave/MATLAB folder (+lugre and lugre_mex.mex)")

# mkoctfile runs its link line through a shell: the $ of $ORIGIN reaches the linker only
# escaped (unescaped it is emptied, and the MEX cannot find its library).
file(RELATIVE_PATH s_to_lib /p/${CMAKE_INSTALL_DATADIR}/lugre/matlab /p/${CMAKE_INSTALL_LIBDIR})
set(s_build_mex ${CMAKE_CURRENT_BINARY_DIR}/lugre_mex.mex)
set(s_install_mex ${CMAKE_CURRENT_BINARY_DIR}/install/lugre_mex.mex)
add_custom_command(
  OUTPUT ${s_build_mex}
  COMMAND ${s_mex_env} ${LUGRE_MKOCTFILE} --mex ${s_mex_flags} ${s_mex_sources} ${s_mex_libs}
          -Wl,-rpath,$<TARGET_FILE_DIR:lugre_client_shared> -o ${s_build_mex}
  DEPENDS ${s_mex_deps} lugre_client_shared lugre_sim_shared
  COMMENT "mkoctfile --mex lugre_mex.mex (build tree)"
  VERBATIM)
add_custom_command(
  OUTPUT ${s_install_mex}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/install
  COMMAND ${s_mex_env} ${LUGRE_MKOCTFILE} --mex ${s_mex_flags} ${s_mex_sources} ${s_mex_libs}
          "-Wl,-rpath,\\$ORIGIN/${s_to_lib}" -o ${s_install_mex}
  DEPENDS ${s_mex_deps} lugre_client_shared lugre_sim_shared
  COMMENT "mkoctfile --mex lugre_mex.mex (installed: run path $ORIGIN/${s_to_lib})"
  VERBATIM)

# +lugre beside the build tree's MEX, as installed
set(s_m_files Client.m Subscriber.m)
set(s_m_out "")
foreach(f IN LISTS s_m_files)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/+lugre/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/+lugre/${f}
            ${CMAKE_CURRENT_BINARY_DIR}/+lugre/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/+lugre/${f}
    VERBATIM)
  list(APPEND s_m_out ${CMAKE_CURRENT_BINARY_DIR}/+lugre/${f})
endforeach()
add_custom_target(lugre_matlab ALL DEPENDS ${s_build_mex} ${s_install_mex} ${s_m_out})

set(s_dest ${CMAKE_INSTALL_DATADIR}/lugre/matlab)
install(FILES ${s_install_mex} DESTINATION ${s_dest} COMPONENT matlab)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/+lugre DESTINATION ${s_dest} COMPONENT matlab)
install(FILES examples/lugre_position.m examples/live_plot.m
        DESTINATION ${s_dest}/examples COMPONENT matlab)

add_subdirectory(tests)
