cmake_minimum_required(VERSION 3.22)
project(lugred VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(LUGRE_WERROR "Treat warnings as errors" ON)
option(LUGRE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LUGRE_BUILD_TESTS "Build the cmocka tests" ON)
option(LUGRE_BUILD_BENCH "Build the benchmarks" ON)
option(LUGRE_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz.sh)" OFF)
option(LUGRE_BUILD_FMU "Build the plant as FMUs (FMI 3.0 and 2.0 Co-Simulation, fmu/)" ON)

add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes)
if(LUGRE_WERROR)
  add_compile_options(-Werror)
endif()
# POSIX interfaces (strtok_r, clock_gettime, ...) on top of strict C11.
add_compile_definitions(_POSIX_C_SOURCE=200809L)
if(LUGRE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(SUNDIALS 6.0 REQUIRED COMPONENTS cvodes arkode nvecserial sunmatrixdense sunlinsoldense)
find_package(PkgConfig REQUIRED)

pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
# the same compile commands from every configure, the first included (cmake/pkg_isystem.cmake)
include(cmake/pkg_isystem.cmake)
lugri_pkg_isystem_to_includes(PkgConfig::ZMQ)
pkg_check_modules(PROTOBUFC REQUIRED IMPORTED_TARGET libprotobuf-c)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

# Before the subdirectories, so that tests added in any of them reach CTest.
if(LUGRE_BUILD_TESTS)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
  enable_testing()
endif()

add_subdirectory(sim)
# the programs' toolkit, the daemon's too: options, JSON, clocks (common/README.md)
add_subdirectory(common)
add_subdirectory(fit) # lugre fit's engine (parameter identification)
add_subdirectory(proto)
add_subdirectory(cert) # CURVE certificate files, shared by the server and the clients
add_subdirectory(examples)
# The service parts join the build as they land.
foreach(part server client)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# the plant as FMI 3.0 / 2.0 FMUs (GNUInstallDirs for its install destination)
if(LUGRE_BUILD_FMU)
  include(GNUInstallDirs)
  add_subdirectory(fmu)
endif()

# man pages and bash completions from the programs' option tables (cmake/docs.cmake)
include(cmake/docs.cmake)

if(LUGRE_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(LUGRE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(LUGRE_FUZZ)
  add_subdirectory(fuzz)
endif()

# What `cmake --install` lays out (the Debian packages are made from it: packaging/debian/).
include(cmake/LugreExport.cmake)
