# PuzzleTime (seed §4.2.2): the serious game on the cube. logic/ is the game itself (levels, pose
# matching, scoring, attempt logs: Eigen and jsoncpp only, no window, no OpenXR), tested in
# tests/puzzletime; a front end draws it and feeds it the cube.
add_subdirectory(logic)
add_subdirectory(app)
