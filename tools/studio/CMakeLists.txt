# cubexr::tools::studio — `cubexr studio` (seed §4.2.1): the tracker's inputs and outputs fed to a
# desktop window (studio_feed), the four evaluation modes' state and plots (studio_state), the
# window image (studio_view, a pure function), recording and guided calibrations (studio_app,
# calibration_guide). The window itself (OpenCV highgui) is tools/cmd_studio.cpp.
add_library(cubexr_studio STATIC
  studio_feed.cpp
  studio_state.cpp
  studio_view.cpp
  calibration_guide.cpp
  camera_calibration_guide.cpp
  studio_app.cpp
)
target_include_directories(cubexr_studio PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_studio PUBLIC cubexr_sim_rig cubexr_tracker cubexr_vision cubexr_plot
  cubexr_imu cubexr_force cubexr_calibration_runs)
cubexr_warnings(cubexr_studio)
