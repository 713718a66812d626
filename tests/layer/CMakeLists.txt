# tests/layer — the OpenXR API layer (driver/).
#
#   cubexr_layer_unit_test    the lock-free handle map, the binding table, the extension plan,
#                             CubeLayer over a fake next layer (no loader), the configuration
#                             look-up and the log, the tracker host (an absent camera, the
#                             absence reports)
#   cubexr_layer_entry_test   the built library through its C ABI, as the loader sees it, with a
#                             fake chain below (negotiation, the time extension, fallbacks)
#   cubexr_layer_loader_test  the real Khronos loader (libopenxr_loader) + the headless test
#                             runtime (tests/runtime) + the layer, explicit and implicit, and a
#                             spy layer below it (XR_APILAYER_CUBEXR_test_spy) that reports what
#                             reaches the runtime
cubexr_add_test(cubexr_layer_unit_test THREADS
  SOURCES handle_map_test.cpp binding_table_test.cpp extension_plan_test.cpp cube_layer_test.cpp
          fake_next_layer.cpp cube_hooks_test.cpp cube_profile_test.cpp
          layer_activation_test.cpp layer_config_test.cpp layer_config_messages_test.cpp
          tracker_host_test.cpp
  LIBS cubexr_layer_core LABELS unit)
# layer_config_test: the documented default configuration (manifest/config-default.json) and the
# default camera intrinsics and cube model it is checked against.
target_compile_definitions(cubexr_layer_unit_test PRIVATE
  CUBEXR_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")

cubexr_add_test(cubexr_layer_entry_test THREADS
  SOURCES layer_entry_test.cpp
  LIBS cubexr_layer_core ${CMAKE_DL_LIBS} LABELS unit)
target_compile_definitions(cubexr_layer_entry_test PRIVATE
  CUBEXR_LAYER_LIBRARY="$<TARGET_FILE:cubexr_layer>")
add_dependencies(cubexr_layer_entry_test cubexr_layer)

# The spy layer and its explicit manifest (a folder of its own, for XR_API_LAYER_PATH).
add_library(cubexr_test_spy_layer SHARED spy_layer.cpp)
# Headers only (the loader interface and OpenXR's): a layer links neither the loader nor ours.
target_include_directories(cubexr_test_spy_layer PRIVATE
  $<TARGET_PROPERTY:cubexr_layer_core,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_options(cubexr_test_spy_layer PRIVATE -Wl,--no-undefined)
set_target_properties(cubexr_test_spy_layer PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
cubexr_warnings(cubexr_test_spy_layer)
set(CUBEXR_SPY_LAYER_DIR ${CMAKE_CURRENT_BINARY_DIR}/spy_layer)
file(GENERATE OUTPUT ${CUBEXR_SPY_LAYER_DIR}/XR_APILAYER_CUBEXR_test_spy.json
  INPUT ${CMAKE_CURRENT_SOURCE_DIR}/spy_layer.json.in)

# Empty folders for the loader's other search paths, so that nothing installed on the machine
# (or by the installer tests in the user's home) sits in the chain.
set(CUBEXR_LAYER_TEST_EMPTY_DIR ${CMAKE_CURRENT_BINARY_DIR}/empty)
file(MAKE_DIRECTORY ${CUBEXR_LAYER_TEST_EMPTY_DIR})

if(NOT CUBEXR_TEST_RUNTIME_MANIFEST)
  # tests/runtime sets it; without it there is no runtime to run the loader tests over.
  message(WARNING "tests/layer: no test runtime (CUBEXR_TEST_RUNTIME_MANIFEST): "
                  "cubexr_layer_loader_test is not built")
  return()
endif()


cubexr_add_test(cubexr_layer_loader_test SERIAL THREADS
  SOURCES layer_loader_test.cpp
  LIBS cubexr_layer_core cubexr_openxr_loader ${CMAKE_DL_LIBS} Threads::Threads
  LABELS integration)
target_compile_definitions(cubexr_layer_loader_test PRIVATE
  CUBEXR_LAYER_LIBRARY="$<TARGET_FILE:cubexr_layer>"
  CUBEXR_LAYER_EXPLICIT_DIR="${CUBEXR_LAYER_EXPLICIT_MANIFEST_DIR}"
  CUBEXR_LAYER_IMPLICIT_DATA_DIR="${CUBEXR_LAYER_IMPLICIT_DATA_DIR}"
  CUBEXR_SPY_LAYER_DIR="${CUBEXR_SPY_LAYER_DIR}"
  CUBEXR_SPY_LAYER_LIBRARY="$<TARGET_FILE:cubexr_test_spy_layer>"
  CUBEXR_TEST_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
  CUBEXR_LAYER_TEST_EMPTY_DIR="${CUBEXR_LAYER_TEST_EMPTY_DIR}"
  CUBEXR_CORE_VALIDATION_LAYER_DIR="/usr/share/openxr/1/api_layers/explicit.d")
add_dependencies(cubexr_layer_loader_test cubexr_layer cubexr_test_spy_layer cubexr_test_runtime)
