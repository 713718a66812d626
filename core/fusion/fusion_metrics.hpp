// Accuracy figures of a fused trajectory against a reference (the accuracy benchmark, tests,
// docs/accuracy.md).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/imu/imu_csv.hpp"

namespace cubexr::fusion {

// The reference of one row; rows without one (NaN in BROAD) have has_ref false.
struct ReferenceRow {
  double t_s = 0.0;
  bool has_ref = false;
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
  bool scored = true;  // BROAD: movement == 1
};

// The reference of BROAD-format rows: M is the optical body (the IMU's axes, the markers'
// origin), W the ENU earth frame. has_ref needs both ref_q and ref_p; scored = movement (so a file
// without a `movement` column scores no row).
std::vector<ReferenceRow> reference_rows(const std::vector<imu::ImuCsvRow>& rows);

struct FusionErrors {
  double orientation_rmse_deg = 0.0;  // total rotation angle of q_est ⊗ q_ref⁻¹; NaN if no row
  double position_rmse_mm = 0.0;      // |p_est − p_ref|; NaN if no row is scored
  size_t rows_scored = 0;             // scored rows with a reference and a valid estimate
  size_t rows_invalid = 0;            // scored rows with a reference but no estimate (counted as
                                      // failures by the caller; not in the RMSE)
  // Occlusions: for every gap in the camera exposures of at least `gap_s`, the position error at
  // 0.5 s and 1 s after the last frame's exposure (the nearest output row at or after that time,
  // when the gap has not ended by then and the row has a reference).
  // The row found must have a valid estimate too; it need not be scored (occlusions at rest
  // count). Frames in `camera` are taken in exposure order, whatever their order in the vector.
  std::vector<double> after_0_5s_mm;
  std::vector<double> after_1s_mm;
  double median_after_0_5s_mm = 0.0;  // NaN when there is no such gap
  double median_after_1s_mm = 0.0;
};

// estimate and reference have one row each, same times within 10 µs (the CSVs' %.9g), in time
// order (std::invalid_argument otherwise);
// `valid` marks the rows with an estimate. camera: the delivered frames (exposure times).
FusionErrors fusion_errors(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                           const std::vector<ReferenceRow>& reference,
                           const std::vector<CameraCsvRow>& camera, double gap_s = 1.0);

// Outages and returns (issue 14): how a fusion rides out a camera that is gone for seconds.
//   orientation_rmse_deg          as fusion_errors (scored rows)
//   position_rmse_near_camera_mm  |p_est − p_ref| RMS over the scored rows at most `near_s` after
//                                 the newest camera exposure at or before them (the rows a
//                                 camera could vouch for; a long outage is not scored here)
//   max_position_error_mm         the largest |p_est − p_ref| over every row with a reference
//                                 and a valid estimate (scored or not: a drift at rest counts)
//   after_return_mm               for every gap of at least `gap_s` between consecutive
//                                 exposures, the error `settle_s` after the exposure that ends it
//                                 (the nearest row at or after that time with a reference and a
//                                 valid estimate, within 0.1 s of it), and its median and maximum
//   after_sustained_return_mm     the same for the returns where the camera stays: no gap of
//                                 more than `stay_gap_s` between the frames up to settle_s after
//                                 the return (a return of one or two frames that leave again is
//                                 dead reckoning again, from a velocity no frame has measured)
// NaN where there is no row (no return). Same input rules as fusion_errors.
struct OutageErrors {
  double orientation_rmse_deg = 0.0;
  double position_rmse_near_camera_mm = 0.0;
  size_t rows_near_camera = 0;
  double max_position_error_mm = 0.0;
  std::vector<double> after_return_mm;
  double median_after_return_mm = 0.0;
  double worst_after_return_mm = 0.0;
  std::vector<double> after_sustained_return_mm;
  double median_after_sustained_return_mm = 0.0;
  double worst_after_sustained_return_mm = 0.0;
};
OutageErrors outage_errors(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                           const std::vector<ReferenceRow>& reference,
                           const std::vector<CameraCsvRow>& camera, double near_s = 1.0,
                           double gap_s = 1.0, double settle_s = 0.5, double stay_gap_s = 0.2);

// Jitter at rest: the RMS, over windows of `window_s` where the reference moves less than
// `still_mm`, of the estimate's deviation from its own window mean (position, mm) — the
// high-frequency noise a user sees on a cube lying still. NaN if there is no such window.
// Windows are consecutive, [t0 + k·window_s, t0 + (k+1)·window_s) from the first row; one counts
// when it has at least 3 rows, all with a reference and a valid estimate, every reference position
// within still_mm of the window's reference mean and every reference orientation within
// still_mm / 100 mm rad of the window's first (the same motion seen 10 cm from the origin).
// orientation_rms_deg: the angle of each estimate from the window's mean orientation. Sizes must
// agree and times be in order (std::invalid_argument).
struct RestJitter {
  double position_rms_mm = 0.0;
  double orientation_rms_deg = 0.0;
  size_t windows = 0;
};
RestJitter rest_jitter(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                       const std::vector<ReferenceRow>& reference, double window_s = 0.5,
                       double still_mm = 0.5);

}  // namespace cubexr::fusion
