# driver — the OpenXR API layer XR_APILAYER_CUBEXR_instrumented_cube: one shared library the
# Khronos loader loads into the application, and its manifest.
#
#   cubexr_layer_core  everything but the exported entry (static, hidden symbols): the unit tests
#                      link it directly
#   cubexr_layer       libXR_APILAYER_CUBEXR_instrumented_cube.so, exporting only
#                      xrNegotiateLoaderApiLayerInterface
#
# Headers only from the OpenXR SDK: a layer must not link the loader (it is loaded by it).
include(GNUInstallDirs)


add_library(cubexr_layer_core STATIC
  binding_table.cpp
  cube_hooks.cpp
  cube_layer.cpp
  cube_profile.cpp
  dispatch.cpp
  extension_plan.cpp
  guard.cpp
  hooks_factory.cpp
  intercepts.cpp
  layer_activation.cpp
  layer_config.cpp
  layer_log.cpp
  time_converter.cpp
  tracker_host.cpp
)
target_include_directories(cubexr_layer_core PUBLIC ${CUBEXR_ROOT})
# The configuration (layer_config) reads the tracker's, the camera's and the cube model's
# parameters: the core libraries come in through it.
target_link_libraries(cubexr_layer_core PUBLIC cubexr_openxr_headers cubexr_tracker
                                               cubexr_vision JsonCpp::JsonCpp spdlog::spdlog
                                               Threads::Threads)
target_compile_definitions(cubexr_layer_core PUBLIC XR_USE_TIMESPEC)
set_target_properties(cubexr_layer_core PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  POSITION_INDEPENDENT_CODE ON)
cubexr_warnings(cubexr_layer_core)

set(CUBEXR_LAYER_NAME XR_APILAYER_CUBEXR_instrumented_cube)
add_library(cubexr_layer SHARED layer_entry.cpp)
target_link_libraries(cubexr_layer PRIVATE cubexr_layer_core)
set_target_properties(cubexr_layer PROPERTIES
  OUTPUT_NAME ${CUBEXR_LAYER_NAME}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/layer_exports.map)
# The version script hides what static libraries built without -fvisibility=hidden would
# otherwise export (the tracker, later): only the negotiation entry is public.
target_link_options(cubexr_layer PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/layer_exports.map -Wl,--no-undefined)
cubexr_warnings(cubexr_layer)

# ---- manifests -------------------------------------------------------------------------------
# One template (manifest/), filled with the absolute library path: in the build tree for the
# tests, with the install path at install.
set(CUBEXR_LAYER_IMPLEMENTATION_VERSION 1)
set(CUBEXR_LAYER_MANIFEST_TEMPLATE ${CUBEXR_ROOT}/manifest/${CUBEXR_LAYER_NAME}.json.in)

# Build tree: the same file twice, where the loader looks for an explicit layer
# (XR_API_LAYER_PATH=<explicit dir>, XR_ENABLE_API_LAYERS=<name>) and for an implicit one
# (XDG_DATA_HOME=<data dir>: <data dir>/openxr/1/api_layers/implicit.d, with CUBEXR_LAYER_ENABLE).
set(CUBEXR_LAYER_LIBRARY_PATH "$<TARGET_FILE:cubexr_layer>")
configure_file(${CUBEXR_LAYER_MANIFEST_TEMPLATE}
  ${CMAKE_CURRENT_BINARY_DIR}/${CUBEXR_LAYER_NAME}.build.json.gen @ONLY)
set(CUBEXR_LAYER_EXPLICIT_MANIFEST_DIR ${CMAKE_CURRENT_BINARY_DIR}/manifest/explicit.d
  CACHE INTERNAL "build-tree folder holding the layer's manifest (XR_API_LAYER_PATH)")
set(CUBEXR_LAYER_IMPLICIT_DATA_DIR ${CMAKE_CURRENT_BINARY_DIR}/manifest/data
  CACHE INTERNAL "build-tree XDG data folder holding openxr/1/api_layers/implicit.d")
file(GENERATE OUTPUT ${CUBEXR_LAYER_EXPLICIT_MANIFEST_DIR}/${CUBEXR_LAYER_NAME}.json
  INPUT ${CMAKE_CURRENT_BINARY_DIR}/${CUBEXR_LAYER_NAME}.build.json.gen)
file(GENERATE
  OUTPUT ${CUBEXR_LAYER_IMPLICIT_DATA_DIR}/openxr/1/api_layers/implicit.d/${CUBEXR_LAYER_NAME}.json
  INPUT ${CMAKE_CURRENT_BINARY_DIR}/${CUBEXR_LAYER_NAME}.build.json.gen)

# Install tree: the library under <libdir>/cubexr, the manifest where the loader looks for
# implicit layers of distribution-style installs (<datadir>/openxr/1/api_layers/implicit.d).
# The manifest is written at install time, so that `cmake --install --prefix P` (and a package's
# prefix) gets the library path it really installs to; DESTDIR stays out of that path.
set(CUBEXR_LAYER_INSTALL_LIBDIR ${CMAKE_INSTALL_LIBDIR}/cubexr)
set(CUBEXR_LAYER_INSTALL_MANIFEST_DIR ${CMAKE_INSTALL_DATADIR}/openxr/1/api_layers/implicit.d)
set(CUBEXR_LAYER_FILE_NAME
  ${CMAKE_SHARED_LIBRARY_PREFIX}${CUBEXR_LAYER_NAME}${CMAKE_SHARED_LIBRARY_SUFFIX})
install(TARGETS cubexr_layer LIBRARY DESTINATION ${CUBEXR_LAYER_INSTALL_LIBDIR})
install(CODE "
  set(CUBEXR_LAYER_LIBRARY_PATH \"\${CMAKE_INSTALL_PREFIX}/${CUBEXR_LAYER_INSTALL_LIBDIR}/${CUBEXR_LAYER_FILE_NAME}\")
  set(CUBEXR_LAYER_IMPLEMENTATION_VERSION ${CUBEXR_LAYER_IMPLEMENTATION_VERSION})
  set(manifest \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CUBEXR_LAYER_INSTALL_MANIFEST_DIR}/${CUBEXR_LAYER_NAME}.json\")
  message(STATUS \"Installing: \${manifest}\")
  configure_file(\"${CUBEXR_LAYER_MANIFEST_TEMPLATE}\" \"\${manifest}\" @ONLY)
")
