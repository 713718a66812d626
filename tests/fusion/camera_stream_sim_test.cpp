// The simulated camera stream: determinism, rate, latency, noise statistics, drops, occlusion
// bursts, no frame without a reference.
#include "core/fusion/camera_stream_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/imu/imu_csv.hpp"

namespace cubexr::fusion {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
const Eigen::Vector3d kVelocity(0.05, -0.02, 0.01);                        // m/s
const Eigen::Vector3d kTurnAxis = Eigen::Vector3d(1, 2, -1).normalized();  // 0.3 rad/s about it

// Constant linear and angular velocity, so lerp and slerp between rows are exact and the true
// pose at any frame time is known in closed form.
Eigen::Vector3d true_p(double t) {
  return Eigen::Vector3d(0.2, 0.1, 1.0) + kVelocity * t;
}
Eigen::Quaterniond true_q(double t) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, kTurnAxis)) *
         Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
}

// Rows at 100 Hz from t0 for `seconds`.
std::vector<ReferenceRow> linear_reference(double seconds, double t0 = 3.0) {
  std::vector<ReferenceRow> ref;
  const auto n = static_cast<size_t>(seconds * 100.0) + 1;
  for (size_t i = 0; i < n; ++i) {
    ReferenceRow r;
    r.t_s = t0 + 0.01 * static_cast<double>(i);
    r.has_ref = true;
    r.p_W_M = true_p(r.t_s);
    r.q_W_M = true_q(r.t_s);
    ref.push_back(r);
  }
  return ref;
}

CameraStreamParams clean_params() {
  CameraStreamParams p;
  p.drop_probability = 0.0;
  p.occlusion_duration_s = 0.0;
  return p;
}

TEST(CameraStreamSimTest, DeterministicForASeed) {
  const auto ref = linear_reference(60.0);
  CameraStreamParams p;  // defaults: noise, drops, occlusions
  p.seed = 42;
  const auto a = simulate_camera_stream(ref, p);
  const auto b = simulate_camera_stream(ref, p);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000u);
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t_s, b[i].t_s);
    ASSERT_EQ(a[i].arrival_s, b[i].arrival_s);
    ASSERT_EQ(a[i].p_W_M, b[i].p_W_M);
    ASSERT_EQ(a[i].q_W_M.coeffs(), b[i].q_W_M.coeffs());
  }
  p.seed = 43;
  const auto c = simulate_camera_stream(ref, p);
  bool differs = c.size() != a.size();
  for (size_t i = 0; i < std::min(a.size(), c.size()) && !differs; ++i) {
    differs = a[i].p_W_M != c[i].p_W_M;
  }
  EXPECT_TRUE(differs);
}

TEST(CameraStreamSimTest, RateAndLatency) {
  const auto ref = linear_reference(20.0);
  CameraStreamParams p = clean_params();
  p.rate_hz = 25.0;
  p.latency_s = 0.055;
  const auto frames = simulate_camera_stream(ref, p);
  // t0 = 3 s, last row 23 s: frames at 3 + k/25 for k = 0..500.
  ASSERT_EQ(frames.size(), 501u);
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_NEAR(frames[k].t_s, 3.0 + static_cast<double>(k) / 25.0, 1e-9);
    EXPECT_NEAR(frames[k].arrival_s - frames[k].t_s, 0.055, 1e-12);
  }
  // Jitter: uniform in [latency, latency + jitter].
  p.latency_jitter_s = 0.010;
  const auto jittered = simulate_camera_stream(ref, p);
  double sum = 0.0, lo = 1.0, hi = 0.0;
  for (const auto& f : jittered) {
    const double d = f.arrival_s - f.t_s;
    sum += d;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  EXPECT_GE(lo, 0.055);
  EXPECT_LE(hi, 0.065);
  EXPECT_NEAR(sum / static_cast<double>(jittered.size()), 0.060, 0.0006);  // 3.5 sigma of 501
  EXPECT_GT(hi - lo, 0.009);
}

TEST(CameraStreamSimTest, NoiseStatistics) {
  const auto ref = linear_reference(600.0);  // 18 001 frames at 30 Hz
  CameraStreamParams p = clean_params();
  p.rotation_sigma_deg = 0.7;
  p.position_sigma_lateral_m = 0.002;
  p.position_sigma_depth_m = 0.008;
  p.depth_axis_W = Eigen::Vector3d(1, 1, 0);  // not normalised on purpose
  const auto frames = simulate_camera_stream(ref, p);
  ASSERT_EQ(frames.size(), 18001u);
  const Eigen::Vector3d depth = Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Vector3d lateral_z = Eigen::Vector3d::UnitZ();  // across the depth axis
  const Eigen::Vector3d lateral_xy = depth.cross(lateral_z);
  Eigen::Vector3d rot_sum = Eigen::Vector3d::Zero(), rot_sq = Eigen::Vector3d::Zero();
  double depth_sum = 0.0, depth_sq = 0.0, lat1_sq = 0.0, lat2_sq = 0.0, cross = 0.0;
  for (const auto& f : frames) {
    // Rotation noise on the left, in W: q = exp(dθ) q_true.
    const Eigen::AngleAxisd e(f.q_W_M * true_q(f.t_s).conjugate());
    const Eigen::Vector3d d_theta = e.angle() * e.axis();
    rot_sum += d_theta;
    rot_sq += d_theta.cwiseAbs2();
    const Eigen::Vector3d dp = f.p_W_M - true_p(f.t_s);
    const double dd = dp.dot(depth), l1 = dp.dot(lateral_z), l2 = dp.dot(lateral_xy);
    depth_sum += dd;
    depth_sq += dd * dd;
    lat1_sq += l1 * l1;
    lat2_sq += l2 * l2;
    cross += dd * l1;
    EXPECT_NEAR(f.q_W_M.norm(), 1.0, 1e-12);
  }
  const auto n = static_cast<double>(frames.size());
  // A sample sigma from 18 000 draws is within ±1.6 % (3 sigma: 3/sqrt(2n)); margins 4 %.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(rot_sq[i] / n) / kDegToRad, 0.7, 0.7 * 0.04) << "axis " << i;
    EXPECT_NEAR(rot_sum[i] / n / kDegToRad, 0.0, 0.7 * 0.03) << "axis " << i;
  }
  EXPECT_NEAR(std::sqrt(depth_sq / n), 0.008, 0.008 * 0.04);
  EXPECT_NEAR(depth_sum / n, 0.0, 0.008 * 0.03);
  EXPECT_NEAR(std::sqrt(lat1_sq / n), 0.002, 0.002 * 0.04);
  EXPECT_NEAR(std::sqrt(lat2_sq / n), 0.002, 0.002 * 0.04);
  // Depth and lateral noise are independent.
  EXPECT_NEAR(cross / n / (0.008 * 0.002), 0.0, 0.03);

  // Zero sigmas: the interpolated reference itself.
  p.rotation_sigma_deg = 0.0;
  p.position_sigma_lateral_m = 0.0;
  p.position_sigma_depth_m = 0.0;
  const auto exact = simulate_camera_stream(linear_reference(5.0), p);
  for (const auto& f : exact) {
    EXPECT_LT((f.p_W_M - true_p(f.t_s)).norm(), 1e-12);
    EXPECT_LT(f.q_W_M.angularDistance(true_q(f.t_s)), 1e-9);
  }
}

TEST(CameraStreamSimTest, DropFraction) {
  const auto ref = linear_reference(600.0);
  CameraStreamParams p = clean_params();
  p.drop_probability = 0.2;
  const auto frames = simulate_camera_stream(ref, p);
  // 18 001 slots, kept with probability 0.8: sigma of the fraction 0.003; margin 0.012.
  const double kept = static_cast<double>(frames.size()) / 18001.0;
  EXPECT_NEAR(kept, 0.8, 0.012);
  p.drop_probability = 1.0;
  EXPECT_TRUE(simulate_camera_stream(ref, p).empty());
}

TEST(CameraStreamSimTest, OcclusionBurstsAreAboutTheirDuration) {
  const auto ref = linear_reference(300.0);
  CameraStreamParams p = clean_params();
  p.occlusion_duration_s = 1.2;
  p.occlusion_period_s = 10.0;
  const auto frames = simulate_camera_stream(ref, p);
  const double period = 1.0 / p.rate_hz;
  std::vector<double> gap_starts;
  for (size_t i = 1; i < frames.size(); ++i) {
    const double gap = frames[i].t_s - frames[i - 1].t_s;
    if (gap < 1.5 * period) {
      EXPECT_NEAR(gap, period, 1e-9);
      continue;
    }
    // Frames stop during [start, start + 1.2): the exposure gap is 1.2 s rounded to frames.
    EXPECT_GE(gap, 1.2 - period + 1e-9) << "at " << frames[i - 1].t_s;
    EXPECT_LE(gap, 1.2 + period + 1e-9) << "at " << frames[i - 1].t_s;
    gap_starts.push_back(frames[i - 1].t_s);
  }
  // 300 s with a burst every 7.5-12.5 s (the first one an interval after the start).
  EXPECT_GE(gap_starts.size(), 300u / 13u);
  EXPECT_LE(gap_starts.size(), 300u / 7u);
  ASSERT_FALSE(gap_starts.empty());
  EXPECT_GE(gap_starts.front() - 3.0, 7.5 - period - 1e-9);
  for (size_t i = 1; i < gap_starts.size(); ++i) {
    const double interval = gap_starts[i] - gap_starts[i - 1];
    EXPECT_GE(interval, 7.5 - period - 1e-9);
    EXPECT_LE(interval, 12.5 + period + 1e-9);
  }
}

TEST(CameraStreamSimTest, NoFrameWithoutReference) {
  auto ref = linear_reference(30.0);
  // Markers lost for 0.5 s twice, and for single rows every 0.73 s.
  for (size_t i = 0; i < ref.size(); ++i) {
    const double t = ref[i].t_s;
    if ((t > 8.0 && t < 8.5) || (t > 20.0 && t < 20.5) || i % 73 == 0) ref[i].has_ref = false;
  }
  CameraStreamParams p = clean_params();
  p.rate_hz = 60.0;
  const auto frames = simulate_camera_stream(ref, p);
  ASSERT_GT(frames.size(), 1000u);
  for (const auto& f : frames) {
    // The rows bracketing the frame both have a reference.
    size_t i = 0;
    while (i + 1 < ref.size() && ref[i + 1].t_s <= f.t_s) ++i;
    EXPECT_TRUE(ref[i].has_ref) << f.t_s;
    if (i + 1 < ref.size()) {
      EXPECT_TRUE(ref[i + 1].has_ref) << f.t_s;
    }
    EXPECT_FALSE(f.t_s > 7.999 && f.t_s < 8.499) << f.t_s;  // rows (8, 8.5) lost
  }
  // Without those losses the stream is complete: the losses removed frames.
  EXPECT_LT(frames.size(), simulate_camera_stream(linear_reference(30.0), p).size());
}

TEST(CameraStreamSimTest, RejectsBadParamsAndReference) {
  const auto ref = linear_reference(1.0);
  const auto with = [&](auto change) {
    CameraStreamParams p;
    change(p);
    return p;
  };
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.rate_hz = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.rate_hz = std::nan(""); })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.latency_s = -0.01; })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.rotation_sigma_deg = -1; })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.drop_probability = 1.5; })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.occlusion_period_s = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(
      simulate_camera_stream(ref, with([](auto& p) { p.depth_axis_W = Eigen::Vector3d::Zero(); })),
      std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) { p.exposure_s = -0.01; })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) {
                 p.exposure_s = 0.01;
                 p.max_smear_px = 0.0;
               })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) {
                 p.exposure_s = 0.01;
                 p.focal_px = std::nan("");
               })),
               std::invalid_argument);
  EXPECT_THROW(simulate_camera_stream(ref, with([](auto& p) {
                 p.exposure_s = 0.01;
                 p.camera_distance_m = -0.5;
               })),
               std::invalid_argument);
  EXPECT_NO_THROW(simulate_camera_stream(ref, with([](auto& p) { p.latency_s = 0.0; })));
  auto unordered = ref;
  std::swap(unordered[3].t_s, unordered[4].t_s);
  EXPECT_THROW(simulate_camera_stream(unordered, CameraStreamParams{}), std::invalid_argument);
  EXPECT_TRUE(simulate_camera_stream({}, CameraStreamParams{}).empty());
}

// A body translating across the optical axis at `speed_m_s` along x, then turning at `rate_rad_s`
// about z; 1 kHz rows, `seconds` of each.
std::vector<ReferenceRow> translate_then_turn(double speed_m_s, double rate_rad_s,
                                              double seconds) {
  std::vector<ReferenceRow> ref;
  const auto n = static_cast<size_t>(seconds * 1000.0);
  for (size_t i = 0; i < 2 * n; ++i) {
    ReferenceRow r;
    r.t_s = 0.001 * static_cast<double>(i);
    r.has_ref = true;
    const double t_move = std::min(r.t_s, seconds);
    const double t_turn = std::max(0.0, r.t_s - seconds);
    r.p_W_M = Eigen::Vector3d(speed_m_s * t_move, 0.5, 0.0);
    r.q_W_M = Eigen::Quaterniond(Eigen::AngleAxisd(rate_rad_s * t_turn, Eigen::Vector3d::UnitZ()));
    ref.push_back(r);
  }
  return ref;
}

TEST(CameraStreamSimTest, SmearFromTranslationAndRotation) {
  CameraStreamParams p = clean_params();
  p.exposure_s = 0.010;
  // 0.5 m/s across the optical axis (y): 5 mm in 10 ms, at 0.5 m and 900 px: 9 px.
  const auto ref = translate_then_turn(0.5, 10.0, 2.0);
  EXPECT_NEAR(exposure_smear_px(ref, 1.0, p), 9.0, 1e-6);
  // 10 rad/s: 0.1 rad in 10 ms at the 52 mm extent: 5.2 mm, 9.36 px.
  EXPECT_NEAR(exposure_smear_px(ref, 3.0, p), 900.0 / 0.5 * 0.052 * 0.1, 1e-6);
  // Along the optical axis a translation only scales the image: r/Z of the lateral smear.
  p.depth_axis_W = Eigen::Vector3d::UnitX();
  EXPECT_NEAR(exposure_smear_px(ref, 1.0, p), 9.0 * 0.052 / 0.5, 1e-6);
  // No exposure, no smear; a reference row lost at the centre, none either.
  p.exposure_s = 0.0;
  EXPECT_EQ(exposure_smear_px(ref, 1.0, p), 0.0);
  p.exposure_s = 0.010;
  auto holed = ref;
  holed[1000].has_ref = false;
  EXPECT_EQ(exposure_smear_px(holed, 1.0, p), 0.0);
  // The smear doubles with the exposure.
  p.depth_axis_W = Eigen::Vector3d::UnitY();
  p.exposure_s = 0.020;
  EXPECT_NEAR(exposure_smear_px(ref, 1.0, p), 18.0, 1e-6);
}

TEST(CameraStreamSimTest, FramesSmearedBeyondTheLimitAreLost) {
  CameraStreamParams p = clean_params();
  p.rotation_sigma_deg = 0.0;
  p.position_sigma_lateral_m = 0.0;
  p.position_sigma_depth_m = 0.0;
  // 1 m/s: 18 px, lost; then 5 rad/s: 4.7 px, kept.
  const auto ref = translate_then_turn(1.0, 5.0, 3.0);
  const auto clean = simulate_camera_stream(ref, p);
  p.exposure_s = 0.010;
  const auto blurred = simulate_camera_stream(ref, p);
  // The first frame's exposure starts before the reference: half of it is seen (9 px), kept.
  size_t moving = 0, turning = 0;
  for (const auto& f : blurred) {
    if (f.t_s > 0.006) (f.t_s < 3.0 - 0.006 ? moving : turning) += 1;
  }
  EXPECT_EQ(moving, 0u);
  size_t clean_turning = 0;
  for (const auto& f : clean) clean_turning += f.t_s >= 3.0 - 0.006 ? 1 : 0;
  EXPECT_EQ(turning, clean_turning);
  // A higher limit keeps them; a shorter exposure too.
  p.max_smear_px = 20.0;
  EXPECT_EQ(simulate_camera_stream(ref, p).size(), clean.size());
  p.max_smear_px = 12.0;
  p.exposure_s = 0.005;  // 9 px
  EXPECT_EQ(simulate_camera_stream(ref, p).size(), clean.size());
}

TEST(CameraStreamSimTest, NoiseGrowsWithTheSmear) {
  // 0.5 m/s for 300 s: 9 px every frame, the sigmas × 1.9 with the default growth.
  const double speed = 0.5;
  std::vector<ReferenceRow> ref;
  for (size_t i = 0; i <= 30000; ++i) {
    ReferenceRow r;
    r.t_s = 0.01 * static_cast<double>(i);
    r.has_ref = true;
    r.p_W_M = Eigen::Vector3d(speed * r.t_s, 0.5, 0.0);
    ref.push_back(r);
  }
  CameraStreamParams p = clean_params();
  p.exposure_s = 0.010;
  const auto frames = simulate_camera_stream(ref, p);
  ASSERT_GT(frames.size(), 8000u);
  double lateral_sq = 0.0, depth_sq = 0.0, rot_sq = 0.0;
  for (const auto& f : frames) {
    const Eigen::Vector3d dp = f.p_W_M - Eigen::Vector3d(speed * f.t_s, 0.5, 0.0);
    lateral_sq += dp.x() * dp.x() + dp.z() * dp.z();
    depth_sq += dp.y() * dp.y();
    const double angle = f.q_W_M.angularDistance(Eigen::Quaterniond::Identity());
    rot_sq += angle * angle;
  }
  const auto n = static_cast<double>(frames.size());
  const double scale = 1.0 + 0.1 * 9.0;
  // ~9000 frames: sample sigmas within ±2.3 % (3 sigma); margins 5 %.
  EXPECT_NEAR(std::sqrt(lateral_sq / (2.0 * n)), 0.002 * scale, 0.002 * scale * 0.05);
  EXPECT_NEAR(std::sqrt(depth_sq / n), 0.008 * scale, 0.008 * scale * 0.05);
  EXPECT_NEAR(std::sqrt(rot_sq / (3.0 * n)) / kDegToRad, 0.7 * scale, 0.7 * scale * 0.05);
}

// A real recording: frames only where the optical reference exists, at the default rate.
TEST(CameraStreamSimTest, BroadRecording) {
  const std::filesystem::path file =
      std::filesystem::path(CUBEXR_BROAD_DIR) / "11_undisturbed_slow_translation_B.csv";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " absent (no ../shared)";
  const auto rows = imu::read_imu_csv(file.string());
  const auto ref = reference_rows(rows);
  size_t with_ref = 0;
  for (const auto& r : ref) with_ref += r.has_ref ? 1 : 0;
  ASSERT_GT(with_ref, ref.size() / 2);
  const auto frames = simulate_camera_stream(ref, CameraStreamParams{});
  const double duration = ref.back().t_s - ref.front().t_s;
  // Up to 30 Hz, fewer for drops (5 %), occlusions (12 %) and lost markers.
  EXPECT_LT(static_cast<double>(frames.size()), 30.0 * duration + 1.0);
  EXPECT_GT(
      static_cast<double>(frames.size()),
      0.5 * 30.0 * duration * static_cast<double>(with_ref) / static_cast<double>(ref.size()));
  size_t i = 0;
  for (const auto& f : frames) {
    while (i + 1 < ref.size() && ref[i + 1].t_s <= f.t_s) ++i;
    ASSERT_TRUE(ref[i].has_ref && (i + 1 == ref.size() || ref[i + 1].has_ref)) << f.t_s;
    // Within noise of the reference (8 mm depth sigma: 6 sigma).
    EXPECT_LT((f.p_W_M - ref[i].p_W_M).norm(), 0.05) << f.t_s;
  }
}

}  // namespace
}  // namespace cubexr::fusion
