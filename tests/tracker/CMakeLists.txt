# tests/tracker — the seqlock slot, pose snapshots, the world alignment, the tracker (injected
# samples in lock step, the synthetic camera; the camera input's reopen with backoff), and the
# tracker over loopback UDP.
cubexr_add_test(cubexr_tracker_test THREADS
  SOURCES seqlock_test.cpp pose_snapshot_test.cpp world_alignment_test.cpp tracker_test.cpp
          imu_only_test.cpp camera_input_test.cpp motion_extrapolation_test.cpp
  LIBS cubexr_tracker cubexr_sim_camera LABELS unit)
# Session files, recording and deterministic replay.
cubexr_add_test(cubexr_session_test THREADS
  SOURCES session_format_test.cpp session_replay_test.cpp
  LIBS cubexr_tracker LABELS unit)
cubexr_add_test(cubexr_tracker_loopback_test SERIAL THREADS
  SOURCES tracker_loopback_test.cpp
  LIBS cubexr_tracker cubexr_fw_host LABELS integration)
# Its own binary: it replaces the global operator new to count allocations.
cubexr_add_test(cubexr_tracker_alloc_test THREADS
  SOURCES tracker_alloc_test.cpp
  LIBS cubexr_tracker LABELS unit)
# The camera's registration in the XR space (T_S_C) from matched points.
cubexr_add_test(cubexr_camera_registration_test
  SOURCES camera_registration_test.cpp
  LIBS cubexr_tracker LABELS unit)
