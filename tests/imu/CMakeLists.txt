# tests/imu — IMU I/O, the BROAD metric, attitude filters.
cubexr_add_test(cubexr_imu_csv_test
  SOURCES imu_csv_test.cpp
  LIBS cubexr_imu
  LABELS unit)
cubexr_add_test(cubexr_broad_metric_test
  SOURCES broad_metric_test.cpp
  LIBS cubexr_imu
  LABELS unit)
cubexr_add_test(cubexr_filter_test
  SOURCES cubexr_filter_test.cpp
  LIBS cubexr_imu cubexr_sim
  LABELS unit)
target_compile_definitions(cubexr_filter_test PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
# --- attitude filters, strapdown, `cubexr attitude` (issue 3, filters engineer) ---
cubexr_add_test(cubexr_attitude_filters_test
  SOURCES attitude_filters_test.cpp
  LIBS cubexr_imu
  LABELS unit)
cubexr_add_test(cubexr_strapdown_test
  SOURCES strapdown_test.cpp
  LIBS cubexr_imu
  LABELS unit)
cubexr_add_test(cubexr_attitude_cli_test
  SOURCES attitude_cli_test.cpp
  LIBS cubexr_tools
  LABELS unit)
# Calibration (rest detection, gyroscope, magnetometer, accelerometer, files, plots).
cubexr_add_test(cubexr_imu_calibration_test
  SOURCES calibration_test.cpp
  LIBS cubexr_imu cubexr_sim
  LABELS unit)
cubexr_add_test(cubexr_imu_calibration_store_test
  SOURCES calibration_store_test.cpp
  LIBS cubexr_imu
  LABELS unit)
cubexr_add_test(cubexr_imu_calibration_plot_test
  SOURCES calibration_plot_test.cpp
  LIBS cubexr_imu_plot
  LABELS unit)
# `cubexr calibrate` in-process, against a simulated cube and recordings.
cubexr_add_test(cubexr_imu_calibrate_cli_test
  SOURCES calibrate_cli_test.cpp
  LIBS cubexr_imu_plot cubexr_tools cubexr_fw_host cubexr_sim
  LABELS integration)
target_compile_definitions(cubexr_imu_calibrate_cli_test PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
cubexr_add_test(cubexr_sensor_delay_test
  SOURCES sensor_delay_test.cpp
  LIBS cubexr_imu cubexr_fw_core
  LABELS unit)
# tools/calibration's ImuCalibrationRun (the engine of `cubexr calibrate` and the studio).
cubexr_add_test(cubexr_imu_calibration_run_test
  SOURCES imu_calibration_run_test.cpp
  LIBS cubexr_calibration_runs cubexr_sim
  LABELS unit)
