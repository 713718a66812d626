# tests/vision — camera and cube models, markers, cube pose, frame sources, the renderer.
cubexr_add_test(cubexr_vision_model_test
  SOURCES camera_model_test.cpp cube_model_test.cpp
  LIBS cubexr_vision
  LABELS unit)
target_compile_definitions(cubexr_vision_model_test PRIVATE
  CUBEXR_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")


# marker images of every family.
cubexr_add_test(cubexr_vision_marker_image_test
  SOURCES marker_image_test.cpp
  LIBS cubexr_vision
  LABELS unit)

# the cube renderer, the synthetic frame source, `cubexr markers` and `cubexr render`.
cubexr_add_test(cubexr_vision_camera_test
  SOURCES cube_renderer_test.cpp synthetic_camera_test.cpp
  LIBS cubexr_sim_camera
  LABELS unit)

# The `cubexr markers` and `cubexr render` commands, in-process.
cubexr_add_test(cubexr_vision_camera_cli_test
  SOURCES markers_cli_test.cpp render_cli_test.cpp
  LIBS cubexr_tools
  LABELS unit)
target_compile_definitions(cubexr_vision_camera_cli_test PRIVATE
  CUBEXR_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")

# edge-line corner refinement, ArUco and AprilTag 36h11 detectors, on
# supersampled synthetic renders (synthetic_marker_images.hpp).
add_library(cubexr_synthetic_markers STATIC synthetic_marker_images.cpp)
target_link_libraries(cubexr_synthetic_markers PUBLIC cubexr_vision)
cubexr_warnings(cubexr_synthetic_markers)

cubexr_add_test(cubexr_corner_refinement_test
  SOURCES corner_refinement_test.cpp
  LIBS cubexr_synthetic_markers cubexr_vision
  LABELS unit)
cubexr_add_test(cubexr_aruco_detector_test
  SOURCES aruco_detector_test.cpp
  LIBS cubexr_synthetic_markers cubexr_vision
  LABELS unit)
cubexr_add_test(cubexr_apriltag_detector_test
  SOURCES apriltag_detector_test.cpp
  LIBS cubexr_synthetic_markers cubexr_vision
  LABELS unit)

# the seed marker's detector on supersampled synthetic frames.
cubexr_add_test(cubexr_seed_marker_test
  SOURCES seed_marker_test.cpp
  LIBS cubexr_vision
  LABELS unit)

# per-marker and whole-cube pose on synthetic corners.
cubexr_add_test(cubexr_vision_pose_test
  SOURCES marker_pose_test.cpp cube_pose_test.cpp
  LIBS cubexr_vision
  LABELS unit)

# frame sources and the MJPEG server (their reader and server threads: THREADS).
cubexr_add_test(cubexr_vision_sources_test THREADS
  SOURCES
    frame_source_test.cpp
    exposure_control_test.cpp
    mjpeg_server_test.cpp
  LIBS cubexr_vision
  LABELS unit)

# camera calibration on rendered board views (one thread: not under ThreadSanitizer).
cubexr_add_test(cubexr_camera_calibration_test
  SOURCES camera_calibration_test.cpp synthetic_board_views.cpp
  LIBS cubexr_vision
  LABELS unit)

# `cubexr calibrate camera`, in-process.
cubexr_add_test(cubexr_calibrate_camera_cli_test
  SOURCES calibrate_camera_cli_test.cpp synthetic_board_views.cpp
  LIBS cubexr_tools
  LABELS unit)

# The cube detector (tracking mode) and `cubexr detect` on rendered frames.
cubexr_add_test(cubexr_cube_detector_test
  SOURCES cube_detector_test.cpp
  LIBS cubexr_vision cubexr_sim_camera
  LABELS unit)
cubexr_add_test(cubexr_detect_cli_test
  SOURCES detect_cli_test.cpp
  LIBS cubexr_tools cubexr_sim_camera
  LABELS unit)
target_compile_definitions(cubexr_detect_cli_test PRIVATE
  CUBEXR_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")

# Tracking mode in the hand (issue 14): the edge fit with fingers, blur and a wrong prediction.
cubexr_add_test(cubexr_edge_tracker_test
  SOURCES edge_tracker_test.cpp
  LIBS cubexr_vision cubexr_sim_camera
  LABELS unit)
# the edge bias of issue 14 (any tone curve, sharpening) on the camera pipeline's renders.
cubexr_add_test(cubexr_edge_bias_test
  SOURCES edge_bias_test.cpp
  LIBS cubexr_sim_camera cubexr_vision
  LABELS unit)
