# tests/force — the grip force: FSR divider, calibration and fit, GripForce, the file section,
# the simulator end to end, and `cubexr calibrate force` offline.
cubexr_add_test(cubexr_force_test
  SOURCES
    fsr_divider_test.cpp
    fsr_calibration_test.cpp
    grip_force_test.cpp
    force_calibration_file_test.cpp
    grip_force_alloc_test.cpp
  LIBS cubexr_force
  LABELS unit)
cubexr_add_test(cubexr_force_sim_test
  SOURCES fsr_sim_end_to_end_test.cpp
  LIBS cubexr_force cubexr_sim
  LABELS unit)
cubexr_add_test(cubexr_calibrate_force_cli_test
  SOURCES calibrate_force_cli_test.cpp
  LIBS cubexr_tools cubexr_force cubexr_sim
  LABELS unit)
cubexr_add_test(cubexr_calibrate_force_live_test SERIAL THREADS
  SOURCES calibrate_force_live_test.cpp
  LIBS cubexr_tools cubexr_fw_host
  LABELS integration)
# tools/calibration's ForceCalibrationRun (the engine of `cubexr calibrate force` and the studio).
cubexr_add_test(cubexr_force_calibration_run_test
  SOURCES force_calibration_run_test.cpp
  LIBS cubexr_calibration_runs cubexr_sim
  LABELS unit)
