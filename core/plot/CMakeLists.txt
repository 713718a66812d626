# cubexr::plot — general plots drawn with OpenCV: stacked time series (demo, studio), PNG writing,
# text and tick helpers (shared with the IMU calibration plots).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(cubexr_plot STATIC
  png_writer.cpp
  text.cpp
  nice_ticks.cpp
  series_path.cpp
  time_series_plot.cpp
)
target_include_directories(cubexr_plot PUBLIC ${CUBEXR_ROOT})
target_include_directories(cubexr_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cubexr_plot PUBLIC ${OpenCV_LIBS})
cubexr_warnings(cubexr_plot)
