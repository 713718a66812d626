# Fusion I/O, metrics, the simulated camera stream, the offline runner (test double) and the
# `cubexr fuse` / `cubexr camsim` commands (issue 5, parts 5-6).
cubexr_add_test(cubexr_fusion_io_test
  SOURCES camera_csv_test.cpp fusion_metrics_test.cpp camera_stream_sim_test.cpp
          offline_fusion_test.cpp
  LIBS cubexr_fusion
  LABELS unit)
target_compile_definitions(cubexr_fusion_io_test PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
cubexr_add_test(cubexr_fusion_cli_test
  SOURCES fuse_cli_test.cpp
  LIBS cubexr_tools
  LABELS unit)
target_compile_definitions(cubexr_fusion_cli_test PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
