# common/: the toolkit every program shares, the daemon included, below both server/ and
# client/ (it links the core's headers only, for "did you mean" over parameter names).
# lugre_clock: the one monotonic and wall clock; a library of its own so that the client
# library takes the clock and nothing else (its installed form, liblugre-client, is made from
# these object files: cmake/LugreExport.cmake).
add_library(lugre_clock STATIC clock.c)
target_include_directories(lugre_clock PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(lugre_clock PROPERTIES POSITION_INDEPENDENT_CODE ON)

# lugre_suggest: "did you mean" (suggest.c); a library of its own so that the server library
# takes it for lugred's options (config.c) without the rest of the toolkit (its installed
# form, liblugre-server, is made from these object files too: cmake/LugreExport.cmake).
add_library(lugre_suggest STATIC suggest.c)
target_include_directories(lugre_suggest PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_suggest PUBLIC lugre_sim)
set_target_properties(lugre_suggest PROPERTIES POSITION_INDEPENDENT_CODE ON)

# lugre_toolkit: the option parser (one table drives parsing, bounds, environment, --help, man
# page and completion), "did you mean", the JSON writer and the number format, and the clock.
add_library(lugre_toolkit STATIC
  opt.c
  opt_doc.c
  opt_model.c
  opt_solver.c
  json_writer.c
  numfmt.c)
target_include_directories(lugre_toolkit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_toolkit PUBLIC lugre_clock lugre_suggest lugre_sim m)
set_target_properties(lugre_toolkit PROPERTIES POSITION_INDEPENDENT_CODE ON)
