# cubexr::force — the grip force from the cube's three FSR-406 channels: divider inverse,
# per-sensor power-law calibration and its fit, the grip/squeeze/click processor, and the
# "force" section of the per-device calibration file.
add_library(cubexr_force STATIC
  fsr_divider.cpp
  fsr_calibration.cpp
  grip_force.cpp
  force_calibration_file.cpp
)
target_include_directories(cubexr_force PUBLIC ${CUBEXR_ROOT})
# cubexr_imu: the calibration file store; core/protocol/samples.hpp is header-only.
target_link_libraries(cubexr_force PUBLIC cubexr_imu Eigen3::Eigen JsonCpp::JsonCpp)
cubexr_warnings(cubexr_force)
