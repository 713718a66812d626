# tests/gui — the desktop windows (issue 7): `cubexr studio` and `cubexr puzzletime` started as
# the real binary on a virtual X display (Xvfb) with a simulated cube, a screenshot of each window
# taken and checked (not blank, shows the cube overlay / the level). The display tools come from
# installer/deps-debian.sh (xvfb, imagemagick, xdotool).
if(NOT TARGET cubexr)
  message(WARNING "tests/gui: needs the cubexr executable: the window tests are not built")
  return()
endif()

find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(cubexr_gui_test_support STATIC xvfb_display.cpp)
target_include_directories(cubexr_gui_test_support SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_include_directories(cubexr_gui_test_support PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_gui_test_support PUBLIC ${OpenCV_LIBS})
cubexr_warnings(cubexr_gui_test_support)

# `cubexr puzzletime`: its window with the simulated cube playing a level, and a level completed
# by a separate `cubexr sim --motion script:FILE.csv`, through core and through OpenXR (the
# probe, the test runtime and the layer that `cubexr` finds in this build tree).
cubexr_add_test(cubexr_puzzletime_window_test SERIAL
  SOURCES puzzletime_window_test.cpp
  LIBS cubexr_gui_test_support cubexr_puzzletime_app
  LABELS gui)
target_compile_definitions(cubexr_puzzletime_window_test PRIVATE
  CUBEXR_GUI_CLI="$<TARGET_FILE:cubexr>"
  CUBEXR_GUI_MANIFEST_DIR="${CUBEXR_ROOT}/manifest")
add_dependencies(cubexr_puzzletime_window_test cubexr)
# The OpenXR case needs what `cubexr` finds in a build tree with the headless test runtime.
if(TARGET cubexr_test_runtime)
  target_compile_definitions(cubexr_puzzletime_window_test PRIVATE CUBEXR_GUI_OPENXR=1)
  add_dependencies(cubexr_puzzletime_window_test cubexr_test_runtime cubexr_layer cubexr-probe)
endif()

# `cubexr studio --simulate slow` on Xvfb: keys sent to the window, screenshots checked, the
# session recorded on the r key read back (SERIAL: real-time, a simulated cube on loopback).
cubexr_add_test(cubexr_studio_window_test SERIAL
  SOURCES studio_window_test.cpp
  LIBS cubexr_gui_test_support
  LABELS gui)
target_compile_definitions(cubexr_studio_window_test PRIVATE CUBEXR_GUI_CLI="$<TARGET_FILE:cubexr>")
add_dependencies(cubexr_studio_window_test cubexr)
