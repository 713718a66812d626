# tests/support: header-only helpers of the tests; the time scale has its own unit test.
cubexr_add_test(cubexr_time_scale_test SOURCES time_scale_test.cpp LABELS unit)
target_include_directories(cubexr_time_scale_test PRIVATE ${CUBEXR_ROOT})
