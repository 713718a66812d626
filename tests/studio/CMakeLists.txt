# tests/studio — `cubexr studio` without a window: the feed (tracker threads -> window), the
# modes' state, the window image (the virtual cube over a real detection of a rendered cube) and
# the guided calibrations. The window itself is tested under Xvfb in tests/gui.
# THREADS: the feed is shared by the tracker's threads and the window (attach/detach under TSan).
cubexr_add_test(cubexr_studio_test THREADS
  SOURCES studio_test.cpp ${CUBEXR_ROOT}/tests/vision/synthetic_board_views.cpp
  LIBS cubexr_studio cubexr_sim_camera)
target_include_directories(cubexr_studio_test PRIVATE ${CUBEXR_ROOT})
