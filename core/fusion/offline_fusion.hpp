// Runs a fusion mode over recorded IMU rows and camera rows, causally: the output row at t_s
// uses the IMU rows up to t_s and the camera rows with arrival_s <= t_s only. This is what
// `cubexr fuse`, `cubexr replay`, the accuracy benchmark and the tests share.
#pragma once

#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/imu_csv.hpp"

namespace cubexr::fusion {

struct OfflineFusionResult {
  std::vector<PoseCsvRow> poses;  // one per IMU row; before the fusion is valid: NaN pose
  std::vector<bool> valid;        // per row
  std::vector<bool> position_valid;  // per row: FusedPose::position_valid (the error bound)
  FusionStats stats;
  // Camera rows never given to the fusion: a non-finite t_s or arrival_s, or an arrival after the
  // last IMU row.
  size_t camera_not_delivered = 0;
};

// Order of events: camera rows are sorted by arrival (stable: equal arrivals keep file order);
// for each IMU row, first every camera row with arrival_s < t_s is delivered, then the IMU row,
// then the camera rows with arrival_s == t_s, then the output is taken. So a frame arriving
// exactly at an IMU row's time is used for that row. Times are compared as host nanoseconds
// (seconds_to_ns), as the fusion sees them. An IMU row with a non-finite t_s is not given to the
// fusion; its output row is NaN and not valid. A valid output row is the fusion's pose() after
// that row (the estimate at the newest accepted IMU sample), with the IMU row's t_s.
OfflineFusionResult run_offline_fusion(PoseFusion& fusion, const std::vector<imu::ImuCsvRow>& imu,
                                       const std::vector<CameraCsvRow>& camera);

}  // namespace cubexr::fusion
