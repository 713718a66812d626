# cubexr-probe: a headless OpenXR application over the real Khronos loader that prints what an
# application sees (pose, flags, velocity, squeeze, select, profile) as JSON lines.
#   cubexr_probe          options, the JSON line writer and the OpenXR session driver (tests use it)
#   cubexr-probe          the executable
#   cubexr_probe_process  the probe as a child process, its lines parsed, and the layer's
#                         configuration and environment for its run (cubexr demo, puzzletime, tests)
include(GNUInstallDirs)

add_library(cubexr_probe STATIC
  probe_options.cpp
  json_line_writer.cpp
  xr_error.cpp
  probe_session.cpp
  # SIGINT/SIGTERM end the probe cleanly (xrRequestExitSession), like the other long-running tools.
  ${CUBEXR_ROOT}/tools/interrupt.cpp)
target_include_directories(cubexr_probe PUBLIC ${CUBEXR_ROOT})
target_compile_definitions(cubexr_probe PUBLIC XR_USE_TIMESPEC)
target_link_libraries(cubexr_probe PUBLIC cubexr_openxr_loader CLI11::CLI11 spdlog::spdlog
  JsonCpp::JsonCpp)
cubexr_warnings(cubexr_probe)

add_executable(cubexr-probe main.cpp)
target_link_libraries(cubexr-probe PRIVATE cubexr_probe)
cubexr_warnings(cubexr-probe)

add_library(cubexr_probe_process STATIC probe_process.cpp layer_run.cpp)
target_include_directories(cubexr_probe_process PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_probe_process PUBLIC JsonCpp::JsonCpp Eigen3::Eigen)
cubexr_warnings(cubexr_probe_process)

install(TARGETS cubexr-probe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
