# The numerical core: links only libm and SUNDIALS.
add_library(lugre_sim STATIC
  error.c
  params.c
  solver_opts.c
  friction.c
  plant.c
  integrator.c
  simulator.c
  analysis.c)
target_include_directories(lugre_sim
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_sim PUBLIC
  SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial
  SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
set_target_properties(lugre_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)


