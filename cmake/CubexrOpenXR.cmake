# The OpenXR SDK from Debian (1.0.20), found once for the whole tree:
#   cubexr_openxr_headers  the headers only (the layer and the test runtime: loaded BY the loader,
#                          they must not link it)
#   cubexr_openxr_loader   the Khronos loader (applications: the probe, the tests)
# A CMake package where there is one (newer SDKs), else pkg-config (Debian's libopenxr-dev),
# whose target carries the loader's link flags too: the headers target takes its include folders.
find_package(OpenXR CONFIG QUIET)
add_library(cubexr_openxr_headers INTERFACE)
add_library(cubexr_openxr_loader INTERFACE)
if(TARGET OpenXR::openxr_loader)
  target_link_libraries(cubexr_openxr_headers INTERFACE OpenXR::headers)
  target_link_libraries(cubexr_openxr_loader INTERFACE OpenXR::openxr_loader)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OPENXR REQUIRED IMPORTED_TARGET openxr)
  target_include_directories(cubexr_openxr_headers INTERFACE ${OPENXR_INCLUDE_DIRS})
  target_link_libraries(cubexr_openxr_loader INTERFACE PkgConfig::OPENXR)
endif()
