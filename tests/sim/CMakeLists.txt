# tests/sim — the simulator: motions, IMU physics and errors, grip and FSR models, the cube.
cubexr_add_test(cubexr_sim_test
  SOURCES
    motion_test.cpp
    scripted_motion_test.cpp
    imu_error_model_test.cpp
    imu_simulator_test.cpp
    fsr_model_test.cpp
    grip_profile_test.cpp
    simulated_cube_test.cpp
  LIBS cubexr_sim
  LABELS unit)

# The pausing wrapper on its own (it also plugs into SimulatedCube: `cubexr sim --pause-every`).
cubexr_add_test(cubexr_pausing_motion_test
  SOURCES pausing_motion_test.cpp
  LIBS cubexr_sim
  LABELS unit)

# `cubexr sim`'s argument checks (in-process; nothing starts when they fail).
cubexr_add_test(cubexr_sim_cli_test
  SOURCES sim_cli_test.cpp
  LIBS cubexr_tools
  LABELS unit)

# The simulated camera (core/sim, cubexr_sim_camera): the webcam image pipeline, the gripping hand,
# the rolling shutter, interleaved motion sampling and the named camera profiles.
cubexr_add_test(cubexr_sim_camera_test
  SOURCES
    camera_pipeline_test.cpp
    hand_model_test.cpp
    rolling_shutter_test.cpp
    motion_sampling_test.cpp
    camera_profile_test.cpp
  LIBS cubexr_sim_camera
  LABELS unit)
