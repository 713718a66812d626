# tests/puzzletime — the PuzzleTime game logic: pose matching, levels, the game, attempt logs, and
# a level played through by the simulated cube's scripted motion (cubexr_sim, test only).
cubexr_add_test(cubexr_puzzletime_test
  SOURCES
    pose_match_test.cpp
    level_test.cpp
    game_test.cpp
    attempt_log_test.cpp
    level_script_test.cpp
  LIBS cubexr_puzzletime cubexr_sim
  LABELS unit)
target_compile_definitions(cubexr_puzzletime_test PRIVATE
  CUBEXR_LEVELS_FILE="${CUBEXR_ROOT}/manifest/puzzletime/levels.json")
# The PuzzleTime screen (tools/puzzletime/app/level_view): frames per phase and target.
cubexr_add_test(cubexr_puzzletime_view_test
  SOURCES level_view_test.cpp
  LIBS cubexr_puzzletime_app
  LABELS unit)
target_compile_definitions(cubexr_puzzletime_view_test PRIVATE
  CUBEXR_LEVELS_FILE="${CUBEXR_ROOT}/manifest/puzzletime/levels.json")
