cmake_minimum_required(VERSION 3.25)
project(scales VERSION 0.1.0 LANGUAGES CXX)

# Scales engine: Landreneau & Schaefer, "Scales and Scale-like Structures".
# Everything comes from Debian packages; nothing is downloaded at build time.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SCALES_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SCALES_BUILD_PERF "Build the Google Benchmark binaries" ON)

find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
# CONFIG: CGAL ships a FindOpenMesh module that would shadow OpenMesh's own config.
find_package(OpenMesh CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# `scales render`: Mesa's off-screen software OpenGL and libpng.
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)

add_subdirectory(engine)
if(SCALES_FUZZ)
  # The fuzz build: the engine library and tests/fuzz only.
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(stages)
add_subdirectory(graph)
include(cmake/Pictures.cmake)

if(SCALES_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SCALES_BUILD_PERF)
  add_subdirectory(perf)
endif()
