# lugre_fit: identification of the model's parameters from measured traces (lugre fit, the
# benchmark, later the daemon). MINPACK's Levenberg-Marquardt from Debian's libcminpack-dev
# (BSD-3); the exact Jacobian from the core's CVODES sensitivities (sim/sensitivity.h).
pkg_check_modules(CMINPACK REQUIRED IMPORTED_TARGET GLOBAL cminpack) # GLOBAL: liblugre-server too
add_library(lugre_fit STATIC
  fit_trace.c     # trace and Stribeck-curve CSV
  fit_noise.c     # noise of a column from the data
  fit_model.c     # the model at the sample times: residuals, Jacobian
  fit_run.c       # the dynamic fit: growing horizon, starts, lmder
  fit_stats.c     # standard errors, correlation, identifiability
  fit_stribeck.c) # the static fit
target_include_directories(lugre_fit
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PROJECT_SOURCE_DIR}/sim)
target_link_libraries(lugre_fit PUBLIC lugre_sim PkgConfig::CMINPACK m
                      PRIVATE lugre_clock)
set_target_properties(lugre_fit PROPERTIES POSITION_INDEPENDENT_CODE ON) # in liblugre-server
