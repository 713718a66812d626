# The tests whose code runs on several threads or processes that share state (the device link, the
# tracker, the MJPEG camera, the layer, the test runtime): the ThreadSanitizer preset builds and runs
# only these (label "threads"); the pure computations (vision, IMU, fusion, force, codec, firmware)
# have no thread to race and are covered by the release and ASan+UBSan runs. A test added with
# add_test() labels itself "threads" and adds what it runs to this target.
add_custom_target(cubexr_threads_tests)
cubexr_precompile_tests()

# cubexr_add_test(<name> SOURCES ... LIBS ...): one GoogleTest executable, discovered by ctest.
function(cubexr_add_test name)
  # SERIAL: the tests measure real-time behaviour (discovery within 1 s, 1 kHz without loss), so
  # they do not share the machine with the rest of a parallel ctest run.
  # THREADS: see cubexr_threads_tests above.
  cmake_parse_arguments(T "SERIAL;THREADS" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  cubexr_warnings(${name})
  cubexr_reuse_test_pch(${name})
  # One compile per few test files: they share GoogleTest's, Eigen's and OpenCV's instantiations
  # (docs/benchmarks.md "CI"). File-local names must differ across the files of one executable.
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  if(T_SERIAL)
    set(serial TRUE)
  else()
    set(serial FALSE)
  endif()
  if(T_THREADS)
    list(APPEND T_LABELS threads)
    add_dependencies(cubexr_threads_tests ${name})
  endif()
  # gtest_discover_tests spreads a list value over several arguments (a label list would eat
  # RUN_SERIAL): the labels go as one, e.g. "integration,threads". ctest -L takes a regular
  # expression, so -L integration and -L threads both select it.
  # An empty value is dropped the same way: a test without labels gets none.
  set(properties RUN_SERIAL ${serial})
  if(T_LABELS)
    list(JOIN T_LABELS "," labels)
    list(APPEND properties LABELS ${labels})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

add_subdirectory(support)
add_subdirectory(codec)
add_subdirectory(firmware)
add_subdirectory(sim)
add_subdirectory(protocol)
add_subdirectory(integration)
add_subdirectory(plot)
add_subdirectory(imu)
add_subdirectory(vision)
add_subdirectory(force)
add_subdirectory(fusion)
add_subdirectory(tracker)
add_subdirectory(runtime)
add_subdirectory(layer)
add_subdirectory(installer)
add_subdirectory(probe)
add_subdirectory(e2e)
add_subdirectory(puzzletime)
add_subdirectory(studio)
# The window tests (tests/gui) drive the real binary's windows under Xvfb; the sanitizer presets
# leave them out: the studio's and the game's code runs in-process under them (tests/studio,
# tests/puzzletime), and the windows' X and Qt plumbing is not ours.
option(CUBEXR_BUILD_WINDOW_TESTS "Build the window tests (tests/gui, Xvfb)" ON)
if(CUBEXR_BUILD_WINDOW_TESTS)
  add_subdirectory(gui)
endif()
