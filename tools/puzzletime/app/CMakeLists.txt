# cubexr::puzzletime (app) — the PuzzleTime front end: the screen (a Game drawn into an image,
# the cube pictures by sim::CubeRenderer) and the cube inputs (core's tracker, or OpenXR actions
# through cubexr-probe and the layer). `cubexr puzzletime` (tools/cmd_puzzletime.cpp) runs it.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)
add_library(cubexr_puzzletime_app STATIC
  level_view.cpp
  level_summary.cpp
  tracker_input.cpp
  openxr_input.cpp
)
target_include_directories(cubexr_puzzletime_app PUBLIC ${CUBEXR_ROOT})
target_include_directories(cubexr_puzzletime_app SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cubexr_puzzletime_app PUBLIC cubexr_puzzletime cubexr_sim_camera
  cubexr_tracker cubexr_vision cubexr_probe_process JsonCpp::JsonCpp ${OpenCV_LIBS})
cubexr_warnings(cubexr_puzzletime_app)
