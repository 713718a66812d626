# cubexr::puzzletime — the game logic, independent of how the level is drawn and how the cube is
# read (core's tracker or OpenXR actions).
add_library(cubexr_puzzletime STATIC
  rotation_axes.cpp
  level.cpp
  pose_match.cpp
  attempt_log.cpp
  game.cpp
  level_script.cpp
)
target_include_directories(cubexr_puzzletime PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_puzzletime PUBLIC Eigen3::Eigen JsonCpp::JsonCpp)
cubexr_warnings(cubexr_puzzletime)
