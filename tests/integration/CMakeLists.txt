cubexr_add_test(test_integration SERIAL THREADS SOURCES test_loopback.cpp
  LIBS cubexr_fw_host cubexr_protocol LABELS integration)

# The real `cubexr` binary in separate processes, as a user runs it.
add_test(NAME cli_end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_end_to_end.sh $<TARGET_FILE:cubexr>)
set_tests_properties(cli_end_to_end PROPERTIES LABELS "integration;threads" TIMEOUT 60)
add_test(NAME camera_end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/camera_end_to_end.sh $<TARGET_FILE:cubexr>)
set_tests_properties(camera_end_to_end PROPERTIES LABELS "integration;threads" TIMEOUT 90)

# `cubexr record --simulate` once (the fixture), then `cubexr replay` on that session. 4 s still
# (the world alignment), then the slow hand motion; a 640x360 camera so that a sanitizer build
# still renders and detects several frames a second (a live camera drops late frames).
set(CUBEXR_RECORD_DIR ${CMAKE_CURRENT_BINARY_DIR}/record_replay)
# Under a sanitizer frames come at a few per second: a longer rest gives the alignment its 10.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(CUBEXR_RECORD_TIMING "--hold 8 --seconds 12")
else()
  set(CUBEXR_RECORD_TIMING "--hold 4 --seconds 10")
endif()
set(CUBEXR_RECORD_ARGS "record --simulate slow --seed 3 ${CUBEXR_RECORD_TIMING} --intrinsics ${CUBEXR_ROOT}/manifest/camera-640x360.yaml")
add_test(NAME record_replay_session
  COMMAND sh -c "rm -rf '${CUBEXR_RECORD_DIR}' && mkdir -p '${CUBEXR_RECORD_DIR}' && \
'$<TARGET_FILE:cubexr>' ${CUBEXR_RECORD_ARGS} --out '${CUBEXR_RECORD_DIR}/session' \
> '${CUBEXR_RECORD_DIR}/record.out' 2> '${CUBEXR_RECORD_DIR}/record.err'")
set_tests_properties(record_replay_session PROPERTIES LABELS "integration;threads" TIMEOUT 120 RUN_SERIAL TRUE
  FIXTURES_SETUP record_replay)
add_executable(cubexr_record_replay_test record_replay_test.cpp)
target_link_libraries(cubexr_record_replay_test PRIVATE cubexr_tracker GTest::gtest GTest::gmock
  GTest::gtest_main)
target_compile_definitions(cubexr_record_replay_test PRIVATE
  CUBEXR_BINARY="$<TARGET_FILE:cubexr>" CUBEXR_SESSION_DIR="${CUBEXR_RECORD_DIR}"
  CUBEXR_RECORD_ARGS="${CUBEXR_RECORD_ARGS}")
add_dependencies(cubexr_record_replay_test cubexr)
# The scripts above and this replay run the command line's stream, camera and recorder threads.
add_dependencies(cubexr_threads_tests cubexr cubexr_record_replay_test)
cubexr_warnings(cubexr_record_replay_test)
gtest_discover_tests(cubexr_record_replay_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "integration,threads"
  RUN_SERIAL TRUE FIXTURES_REQUIRED record_replay TIMEOUT 300)

# `cubexr register-camera` in-process: PAIRS.csv → T_S_C, written into a configuration.
cubexr_add_test(cubexr_register_camera_cli_test
  SOURCES register_camera_cli_test.cpp
  LIBS cubexr_tools JsonCpp::JsonCpp LABELS unit)
