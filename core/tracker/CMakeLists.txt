# cubexr::tracker — the live tracker: device and camera threads, world alignment, fusion, and
# the lock-free pose snapshot the OpenXR layer reads.
add_library(cubexr_tracker STATIC
  pose_snapshot.cpp
  motion_extrapolation.cpp
  sample_source.cpp
  camera_input.cpp
  tracker_core.cpp
  tracker.cpp
  session_format.cpp
  session_recorder.cpp
  session_replay.cpp
  camera_registration.cpp
)
target_include_directories(cubexr_tracker PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_tracker
  PUBLIC cubexr_fusion cubexr_vision cubexr_protocol cubexr_force cubexr_imu spdlog::spdlog
         Threads::Threads)
cubexr_warnings(cubexr_tracker)
