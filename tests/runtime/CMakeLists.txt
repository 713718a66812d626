# The headless test runtime: a shared library the real Khronos loader loads through XR_RUNTIME_JSON,
# plus the manifest that points at it. See README.md for its behaviour and the control variables.

add_library(cubexr_test_runtime SHARED
  runtime_entry.cpp
  handles.cpp
  params.cpp
  host_clock.cpp
  paths.cpp
  interaction_profiles.cpp
  instance.cpp
  actions.cpp
  spaces.cpp
  session.cpp
  frame_loop.cpp
  simulated_controller.cpp)
target_include_directories(cubexr_test_runtime PRIVATE ${CUBEXR_ROOT})
# Headers only: the runtime is loaded by the loader and must not link it.
target_link_libraries(cubexr_test_runtime PRIVATE cubexr_openxr_headers Eigen3::Eigen Threads::Threads)
target_compile_definitions(cubexr_test_runtime PRIVATE XR_USE_TIMESPEC)
# Only xrNegotiateLoaderRuntimeInterface is exported; everything else is reached through the
# xrGetInstanceProcAddr it hands to the loader.
set_target_properties(cubexr_test_runtime PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(cubexr_test_runtime PRIVATE -fvisibility=hidden)
target_link_options(cubexr_test_runtime PRIVATE -Wl,--no-undefined
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
set_property(TARGET cubexr_test_runtime APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
cubexr_warnings(cubexr_test_runtime)

set(CUBEXR_TEST_RUNTIME_MANIFEST ${CMAKE_BINARY_DIR}/tests/runtime/cubexr_test_runtime.json)
file(GENERATE OUTPUT ${CUBEXR_TEST_RUNTIME_MANIFEST}
  INPUT ${CMAKE_CURRENT_SOURCE_DIR}/cubexr_test_runtime.json.in)
# Other parts (probe, end-to-end tests, cubexr demo, bench_layer) reach the runtime through this.
set(CUBEXR_TEST_RUNTIME_MANIFEST ${CUBEXR_TEST_RUNTIME_MANIFEST}
  CACHE INTERNAL "build-tree manifest of the headless test runtime (XR_RUNTIME_JSON)")

# An empty folder for XR_API_LAYER_PATH / XDG_* so that no installed layer sits between the
# tests and the runtime.
set(CUBEXR_TEST_RUNTIME_EMPTY_DIR ${CMAKE_CURRENT_BINARY_DIR}/empty_layer_dir)
file(MAKE_DIRECTORY ${CUBEXR_TEST_RUNTIME_EMPTY_DIR})

cubexr_add_test(test_runtime THREADS SOURCES runtime_test.cpp
  LIBS cubexr_openxr_loader ${CMAKE_DL_LIBS})
target_include_directories(test_runtime PRIVATE ${CUBEXR_ROOT})
target_compile_definitions(test_runtime PRIVATE
  XR_USE_TIMESPEC
  CUBEXR_TEST_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
  CUBEXR_TEST_RUNTIME_LIBRARY="$<TARGET_FILE:cubexr_test_runtime>"
  CUBEXR_TEST_RUNTIME_EMPTY_DIR="${CUBEXR_TEST_RUNTIME_EMPTY_DIR}"
  CUBEXR_CORE_VALIDATION_LAYER_DIR="/usr/share/openxr/1/api_layers/explicit.d")
add_dependencies(test_runtime cubexr_test_runtime)
