add_subdirectory(sim_rig)
add_subdirectory(calibration)
add_subdirectory(studio)

# The `cubexr` command line. Each subcommand lives in its own cmd_<name>.cpp with a register_*
# function (tools/commands.hpp); main.cpp registers them. The subcommands are a library so that
# tests run them in-process.
add_library(cubexr_tools STATIC
  cmd_attitude.cpp
  calibrate_camera.cpp
  calibrate_force.cpp
  cmd_camsim.cpp
  cmd_fuse.cpp
  cmd_calibrate.cpp
  cmd_demo.cpp
  cmd_detect.cpp
  cmd_discover.cpp
  cmd_markers.cpp
  cmd_record.cpp
  cmd_register_camera.cpp
  cmd_render.cpp
  pose_file.cpp
  cmd_replay.cpp
  cmd_sim.cpp
  cmd_stream.cpp
  cmd_studio.cpp
  cmd_view.cpp
  cmd_puzzletime.cpp
  command_failure.cpp
  console.cpp
  interrupt.cpp
  stream_loop.cpp
  vision_inputs.cpp
  xr_app_paths.cpp
)
target_include_directories(cubexr_tools PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_tools PUBLIC cubexr_sim_rig cubexr_studio cubexr_puzzletime_app cubexr_calibration_runs cubexr_probe_process cubexr_plot cubexr_protocol cubexr_fw_host cubexr_imu cubexr_imu_plot
  cubexr_vision cubexr_sim_camera cubexr_fusion cubexr_force cubexr_tracker CLI11::CLI11
  spdlog::spdlog JsonCpp::JsonCpp)
target_compile_definitions(cubexr_tools PRIVATE CUBEXR_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")
cubexr_warnings(cubexr_tools)
# One compile per few subcommands: they share CLI11, OpenCV and Eigen instantiations (a third of
# the separate compiles' time, docs/benchmarks.md "CI").
set_target_properties(cubexr_tools PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)

add_executable(cubexr main.cpp)
target_link_libraries(cubexr PRIVATE cubexr_tools)
cubexr_warnings(cubexr)
add_subdirectory(probe)
add_subdirectory(puzzletime)
