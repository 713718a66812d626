# tests/probe — cubexr-probe (tools/probe).
#
#   cubexr_probe_unit_test  the command line and the JSON line form, in-process
#   cubexr_probe_test       the built cubexr-probe as a child process over the real Khronos loader
#                           and the headless test runtime (tests/runtime), also under Debian's
#                           XR_APILAYER_LUNARG_core_validation
cubexr_add_test(cubexr_probe_unit_test
  SOURCES probe_options_test.cpp json_line_writer_test.cpp
  LIBS cubexr_probe LABELS unit)

if(NOT CUBEXR_TEST_RUNTIME_MANIFEST)
  message(WARNING "tests/probe: no test runtime (CUBEXR_TEST_RUNTIME_MANIFEST): "
                  "cubexr_probe_test is not built")
  return()
endif()

# An empty folder for XR_API_LAYER_PATH and the XDG_* folders, so that nothing installed on the
# machine or in the user's home sits between the probe and the runtime.
set(CUBEXR_PROBE_TEST_EMPTY_DIR ${CMAKE_CURRENT_BINARY_DIR}/empty)
file(MAKE_DIRECTORY ${CUBEXR_PROBE_TEST_EMPTY_DIR})

# SERIAL: the probe's output rate and the runtime's frame pacing are real time.
cubexr_add_test(cubexr_probe_test SERIAL THREADS
  SOURCES probe_cli_test.cpp
  LIBS JsonCpp::JsonCpp LABELS integration)
target_include_directories(cubexr_probe_test PRIVATE ${CUBEXR_ROOT})
target_compile_definitions(cubexr_probe_test PRIVATE
  CUBEXR_PROBE_EXECUTABLE="$<TARGET_FILE:cubexr-probe>"
  CUBEXR_TEST_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
  CUBEXR_PROBE_TEST_EMPTY_DIR="${CUBEXR_PROBE_TEST_EMPTY_DIR}"
  CUBEXR_CORE_VALIDATION_LAYER_DIR="/usr/share/openxr/1/api_layers/explicit.d")
add_dependencies(cubexr_probe_test cubexr-probe cubexr_test_runtime)
