cmake_minimum_required(VERSION 3.25)
project(cubexr VERSION 0.1.0 LANGUAGES C CXX)

option(CUBEXR_WERROR "Treat warnings as errors (CI)" OFF)
option(CUBEXR_BUILD_TESTS "Build the test suite" ON)
option(CUBEXR_BUILD_BENCH "Build the benchmarks" ON)
option(CUBEXR_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CubexrWarnings)
include(CubexrCompilerCache)
include(CubexrPrecompiledHeaders)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(jsoncpp REQUIRED)
include(CubexrOpenXR)

# Every include is spelled from the repository root: "core/protocol/...", "firmware/core/...".
set(CUBEXR_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(firmware)
add_subdirectory(core)
add_subdirectory(tools)
add_subdirectory(driver)

# The command line's subcommands all parse CLI11, OpenCV and Eigen (cmake/CubexrPrecompiledHeaders.cmake;
# the tests share one too). The core libraries are left out: their time goes into instantiating and
# optimising Eigen's templates, which a precompiled header does not save (cube_pose.cpp: 13.0 s ->
# 12.6 s of CPU with one, strapdown_test.cpp: 5.5 s -> 3.1 s).
cubexr_precompile(cubexr_tools EIGEN OPENCV CLI11 JSON)

if(CUBEXR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
# `cubexr demo` runs cubexr-probe through the loader, the headless test runtime and this build's
# layer: in a build tree with the tests, the command line brings them along.
if(TARGET cubexr_test_runtime)
  target_compile_definitions(cubexr_tools PRIVATE
    CUBEXR_DEMO_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
    CUBEXR_DEMO_LAYER_DATA_DIR="${CUBEXR_LAYER_IMPLICIT_DATA_DIR}"
    CUBEXR_DEMO_PROBE="$<TARGET_FILE:cubexr-probe>")
  add_dependencies(cubexr cubexr_test_runtime cubexr_layer cubexr-probe)
endif()
if(CUBEXR_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(CUBEXR_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
include(CubexrPackaging)
