# Google Benchmark cases and measurement programs. Run them from a release build:
#   build/release/bench/bench_codec      codec throughput next to memcpy and CRC baselines
#   build/release/bench/bench_loopback   send -> decoded sample latency next to raw UDP
add_executable(bench_codec bench_codec.cpp)
target_link_libraries(bench_codec PRIVATE cubexr_protocol benchmark::benchmark)
cubexr_warnings(bench_codec)

add_executable(bench_loopback bench_loopback.cpp)
target_link_libraries(bench_loopback PRIVATE cubexr_fw_host cubexr_protocol)
cubexr_warnings(bench_loopback)

# --- attitude (issue 3) ---
#   build/release/bench/bench_attitude_accuracy [BROAD_DIR]  BROAD + simulated accuracy, markdown
#   build/release/bench/bench_attitude_cost                  ns per 6-/9-axis update per filter
add_executable(bench_attitude_accuracy bench_attitude_accuracy.cpp)
target_link_libraries(bench_attitude_accuracy PRIVATE cubexr_imu cubexr_sim)
target_compile_definitions(bench_attitude_accuracy PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
cubexr_warnings(bench_attitude_accuracy)

add_executable(bench_attitude_cost bench_attitude_cost.cpp)
target_link_libraries(bench_attitude_cost PRIVATE cubexr_imu benchmark::benchmark)
cubexr_warnings(bench_attitude_cost)

# --- vision (issue 4) ---
#   build/release/bench/bench_vision_accuracy [--poses N]  cube/marker pose errors, markdown
#   build/release/bench/bench_vision_speed                 ms per 720p frame vs cv::aruco
add_executable(bench_vision_accuracy bench_vision_accuracy.cpp)
target_link_libraries(bench_vision_accuracy PRIVATE cubexr_vision cubexr_sim_camera)
cubexr_warnings(bench_vision_accuracy)
add_executable(bench_vision_speed bench_vision_speed.cpp)
target_link_libraries(bench_vision_speed PRIVATE cubexr_vision cubexr_sim_camera benchmark::benchmark)
cubexr_warnings(bench_vision_speed)

# --- fusion (issue 5) ---
#   build/release/bench/bench_fusion_accuracy [BROAD_DIR] [--seeds N]  ESKF / seed / hold, markdown
#   build/release/bench/bench_fusion_cost                              ns per IMU sample per mode
add_executable(bench_fusion_accuracy bench_fusion_accuracy.cpp)
target_link_libraries(bench_fusion_accuracy PRIVATE cubexr_fusion cubexr_sim)
target_compile_definitions(bench_fusion_accuracy PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
cubexr_warnings(bench_fusion_accuracy)
add_executable(bench_fusion_cost bench_fusion_cost.cpp)
target_link_libraries(bench_fusion_cost PRIVATE cubexr_fusion cubexr_sim benchmark::benchmark)
cubexr_warnings(bench_fusion_cost)

# --- tracker (issue 5) ---
#   build/release/bench/bench_tracker [--seconds S] [--datagrams N]  latency and CPU, markdown (~50 s)
add_executable(bench_tracker bench_tracker.cpp)
target_link_libraries(bench_tracker PRIVATE cubexr_tracker cubexr_protocol)
# The simulated cubes of the CPU part run in a child process: this build's `cubexr sim`.
target_compile_definitions(bench_tracker PRIVATE CUBEXR_CLI="$<TARGET_FILE:cubexr>")
add_dependencies(bench_tracker cubexr)
cubexr_warnings(bench_tracker)

# --- OpenXR layer (issue 6) ---
#   build/release/bench/bench_layer [--frames N] [--rounds R]  the layer's added ns per frame, markdown
# The real loader over the headless test runtime, the layer from this build's tree, a simulated
# cube (SimRig) in the process for the active configuration.
if(TARGET cubexr_test_runtime AND TARGET cubexr_layer)
  add_executable(bench_layer bench_layer.cpp)
  target_link_libraries(bench_layer PRIVATE cubexr_sim_rig cubexr_openxr_loader JsonCpp::JsonCpp
    ${CMAKE_DL_LIBS})
  target_include_directories(bench_layer PRIVATE ${CUBEXR_ROOT})
  target_compile_definitions(bench_layer PRIVATE
    XR_USE_TIMESPEC
    CUBEXR_BENCH_SOURCE_DIR="${CUBEXR_ROOT}"
    CUBEXR_BENCH_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}"
    CUBEXR_BENCH_LAYER_DATA_DIR="${CUBEXR_LAYER_IMPLICIT_DATA_DIR}"
    CUBEXR_BENCH_LAYER_LIBRARY="$<TARGET_FILE:cubexr_layer>")
  # The loader loads both from the build tree at run time: build them with the bench.
  add_dependencies(bench_layer cubexr_layer cubexr_test_runtime)
  cubexr_warnings(bench_layer)
endif()
