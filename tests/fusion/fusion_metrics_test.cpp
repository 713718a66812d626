// Metrics on hand-made trajectories with known errors.
#include "core/fusion/fusion_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace cubexr::fusion {
namespace {

constexpr double kDt = 0.01;  // 100 Hz rows

// A reference moving in a circle and turning about z, `n` rows from t = 0.
std::vector<ReferenceRow> moving_reference(size_t n) {
  std::vector<ReferenceRow> ref(n);
  for (size_t i = 0; i < n; ++i) {
    const double t = kDt * static_cast<double>(i);
    ref[i].t_s = t;
    ref[i].has_ref = true;
    ref[i].p_W_M = Eigen::Vector3d(std::cos(t), std::sin(t), 0.2 * t);
    ref[i].q_W_M = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()));
  }
  return ref;
}

std::vector<PoseCsvRow> copy_of(const std::vector<ReferenceRow>& ref) {
  std::vector<PoseCsvRow> est(ref.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    est[i].t_s = ref[i].t_s;
    est[i].p_W_M = ref[i].p_W_M;
    est[i].q_W_M = ref[i].q_W_M;
  }
  return est;
}

// Frames at 30 Hz over [0, t_end], none in the listed gaps [from, to).
std::vector<CameraCsvRow> frames(double t_end, const std::vector<std::pair<double, double>>& gaps) {
  std::vector<CameraCsvRow> out;
  for (int k = 0;; ++k) {
    const double t = k / 30.0;
    if (t > t_end) break;
    bool in_gap = false;
    for (const auto& [from, to] : gaps) in_gap = in_gap || (t >= from && t < to);
    if (in_gap) continue;
    CameraCsvRow f;
    f.t_s = t;
    f.arrival_s = t + 0.04;
    out.push_back(f);
  }
  return out;
}

TEST(FusionMetricsTest, ConstantOffsetGivesThatRmse) {
  const auto ref = moving_reference(1000);
  auto est = copy_of(ref);
  // 3 mm along an oblique direction, 2 degrees about an oblique axis, applied on the left.
  const Eigen::Vector3d offset = Eigen::Vector3d(1, -2, 2).normalized() * 0.003;
  const Eigen::Quaterniond rot(
      Eigen::AngleAxisd(2.0 * std::numbers::pi / 180.0, Eigen::Vector3d(1, 1, 0).normalized()));
  for (auto& e : est) {
    e.p_W_M += offset;
    e.q_W_M = rot * e.q_W_M;
  }
  const std::vector<bool> valid(est.size(), true);
  const FusionErrors errors = fusion_errors(est, valid, ref, frames(10.0, {}));
  EXPECT_EQ(errors.rows_scored, 1000u);
  EXPECT_EQ(errors.rows_invalid, 0u);
  EXPECT_NEAR(errors.position_rmse_mm, 3.0, 1e-9);
  EXPECT_NEAR(errors.orientation_rmse_deg, 2.0, 1e-9);
  // No gap of 1 s: no occlusion figures.
  EXPECT_TRUE(errors.after_0_5s_mm.empty());
  EXPECT_TRUE(std::isnan(errors.median_after_1s_mm));
}

TEST(FusionMetricsTest, RmseIsRootMeanSquareOverScoredValidRowsOnly) {
  auto ref = moving_reference(400);
  auto est = copy_of(ref);
  std::vector<bool> valid(est.size(), true);
  // Rows 0-99: 1 mm; rows 100-199: 3 mm. RMS = sqrt((1 + 9) / 2) = sqrt(5).
  for (size_t i = 0; i < 200; ++i) est[i].p_W_M.x() += i < 100 ? 0.001 : 0.003;
  // Rows 200-299: unscored (huge errors, ignored). Rows 300-349: no reference. Rows 350-399: no
  // estimate (NaN pose, counted invalid).
  for (size_t i = 200; i < 300; ++i) {
    ref[i].scored = false;
    est[i].p_W_M.x() += 1.0;
  }
  for (size_t i = 300; i < 350; ++i) {
    ref[i].has_ref = false;
    est[i].p_W_M.x() += 1.0;
  }
  for (size_t i = 350; i < 400; ++i) {
    valid[i] = false;
    est[i].p_W_M.x() = std::nan("");
  }
  const FusionErrors errors = fusion_errors(est, valid, ref, {});
  EXPECT_EQ(errors.rows_scored, 200u);
  EXPECT_EQ(errors.rows_invalid, 50u);
  EXPECT_NEAR(errors.position_rmse_mm, std::sqrt(5.0), 1e-9);
  EXPECT_NEAR(errors.orientation_rmse_deg, 0.0, 1e-6);
}

TEST(FusionMetricsTest, NoScoredRowGivesNan) {
  auto ref = moving_reference(10);
  for (auto& r : ref) r.scored = false;
  const auto est = copy_of(ref);
  const FusionErrors errors = fusion_errors(est, std::vector<bool>(10, true), ref, {});
  EXPECT_EQ(errors.rows_scored, 0u);
  EXPECT_TRUE(std::isnan(errors.position_rmse_mm));
  EXPECT_TRUE(std::isnan(errors.orientation_rmse_deg));
}

// Three gaps in the exposures: about 2 s, 0.83 s and 0.73 s. With gap_s 1 only the first counts
// (both figures); with gap_s 0.6 all three give a 0.5 s figure, only the first a 1 s one (the
// others end before). The estimate's error grows at 10 mm/s from the last frame of each gap, so
// the figures are 5 mm and 10 mm (plus at most one 10 ms row).
TEST(FusionMetricsTest, OcclusionGapsAndMedians) {
  const auto ref = moving_reference(3000);  // 30 s
  auto est = copy_of(ref);
  const std::vector<std::pair<double, double>> gaps = {{5.0, 7.0}, {12.0, 12.8}, {20.0, 20.7}};
  const auto cam = frames(30.0, gaps);
  // The last frame before each gap.
  std::vector<double> last;
  for (const auto& [from, to] : gaps) {
    double l = 0.0;
    for (const auto& f : cam) {
      if (f.t_s < from) l = f.t_s;
    }
    last.push_back(l);
  }
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = est[i].t_s;
    for (size_t g = 0; g < gaps.size(); ++g) {
      if (t >= last[g] && t < gaps[g].second) est[i].p_W_M.z() += 0.010 * (t - last[g]);
    }
  }
  const std::vector<bool> valid(est.size(), true);

  const FusionErrors one = fusion_errors(est, valid, ref, cam, 1.0);
  ASSERT_EQ(one.after_0_5s_mm.size(), 1u);
  ASSERT_EQ(one.after_1s_mm.size(), 1u);
  // The row at or after last + 0.5: at most one row (10 ms = 0.1 mm) later.
  EXPECT_NEAR(one.after_0_5s_mm[0], 5.0, 0.11);
  EXPECT_NEAR(one.after_1s_mm[0], 10.0, 0.11);
  EXPECT_NEAR(one.median_after_0_5s_mm, 5.0, 0.11);

  const FusionErrors more = fusion_errors(est, valid, ref, cam, 0.6);
  ASSERT_EQ(more.after_0_5s_mm.size(), 3u);
  ASSERT_EQ(more.after_1s_mm.size(), 1u);  // the 0.8 s and 0.7 s gaps end before 1 s
  for (const double e : more.after_0_5s_mm) EXPECT_NEAR(e, 5.0, 0.11);

  // Medians of distinct values: make the 0.5 s errors 5, 10 and 20 mm (slopes 10, 20, 40 mm/s).
  auto est2 = copy_of(ref);
  const double slope[] = {0.010, 0.020, 0.040};
  for (size_t i = 0; i < est2.size(); ++i) {
    const double t = est2[i].t_s;
    for (size_t g = 0; g < gaps.size(); ++g) {
      if (t >= last[g] && t < gaps[g].second) est2[i].p_W_M.z() += slope[g] * (t - last[g]);
    }
  }
  const FusionErrors med = fusion_errors(est2, valid, ref, cam, 0.6);
  ASSERT_EQ(med.after_0_5s_mm.size(), 3u);
  EXPECT_NEAR(med.median_after_0_5s_mm, 10.0, 0.25);
  EXPECT_NEAR(med.median_after_1s_mm, 10.0, 0.25);
  // An even count: the mean of the middle two (gaps 1 and 3 only, 0.5 s errors 5 and 20 mm).
  std::vector<CameraCsvRow> two_gaps = frames(30.0, {gaps[0], gaps[2]});
  const FusionErrors even = fusion_errors(est2, valid, ref, two_gaps, 0.6);
  ASSERT_EQ(even.after_0_5s_mm.size(), 2u);
  EXPECT_NEAR(even.median_after_0_5s_mm, 12.5, 0.3);
}

TEST(FusionMetricsTest, OcclusionSkipsRowsWithoutReferenceOrEstimate) {
  auto ref = moving_reference(1000);
  auto est = copy_of(ref);
  std::vector<bool> valid(est.size(), true);
  const auto cam = frames(10.0, {{3.0, 6.0}});
  // No reference 0.5 s into the gap, no estimate 1 s into it.
  for (size_t i = 0; i < ref.size(); ++i) {
    const double t = ref[i].t_s;
    if (t > 3.3 && t < 3.6) ref[i].has_ref = false;
    if (t > 3.8 && t < 4.1) valid[i] = false;
  }
  const FusionErrors errors = fusion_errors(est, valid, ref, cam, 1.0);
  EXPECT_TRUE(errors.after_0_5s_mm.empty());
  EXPECT_TRUE(errors.after_1s_mm.empty());
}

TEST(FusionMetricsTest, RejectsMismatchedRows) {
  const auto ref = moving_reference(10);
  auto est = copy_of(ref);
  EXPECT_THROW(fusion_errors(est, std::vector<bool>(9, true), ref, {}), std::invalid_argument);
  est.pop_back();
  EXPECT_THROW(fusion_errors(est, std::vector<bool>(9, true), ref, {}), std::invalid_argument);
  auto shifted = copy_of(ref);
  shifted[4].t_s += 0.001;
  EXPECT_THROW(fusion_errors(shifted, std::vector<bool>(10, true), ref, {}), std::invalid_argument);
  EXPECT_THROW(rest_jitter(shifted, std::vector<bool>(10, true), ref), std::invalid_argument);
  // Within the CSVs' rounding: accepted.
  auto rounded = copy_of(ref);
  rounded[4].t_s += 1e-7;
  EXPECT_NO_THROW(fusion_errors(rounded, std::vector<bool>(10, true), ref, {}));
}

// Outage figures: an estimate 2 mm off while the camera sees, 100 mm off in a 3 s gap, 7 mm
// off for the first second after the return: what each figure takes in.
TEST(FusionMetricsTest, OutageErrorsNearCameraMaxAndReturns) {
  const auto ref = moving_reference(1000);  // 0 .. 9.99 s
  auto est = copy_of(ref);
  const auto camera = frames(9.99, {{2.0, 5.0}});  // last frame before the gap at 1.9667 s
  const double gap_last = 59.0 / 30.0, gap_end = 5.0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = ref[i].t_s;
    double off_m = 0.002;
    if (t > gap_last && t < gap_end) off_m = 0.100;
    if (t >= gap_end && t < gap_end + 1.0) off_m = 0.007;
    est[i].p_W_M += Eigen::Vector3d(0.0, 0.0, off_m);
  }
  const std::vector<bool> valid(est.size(), true);
  const OutageErrors e = outage_errors(est, valid, ref, camera);
  // Near a camera frame: every row but those more than 1 s into the gap (2.97 .. 5 s).
  size_t near = 0;
  double sum2 = 0.0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = ref[i].t_s;
    if (t > gap_last + 1.0 && t < gap_end) continue;
    const double mm = (est[i].p_W_M - ref[i].p_W_M).norm() * 1e3;
    sum2 += mm * mm;
    ++near;
  }
  EXPECT_EQ(e.rows_near_camera, near);
  EXPECT_NEAR(e.position_rmse_near_camera_mm, std::sqrt(sum2 / static_cast<double>(near)), 1e-9);
  EXPECT_NEAR(e.max_position_error_mm, 100.0, 1e-9);
  EXPECT_NEAR(e.orientation_rmse_deg, 0.0, 1e-9);
  // One gap of ≥ 1 s: 0.5 s after its return the estimate is 7 mm off.
  ASSERT_EQ(e.after_return_mm.size(), 1u);
  EXPECT_NEAR(e.after_return_mm[0], 7.0, 1e-9);
  EXPECT_NEAR(e.median_after_return_mm, 7.0, 1e-9);
  EXPECT_NEAR(e.worst_after_return_mm, 7.0, 1e-9);
  // The camera stays after it (30 Hz throughout): a sustained return.
  ASSERT_EQ(e.after_sustained_return_mm.size(), 1u);
  EXPECT_NEAR(e.worst_after_sustained_return_mm, 7.0, 1e-9);
  // A return of one frame that leaves again for 0.4 s is not one.
  const auto brief = frames(9.99, {{2.0, 5.0}, {5.01, 5.4}});
  const OutageErrors b = outage_errors(est, valid, ref, brief);
  EXPECT_EQ(b.after_return_mm.size(), 1u);
  EXPECT_TRUE(b.after_sustained_return_mm.empty());
  EXPECT_TRUE(std::isnan(b.worst_after_sustained_return_mm));
  // No gap that long: no return, NaN.
  const OutageErrors none = outage_errors(est, valid, ref, camera, 1.0, 4.0);
  EXPECT_TRUE(none.after_return_mm.empty());
  EXPECT_TRUE(std::isnan(none.median_after_return_mm));
  EXPECT_THROW(outage_errors(est, valid, ref, camera, 0.0), std::invalid_argument);
}

TEST(FusionMetricsTest, RestJitterOfKnownNoise) {
  // 10 s still, then 10 s moving; the estimate alternates ±1 mm in x and ±0.5 deg about z. Rows
  // at 128 Hz (exact binary times) so that every 0.5 s window holds the same even count.
  constexpr double kDtExact = 1.0 / 128.0;
  std::vector<ReferenceRow> ref(2560);
  for (size_t i = 0; i < ref.size(); ++i) {
    const double t = kDtExact * static_cast<double>(i);
    ref[i].t_s = t;
    ref[i].has_ref = true;
    ref[i].p_W_M = Eigen::Vector3d(0.3, 0.1, i < 1280 ? 0.0 : 0.5 * (t - 10.0));
  }
  auto est = copy_of(ref);
  for (size_t i = 0; i < est.size(); ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    est[i].p_W_M.x() += sign * 0.001;
    est[i].q_W_M = Eigen::Quaterniond(
        Eigen::AngleAxisd(sign * 0.5 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()));
  }
  const std::vector<bool> valid(est.size(), true);
  const RestJitter jitter = rest_jitter(est, valid, ref, 0.5, 0.5);
  // 20 windows of 0.5 s at rest (the one straddling 10 s moves 25 mm/0.5 s: excluded).
  EXPECT_EQ(jitter.windows, 20u);
  EXPECT_NEAR(jitter.position_rms_mm, 1.0, 1e-6);
  EXPECT_NEAR(jitter.orientation_rms_deg, 0.5, 1e-6);

  // A rotating reference is not at rest either.
  auto turning = ref;
  for (size_t i = 0; i < turning.size(); ++i) {
    turning[i].q_W_M =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * turning[i].t_s, Eigen::Vector3d::UnitX()));
  }
  EXPECT_EQ(rest_jitter(est, valid, turning).windows, 0u);
  EXPECT_TRUE(std::isnan(rest_jitter(est, valid, turning).position_rms_mm));

  // An invalid row disqualifies its window only.
  std::vector<bool> one_invalid = valid;
  one_invalid[10] = false;
  EXPECT_EQ(rest_jitter(est, one_invalid, ref).windows, 19u);
}

TEST(FusionMetricsTest, ReferenceRowsNeedQuaternionAndPosition) {
  std::vector<imu::ImuCsvRow> rows(3);
  rows[0].t_s = 1.0;
  rows[0].has_ref = true;
  rows[0].has_ref_p = true;
  rows[0].ref_p_E_m = Eigen::Vector3d(1, 2, 3);
  rows[0].ref_q_E_I = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  rows[0].movement = true;
  rows[1] = rows[0];
  rows[1].t_s = 1.1;
  rows[1].has_ref = false;
  rows[1].movement = false;
  rows[2] = rows[0];
  rows[2].t_s = 1.2;
  rows[2].has_ref_p = false;
  const auto ref = reference_rows(rows);
  ASSERT_EQ(ref.size(), 3u);
  EXPECT_TRUE(ref[0].has_ref);
  EXPECT_TRUE(ref[0].scored);
  EXPECT_DOUBLE_EQ(ref[0].t_s, 1.0);
  EXPECT_EQ(ref[0].p_W_M, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(ref[0].q_W_M.isApprox(rows[0].ref_q_E_I));
  EXPECT_FALSE(ref[1].has_ref);
  EXPECT_FALSE(ref[1].scored);
  EXPECT_FALSE(ref[2].has_ref);
}

}  // namespace
}  // namespace cubexr::fusion
