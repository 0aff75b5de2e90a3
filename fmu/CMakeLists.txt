# The plant as an FMU: lugre-capsule.fmu (FMI 3.0 Co-Simulation) and lugre-capsule-fmi2.fmu
# (FMI 2.0 Co-Simulation), from the core (sim/). See docs/fmi.md.
#
# Each binary is self-contained: the core's static library and SUNDIALS's static archives in
# one shared object that needs only libc and libm and exports only the FMI functions, so that
# it loads beside an importer's own SUNDIALS.

# The SUNDIALS components follow lugre_sim's: every SUNDIALS::NAME it links becomes
# SUNDIALS::NAME_static here (Debian's libsundials-dev ships the static archives, built PIC).
get_target_property(s_sim_libs lugre_sim INTERFACE_LINK_LIBRARIES)
set(LUGRE_FMU_STATIC_LIBS "")
foreach(lib IN LISTS s_sim_libs)
  if(lib MATCHES "^SUNDIALS::(.+)$")
    if(NOT TARGET SUNDIALS::${CMAKE_MATCH_1}_static)
      message(FATAL_ERROR "fmu: lugre_sim links ${lib} but SUNDIALS::${CMAKE_MATCH_1}_static "
                          "does not exist (the FMU links SUNDIALS statically)")
    endif()
    # the archive itself: Debian's SUNDIALS::*_static targets link some shared ones again
    # (sunlinsoldense_static brings sunmatrixdense_shared)
    list(APPEND LUGRE_FMU_STATIC_LIBS $<TARGET_FILE:SUNDIALS::${CMAKE_MATCH_1}_static>)
  endif()
endforeach()
message(STATUS "fmu: SUNDIALS linked statically: ${s_sim_libs} as their _static archives")

set(s_ver LUGRE_FMU_VERSION="${PROJECT_VERSION}")

# The generator of modelDescription.xml (a build tool; not installed).
add_executable(lugre_fmu_md gen_md.c vars.c)
target_link_libraries(lugre_fmu_md PRIVATE lugre_sim)
target_compile_definitions(lugre_fmu_md PRIVATE ${s_ver})

# lugre_fmu_binary(TARGET STAGE PLATFORM API_SOURCE): the shared object of one FMU, written
# where the FMU's ZIP takes it from: STAGE/binaries/PLATFORM/lugre_capsule.so.
function(lugre_fmu_binary target stage platform api)
  add_library(${target} MODULE ${api} instance.c states.c vars.c)
  set_target_properties(${target} PROPERTIES
    PREFIX "" OUTPUT_NAME lugre_capsule
    LIBRARY_OUTPUT_DIRECTORY ${stage}/binaries/${platform}
    C_VISIBILITY_PRESET hidden POSITION_INDEPENDENT_CODE ON)
  target_compile_definitions(${target} PRIVATE ${s_ver})
  target_include_directories(${target} PRIVATE
    $<TARGET_PROPERTY:lugre_sim,INTERFACE_INCLUDE_DIRECTORIES>)
  # the core's archive itself, not the target: its interface would bring shared SUNDIALS
  # a group: archives that need each other resolve in any order, never from a shared library
  target_link_libraries(${target} PRIVATE
    -Wl,--start-group $<TARGET_FILE:lugre_sim> ${LUGRE_FMU_STATIC_LIBS} -Wl,--end-group m)
  add_dependencies(${target} lugre_sim)
  target_link_options(${target} PRIVATE -Wl,--exclude-libs,ALL)
  if(NOT LUGRE_SANITIZE) # a sanitized build resolves the runtime's symbols from the importer
    target_link_options(${target} PRIVATE -Wl,--no-undefined)
  endif()
endfunction()

set(s_stage3 ${CMAKE_CURRENT_BINARY_DIR}/fmi3)
set(s_stage2 ${CMAKE_CURRENT_BINARY_DIR}/fmi2)
lugre_fmu_binary(lugre_fmu3 ${s_stage3} x86_64-linux fmi3.c)
lugre_fmu_binary(lugre_fmu2 ${s_stage2} linux64 fmi2.c)

# The ZIPs, with CMake's own archiver (libarchive: deflate, '/' separators, entries named
# relative to the stage, no links).
set(LUGRE_FMU3 ${CMAKE_CURRENT_BINARY_DIR}/lugre-capsule.fmu CACHE INTERNAL "FMI 3 FMU")
set(LUGRE_FMU2 ${CMAKE_CURRENT_BINARY_DIR}/lugre-capsule-fmi2.fmu CACHE INTERNAL "FMI 2 FMU")
foreach(v 3 2)
  set(stage ${s_stage${v}})
  add_custom_command(
    OUTPUT ${LUGRE_FMU${v}}
    COMMAND lugre_fmu_md --fmi ${v} ${stage}/modelDescription.xml
    COMMAND ${CMAKE_COMMAND} -E rm -f ${LUGRE_FMU${v}}
    COMMAND ${CMAKE_COMMAND} -E chdir ${stage}
            ${CMAKE_COMMAND} -E tar cf ${LUGRE_FMU${v}} --format=zip modelDescription.xml binaries
    DEPENDS lugre_fmu${v} lugre_fmu_md
    COMMENT "FMU ${LUGRE_FMU${v}}"
    VERBATIM)
endforeach()
add_custom_target(lugre_fmus ALL DEPENDS ${LUGRE_FMU3} ${LUGRE_FMU2})

install(FILES ${LUGRE_FMU3} ${LUGRE_FMU2} DESTINATION ${CMAKE_INSTALL_DATADIR}/lugre/fmu
        COMPONENT fmu)
