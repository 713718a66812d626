# tests/fusion — camera streams, metrics, offline runs, the seed mode, the ESKF.
# Owned per file: fusion_io_test.cmake (I/O, metrics, camsim, offline runner, CLI),
# seed_fusion_test.cmake (the seed mode), eskf_test.cmake (the ESKF).
include(${CMAKE_CURRENT_SOURCE_DIR}/fusion_io_test.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/seed_fusion_test.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/eskf_test.cmake)
