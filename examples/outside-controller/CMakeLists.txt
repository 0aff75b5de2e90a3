# An outside program built against an installed lugred with its CMake package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/lugred/is/installed && cmake --build build
cmake_minimum_required(VERSION 3.22)
project(outside_controller LANGUAGES C)
find_package(lugre 0.1 REQUIRED)
add_executable(controller controller.c)
target_link_libraries(controller PRIVATE lugre::client m)
