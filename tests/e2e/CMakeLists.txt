# tests/e2e — the OpenXR driver end to end (issue 6, item 7): the real Khronos loader, the headless
# test runtime (tests/runtime), the cubexr layer installed by installer/install.sh --user into a
# temporary home, a simulated cube over real UDP and its rendered network camera (MJPEG over
# HTTP), both hosted in the test process so that the ground truth is known, and cubexr-probe as
# the application (a child process; its JSON lines are what is checked).
#
#   cubexr_e2e_test  pose vs truth after `cubexr register-camera`, squeeze vs the grip profile,
#                    the profile-changed event, cube stopped -> inactive -> re-bound, core
#                    validation clean, CUBEXR_LAYER_DISABLE=1 -> the runtime alone
#                    (SERIAL: real-time behaviour; each case well under 60 s);
#                    `cubexr demo` (the real binary): its summary, CSV and plot;
#                    without a camera: the IMU's orientation at the configured place;
#                    faults (issue 19): the camera and the cube restarted during one run,
#                    another cube at the configured cube's address, an absent cube reported
if(NOT CUBEXR_TEST_RUNTIME_MANIFEST)
  message(WARNING "tests/e2e: no test runtime (CUBEXR_TEST_RUNTIME_MANIFEST): "
                  "cubexr_e2e_test is not built")
  return()
endif()
if(NOT TARGET cubexr OR NOT TARGET cubexr-probe)
  message(WARNING "tests/e2e: needs the cubexr and cubexr-probe executables: "
                  "cubexr_e2e_test is not built")
  return()
endif()

cubexr_add_test(cubexr_e2e_test SERIAL THREADS
  SOURCES driver_e2e_test.cpp e2e_fixture.cpp demo_test.cpp imu_only_e2e_test.cpp
          faults_e2e_test.cpp
  LIBS cubexr_sim_rig cubexr_probe_process JsonCpp::JsonCpp
  LABELS integration)
target_include_directories(cubexr_e2e_test PRIVATE ${CUBEXR_ROOT})
target_compile_definitions(cubexr_e2e_test PRIVATE
  CUBEXR_E2E_SOURCE_DIR="${CUBEXR_ROOT}"
  CUBEXR_E2E_BUILD_DIR="${CMAKE_BINARY_DIR}"
  CUBEXR_E2E_INSTALL_SCRIPT="${CUBEXR_ROOT}/installer/install.sh"
  CUBEXR_E2E_CLI="$<TARGET_FILE:cubexr>"
  CUBEXR_E2E_PROBE="$<TARGET_FILE:cubexr-probe>"
  CUBEXR_E2E_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
  CUBEXR_E2E_CORE_VALIDATION_DIR="/usr/share/openxr/1/api_layers/explicit.d")
# install.sh copies the layer from this build; the probe and the command line run as children.
add_dependencies(cubexr_e2e_test cubexr_layer cubexr_test_runtime cubexr-probe cubexr)
