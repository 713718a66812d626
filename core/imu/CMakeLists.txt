# cubexr::imu — IMU recordings I/O, the BROAD metric, attitude filters.
add_library(cubexr_imu STATIC
  # shared I/O and metric
  imu_csv.cpp
  csv_fields.cpp
  broad_metric.cpp
  # the project's own filter
  cubexr_filter.cpp
  # reference filters, strapdown, factory
  attitude_filter.cpp
  mahony.cpp
  madgwick.cpp
  strapdown.cpp
  orientation_init.cpp
  json_params.cpp
  filter_runner.cpp
  sensor_delay.cpp
)
target_include_directories(cubexr_imu PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_imu PUBLIC Eigen3::Eigen JsonCpp::JsonCpp)
cubexr_warnings(cubexr_imu)

# Calibration (rest detection, gyroscope, magnetometer, accelerometer, per-device files).
target_sources(cubexr_imu PRIVATE
  rest_detector.cpp
  gyro_calibration.cpp
  mag_calibration.cpp
  accel_calibration.cpp
  calibration_store.cpp
)

# Calibration plots (PNG via OpenCV), separate so cubexr_imu stays free of OpenCV.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(cubexr_imu_plot STATIC calibration_plot.cpp)
target_include_directories(cubexr_imu_plot PUBLIC ${CUBEXR_ROOT})
target_include_directories(cubexr_imu_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# write_png and draw_text come from cubexr_plot.
target_link_libraries(cubexr_imu_plot PUBLIC cubexr_imu cubexr_plot ${OpenCV_LIBS})
cubexr_warnings(cubexr_imu_plot)
