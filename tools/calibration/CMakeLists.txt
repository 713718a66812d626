# cubexr_calibration_runs: the guided calibrations on a live stream (IMU sensors, FSR channels):
# progress per sample, then the fit with its figures and plot. `cubexr calibrate` and the studio
# run the same engines.
add_library(cubexr_calibration_runs STATIC
  force_calibration_plot.cpp
  force_calibration_run.cpp
  imu_calibration_run.cpp
  stable_window.cpp
  text_format.cpp
)
target_include_directories(cubexr_calibration_runs PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_calibration_runs PUBLIC cubexr_imu cubexr_imu_plot cubexr_force
  cubexr_plot cubexr_protocol)
cubexr_warnings(cubexr_calibration_runs)
