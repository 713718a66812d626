// The offline runner with a test double that records the order of its calls: causality (no
// frame before the IMU row at or after its arrival), one output row per IMU row, NaN rows.
#include "core/fusion/offline_fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cubexr::fusion {
namespace {

// Valid once it has a camera pose; its pose encodes what it has seen: p = (IMU samples, camera
// poses, newest IMU time in s).
class RecordingFusion : public PoseFusion {
 public:
  struct Event {
    bool camera = false;
    int64_t t_ns = 0;  // IMU: sample time; camera: arrival
    int64_t exposure_ns = 0;
    double px = 0.0;  // camera: identifies the row
  };

  std::string_view name() const override { return "recording"; }
  bool add_imu(const ImuSample& sample) override {
    events.push_back({false, sample.t_ns, 0, 0.0});
    ++stats_.imu_samples;
    newest_ns_ = sample.t_ns;
    has_mag_ = sample.has_mag;
    return true;
  }
  bool add_camera(const CameraPose& pose) override {
    events.push_back({true, pose.t_arrival_ns, pose.t_exposure_ns, pose.p_W_M.x()});
    ++stats_.camera_poses;
    ++stats_.camera_applied;
    return true;
  }
  FusedPose pose() const override {
    FusedPose p;
    p.t_ns = newest_ns_;
    p.valid = stats_.camera_applied > 0;
    p.p_W_M =
        Eigen::Vector3d(static_cast<double>(stats_.imu_samples),
                        static_cast<double>(stats_.camera_applied), ns_to_seconds(newest_ns_));
    p.q_W_M = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
    return p;
  }
  FusedPose predict(int64_t) const override { return pose(); }
  FusionStats stats() const override { return stats_; }
  void reset() override { stats_ = {}; }

  std::vector<Event> events;
  bool has_mag_ = false;

 private:
  FusionStats stats_;
  int64_t newest_ns_ = 0;
};

std::vector<imu::ImuCsvRow> imu_rows(size_t n, double t0 = 10.0, double dt = 0.01) {
  std::vector<imu::ImuCsvRow> rows(n);
  for (size_t i = 0; i < n; ++i) {
    rows[i].t_s = t0 + dt * static_cast<double>(i);
    rows[i].acc_m_s2 = Eigen::Vector3d(0, 0, 9.80665);
    rows[i].mag_uT = Eigen::Vector3d(20, 0, -40);
  }
  return rows;
}

CameraCsvRow frame(double t_s, double arrival_s, double id) {
  CameraCsvRow f;
  f.t_s = t_s;
  f.arrival_s = arrival_s;
  f.p_W_M = Eigen::Vector3d(id, 0, 0);
  return f;
}

TEST(OfflineFusionTest, FramesAreDeliveredCausallyInArrivalOrder) {
  const auto imu = imu_rows(100);  // 10.00 .. 10.99 s
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  // Out of arrival order in the file, two equal arrivals (file order must be kept), one arriving
  // exactly at an IMU row's time, one before the first IMU row, one after the last, one NaN.
  const std::vector<CameraCsvRow> camera = {frame(10.10, 10.155, 1), frame(10.12, 10.143, 2),
                                            frame(10.20, 10.30, 3),  frame(10.21, 10.30, 4),
                                            frame(9.90, 9.95, 5),    frame(10.50, 10.5, 6),
                                            frame(10.9, 11.5, 7),    frame(kNaN, 10.6, 8),
                                            frame(10.7, kNaN, 9),    frame(10.60, 10.643, 10)};
  RecordingFusion fusion;
  const OfflineFusionResult result = run_offline_fusion(fusion, imu, camera);

  // Every deliverable frame once, none of the undeliverable ones.
  std::vector<double> delivered;
  for (const auto& e : fusion.events) {
    if (e.camera) delivered.push_back(e.px);
  }
  EXPECT_EQ(delivered, (std::vector<double>{5, 2, 1, 3, 4, 6, 10}));
  EXPECT_EQ(result.camera_not_delivered, 3u);

  // Causality, as the header states it: a frame comes after every IMU row with t <= arrival and
  // right before the first IMU row with t > arrival.
  for (size_t k = 0; k < fusion.events.size(); ++k) {
    const auto& e = fusion.events[k];
    if (!e.camera) continue;
    for (size_t j = 0; j < k; ++j) {
      if (!fusion.events[j].camera) {
        EXPECT_LE(fusion.events[j].t_ns, e.t_ns) << "frame " << e.px;
      }
    }
    for (size_t j = k + 1; j < fusion.events.size(); ++j) {
      if (fusion.events[j].camera) continue;
      EXPECT_GT(fusion.events[j].t_ns, e.t_ns) << "frame " << e.px;
      break;
    }
    EXPECT_LE(e.exposure_ns, e.t_ns);
  }
  // Frames in arrival order overall.
  int64_t previous = INT64_MIN;
  for (const auto& e : fusion.events) {
    if (!e.camera) continue;
    EXPECT_GE(e.t_ns, previous);
    previous = e.t_ns;
  }
}

TEST(OfflineFusionTest, OneRowPerImuRowNanUntilValid) {
  const auto imu = imu_rows(50);
  // The first frame arrives exactly at row 20 (10.20 s): that row already uses it.
  const std::vector<CameraCsvRow> camera = {frame(10.16, 10.20, 1), frame(10.30, 10.345, 2)};
  RecordingFusion fusion;
  const OfflineFusionResult result = run_offline_fusion(fusion, imu, camera);
  ASSERT_EQ(result.poses.size(), imu.size());
  ASSERT_EQ(result.valid.size(), imu.size());
  for (size_t i = 0; i < imu.size(); ++i) {
    const PoseCsvRow& row = result.poses[i];
    EXPECT_DOUBLE_EQ(row.t_s, imu[i].t_s);
    if (i < 20) {
      EXPECT_FALSE(result.valid[i]) << i;
      EXPECT_TRUE(std::isnan(row.p_W_M.x()) && std::isnan(row.p_W_M.z())) << i;
      EXPECT_TRUE(std::isnan(row.q_W_M.w()) && std::isnan(row.q_W_M.z())) << i;
      continue;
    }
    ASSERT_TRUE(result.valid[i]) << i;
    // The double's pose after row i: i + 1 IMU samples, frames arrived by t_i.
    EXPECT_DOUBLE_EQ(row.p_W_M.x(), static_cast<double>(i + 1));
    EXPECT_DOUBLE_EQ(row.p_W_M.y(), i < 35 ? 1.0 : 2.0) << i;  // frame 2 arrives at 10.345 s
    EXPECT_NEAR(row.p_W_M.z(), imu[i].t_s, 1e-9);
    EXPECT_NEAR(row.q_W_M.z(), std::sin(0.05), 1e-12);
  }
  EXPECT_EQ(result.stats.imu_samples, 50u);
  EXPECT_EQ(result.stats.camera_poses, 2u);
  EXPECT_EQ(result.camera_not_delivered, 0u);
  EXPECT_TRUE(fusion.has_mag_);
}

TEST(OfflineFusionTest, ImuRowWithNanTimeIsNotGivenToTheFusion) {
  auto imu = imu_rows(10);
  imu[4].t_s = std::numeric_limits<double>::quiet_NaN();
  const std::vector<CameraCsvRow> camera = {frame(9.9, 9.95, 1)};
  RecordingFusion fusion;
  const OfflineFusionResult result = run_offline_fusion(fusion, imu, camera);
  ASSERT_EQ(result.poses.size(), 10u);
  EXPECT_FALSE(result.valid[4]);
  EXPECT_TRUE(std::isnan(result.poses[4].p_W_M.x()));
  EXPECT_TRUE(result.valid[3]);
  EXPECT_TRUE(result.valid[5]);
  EXPECT_EQ(result.stats.imu_samples, 9u);
  // A row without a magnetometer reading says so.
  auto no_mag = imu_rows(3);
  no_mag[2].mag_uT.x() = std::numeric_limits<double>::quiet_NaN();
  RecordingFusion second;
  run_offline_fusion(second, no_mag, {});
  EXPECT_FALSE(second.has_mag_);
}

TEST(OfflineFusionTest, NoCameraNoValidRow) {
  RecordingFusion fusion;
  const OfflineFusionResult result = run_offline_fusion(fusion, imu_rows(20), {});
  ASSERT_EQ(result.poses.size(), 20u);
  for (const bool v : result.valid) EXPECT_FALSE(v);
  const OfflineFusionResult empty = run_offline_fusion(fusion, {}, {frame(1, 1.1, 1)});
  EXPECT_TRUE(empty.poses.empty());
  EXPECT_EQ(empty.camera_not_delivered, 1u);
}

}  // namespace
}  // namespace cubexr::fusion
