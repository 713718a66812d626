# cubexr::vision — camera model, cube model, markers, cube pose, frame sources.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco videoio highgui)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

add_library(cubexr_vision STATIC
  # models
  camera_model.cpp
  cube_model.cpp
  aruco_dictionary.cpp
  # markers: images, the three families' detectors, edge-line corner refinement
  marker_image.cpp
  seed_marker_draw.cpp
  seed_marker_detector.cpp
  aruco_detector.cpp
  apriltag_detector.cpp
  corner_refinement.cpp
  edge_bias.cpp
  roi_search.cpp
  library_quad_check.cpp
  marker_detector_factory.cpp
  # pose: per marker (homography, IPPE), the whole cube with its covariance
  marker_pose.cpp
  cube_pose.cpp
  edge_tracker.cpp
  cube_detector.cpp
  detection_overlay.cpp
  # frames: V4L2, network, files, folders; the MJPEG server; intrinsics calibration
  frame_source.cpp
  capture_frame_source.cpp
  exposure_control.cpp
  image_folder_source.cpp
  mjpeg_server.cpp
  camera_calibration.cpp
)
target_include_directories(cubexr_vision PUBLIC ${CUBEXR_ROOT})
target_include_directories(cubexr_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cubexr_vision PUBLIC Eigen3::Eigen JsonCpp::JsonCpp ${OpenCV_LIBS}
  PkgConfig::APRILTAG apriltag-utils Threads::Threads)
cubexr_warnings(cubexr_vision)
