# The numerical core: links only libm and SUNDIALS.
add_library(lugre_sim STATIC
  error.c
  params.c
  solver_opts.c
  friction.c
  plant.c
  integrator.c
  simulator.c
  analysis.c
  plant_sens.c   # d/dp of the plant, for fitting
  sensitivity.c) # the plant with CVODES forward sensitivities
target_include_directories(lugre_sim
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lugre_sim PUBLIC
  SUNDIALS::cvodes SUNDIALS::arkode SUNDIALS::nvecserial
  SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense m)
set_target_properties(lugre_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)


