# cubexr::fusion — visuo-inertial fusion: the seed's reference mode and the ESKF, offline runs,
# camera CSV streams, accuracy metrics.
add_library(cubexr_fusion STATIC
  pose_fusion.cpp
  eskf.cpp
  eskf_fusion.cpp
  seed_fusion.cpp
  accel_bias_buffer.cpp
  camera_csv.cpp
  offline_fusion.cpp
  fusion_metrics.cpp
  camera_stream_sim.cpp
  world_alignment.cpp
)
target_include_directories(cubexr_fusion PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_fusion PUBLIC cubexr_imu Eigen3::Eigen)
cubexr_warnings(cubexr_fusion)
