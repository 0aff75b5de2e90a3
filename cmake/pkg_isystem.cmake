# lugri_pkg_isystem_to_includes(TARGET): an imported pkg-config target's "-isystem DIR" compile
# options become include directories. libzmq's Cflags carry "-isystem /usr/include/mit-krb5";
# CMake's FindPkgConfig (3.25) moves it into the include directories on the first configure of
# a tree only, and leaves it a compile option on every later one (those read its cache, which
# holds it unmoved). So the first reconfigure of a new tree changed the command line of every
# object that sees libzmq and rebuilt them all. Doing the move each time makes every configure
# give the first one's commands.
function(lugri_pkg_isystem_to_includes target)
  get_target_property(opts ${target} INTERFACE_COMPILE_OPTIONS)
  if(NOT opts)
    return()
  endif()
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT dirs)
    set(dirs "")
  endif()
  set(keep "")
  set(next_is_dir FALSE)
  foreach(o IN LISTS opts)
    if(next_is_dir)
      list(APPEND dirs "${o}")
      set(next_is_dir FALSE)
    elseif(o STREQUAL "-isystem")
      set(next_is_dir TRUE)
    elseif(o MATCHES "^-isystem(.+)$")
      list(APPEND dirs "${CMAKE_MATCH_1}")
    else()
      list(APPEND keep "${o}")
    endif()
  endforeach()
  set_target_properties(${target} PROPERTIES INTERFACE_COMPILE_OPTIONS "${keep}"
                                             INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
endfunction()
