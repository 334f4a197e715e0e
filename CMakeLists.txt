cmake_minimum_required(VERSION 3.22)
project(binpick VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BINPICK_WERROR "Treat warnings as errors" OFF)
option(BINPICK_BUILD_TESTS "Build the unit tests" ON)
option(BINPICK_BUILD_BENCH "Build the benchmarks" OFF)
option(BINPICK_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(BINPICK_WITH_OPENCV_CONTRIB "Build the ppf_match_3d peer comparison" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Bullet REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Warnings are set per target through this interface library, never globally.
add_library(binpick_warnings INTERFACE)
target_compile_options(binpick_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter
  $<$<BOOL:${BINPICK_WERROR}>:-Werror>)
add_library(binpick::warnings ALIAS binpick_warnings)

# binpick_version.hpp carries the version to the CLI and the model file.
configure_file(src/core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/binpick/version.hpp @ONLY)

add_subdirectory(src/core)
add_subdirectory(src/io)
add_subdirectory(src/sim)
add_subdirectory(src/model)
add_subdirectory(src/detect)
add_subdirectory(src/pick)
add_subdirectory(src/eval)
add_subdirectory(src/cli)

if(BINPICK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(BINPICK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(BINPICK_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
