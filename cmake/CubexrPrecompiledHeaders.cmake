# Precompiled headers for the targets whose translation units spend most of their time parsing the
# same large headers (Eigen, OpenCV, CLI11, GoogleTest): each file then loads them from one .gch.
#
#   cubexr_precompile(<target> [EIGEN] [OPENCV] [CLI11] [JSON])   a target's own precompiled header
#   cubexr_precompile_tests()                                    the one every test executable reuses
#
# Only headers that no target changes with its own macros go in: spdlog and fmt are left out because
# their CMake targets add SPDLOG_* definitions that only some targets carry (a mismatch would make GCC
# refuse the header, -Winvalid-pch, an error under CUBEXR_WERROR). ccache caches both the headers and
# the files that use them (CCACHE_SLOPPINESS in CubexrCompilerCache.cmake). CUBEXR_PCH=OFF turns
# them off, e.g. to check that every file includes what it uses.
option(CUBEXR_PCH "Precompiled headers for the Eigen-, OpenCV-, CLI11- and GoogleTest-heavy targets" ON)

set(CUBEXR_PCH_STANDARD
  <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstdlib> <cstring> <filesystem>
  <fstream> <functional> <limits> <map> <memory> <mutex> <numbers> <optional> <random> <sstream>
  <stdexcept> <string> <string_view> <thread> <utility> <vector>)
set(CUBEXR_PCH_EIGEN <Eigen/Core> <Eigen/Geometry>)
set(CUBEXR_PCH_OPENCV <opencv2/core.hpp> <opencv2/imgproc.hpp>)
set(CUBEXR_PCH_CLI11 <CLI/CLI.hpp>)
set(CUBEXR_PCH_JSON <json/json.h>)

function(cubexr_precompile target)
  if(NOT CUBEXR_PCH)
    return()
  endif()
  cmake_parse_arguments(P "EIGEN;OPENCV;CLI11;JSON" "" "" ${ARGN})
  set(headers ${CUBEXR_PCH_STANDARD})
  foreach(part EIGEN OPENCV CLI11 JSON)
    if(P_${part})
      list(APPEND headers ${CUBEXR_PCH_${part}})
    endif()
  endforeach()
  target_precompile_headers(${target} PRIVATE ${headers})
endfunction()

# The test executables share one precompiled header (the standard library, GoogleTest, GoogleMock,
# Eigen), built once by cubexr_test_pch. Reusing it needs the same compile flags, which every test
# has (cubexr_add_test), and the same kind of target (an executable: -fPIE).
function(cubexr_precompile_tests)
  if(NOT CUBEXR_PCH)
    return()
  endif()
  set(source ${CMAKE_CURRENT_BINARY_DIR}/cubexr_test_pch.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "int main() { return 0; }\n")
  add_executable(cubexr_test_pch ${source})
  target_link_libraries(cubexr_test_pch PRIVATE Eigen3::Eigen GTest::gtest GTest::gmock)
  cubexr_warnings(cubexr_test_pch)
  target_precompile_headers(cubexr_test_pch PRIVATE
    ${CUBEXR_PCH_STANDARD} ${CUBEXR_PCH_EIGEN} <gtest/gtest.h> <gmock/gmock.h>)
endfunction()

# cubexr_reuse_test_pch(<target>): a test executable uses the tests' precompiled header.
function(cubexr_reuse_test_pch target)
  if(TARGET cubexr_test_pch)
    target_link_libraries(${target} PRIVATE Eigen3::Eigen)
    target_precompile_headers(${target} REUSE_FROM cubexr_test_pch)
  endif()
endfunction()
