# cubexr::sim — ground-truth motions, sensor error models, force profiles.
add_library(cubexr_sim STATIC
  rng.cpp
  so3.cpp
  motion.cpp
  parametric_motion.cpp
  named_motions.cpp
  scripted_motion.cpp
  eased_start_motion.cpp
  pausing_motion.cpp
  imu_error_model.cpp
  imu_simulator.cpp
  grip_profile.cpp
  fsr_model.cpp
  a0_adc.cpp
  simulated_cube.cpp
)
target_include_directories(cubexr_sim PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_sim PUBLIC Eigen3::Eigen)
cubexr_warnings(cubexr_sim)

# The synthetic camera: the textured cube rendered through a camera model, and a frame source
# of it. A separate library so that cubexr_sim stays free of OpenCV.
add_library(cubexr_sim_camera STATIC
  camera_pipeline.cpp hand_model.cpp cube_renderer.cpp synthetic_camera.cpp camera_profile.cpp)
target_include_directories(cubexr_sim_camera PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_sim_camera PUBLIC cubexr_vision cubexr_sim)
cubexr_warnings(cubexr_sim_camera)
