// The session files (core/tracker/session_format.hpp): every row reads back as the very numbers
// written, session.json round-trips its configuration snapshot, and malformed files are errors
// naming the file, the line or key, and the expectation.
#include "core/tracker/session_format.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>

namespace cubexr::tracker {
namespace {

namespace fs = std::filesystem;
using testing::HasSubstr;

class SessionFormat : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cubexr_session_format_" + std::to_string(::getpid()) + "_" +
            testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const char* name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  template <typename Fn>
  std::string error_of(Fn fn) {
    try {
      fn();
    } catch (const SessionFormatError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path dir_;
  std::mt19937_64 rng_{7};
  double random() { return std::uniform_real_distribution<double>(-100.0, 100.0)(rng_); }
};

TEST_F(SessionFormat, ImuRowsReadBackBitForBit) {
  std::string text = std::string(imu_csv_header()) + "\n";
  std::vector<protocol::ImuSample> written;
  for (int k = 0; k < 50; ++k) {
    protocol::ImuSample s;
    s.host_time_ns = 40'000'123'456'789 + k * 1'000'017;
    s.device_time_us = 123456789 + k * 1000;
    for (int i = 0; i < 3; ++i) {
      s.gyr_rad_s[i] = random() * 1e-3;
      s.acc_m_s2[i] = random() / 3.0;
      s.mag_uT[i] = random() * std::numbers::pi;
    }
    s.mag_valid = k % 10 == 0;
    s.temp_valid = k % 2 == 0;
    s.temp_c = 25.0 + random() * 1e-2;
    s.saturated = k == 7;
    written.push_back(s);
    append_imu_row(text, s);
  }
  const std::vector<protocol::ImuSample> read = read_imu_records(write("imu.csv", text));
  ASSERT_EQ(read.size(), written.size());
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].host_time_ns, written[k].host_time_ns);
    EXPECT_EQ(read[k].device_time_us, written[k].device_time_us);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(read[k].gyr_rad_s[i], written[k].gyr_rad_s[i]);
      EXPECT_EQ(read[k].acc_m_s2[i], written[k].acc_m_s2[i]);
      EXPECT_EQ(read[k].mag_uT[i], written[k].mag_uT[i]);
    }
    EXPECT_EQ(read[k].temp_c, written[k].temp_c);
    EXPECT_EQ(read[k].mag_valid, written[k].mag_valid);
    EXPECT_EQ(read[k].temp_valid, written[k].temp_valid);
    EXPECT_EQ(read[k].saturated, written[k].saturated);
  }
  // t_s repeats host_ns exactly, in seconds with nine decimals.
  EXPECT_THAT(text, HasSubstr("\n40000.123456789,40000123456789,"));
}

TEST_F(SessionFormat, ForceDetectionLinkAndTruthRowsReadBack) {
  std::string force = std::string(force_csv_header()) + "\n";
  ForceRecord f;
  f.sample.host_time_ns = 5'000'000'001;
  f.sample.device_time_us = 77;
  f.sample.channel = 2;
  f.sample.volts = 1.2345678901234567;
  f.sample.adc = 1023;
  f.after_imu = 12;
  append_force_row(force, f);
  const auto forces = read_force_records(write("force.csv", force));
  ASSERT_EQ(forces.size(), 1u);
  EXPECT_EQ(forces[0].sample.channel, 2);
  EXPECT_EQ(forces[0].sample.volts, f.sample.volts);
  EXPECT_EQ(forces[0].sample.adc, 1023);
  EXPECT_EQ(forces[0].after_imu, 12u);

  std::string det = std::string(detections_csv_header()) + "\n";
  DetectionRecord d;
  d.observation.frame_index = 41;
  d.observation.t_exposure_ns = 5'000'000'000;
  d.observation.t_arrival_ns = 5'040'000'000;
  d.observation.ok = true;
  d.observation.q_C_B = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  d.observation.p_C_B = Eigen::Vector3d(0.01, -0.02, 0.5);
  d.observation.has_covariance = true;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
  d.observation.covariance = A * A.transpose() * 1e-6;
  d.observation.tracking_mode = true;
  d.after_imu = 5000;
  append_detection_row(det, d);
  DetectionRecord missed;
  missed.observation.frame_index = 42;
  missed.observation.ok = false;
  missed.after_imu = 5033;
  append_detection_row(det, missed);
  const auto dets = read_detection_records(write("detections.csv", det));
  ASSERT_EQ(dets.size(), 2u);
  EXPECT_EQ(dets[0].observation.frame_index, 41u);
  EXPECT_TRUE(dets[0].observation.ok);
  EXPECT_EQ(dets[0].observation.q_C_B.coeffs(), d.observation.q_C_B.coeffs());
  EXPECT_EQ(dets[0].observation.p_C_B, d.observation.p_C_B);
  EXPECT_EQ(dets[0].observation.covariance, d.observation.covariance);
  EXPECT_TRUE(dets[0].observation.tracking_mode);
  EXPECT_FALSE(dets[1].observation.ok);
  EXPECT_FALSE(dets[1].observation.has_covariance);
  EXPECT_EQ(dets[1].after_imu, 5033u);

  std::string link = std::string(link_csv_header()) + "\n";
  append_link_row(link, LinkRecord{9'000'000'000, protocol::LinkState::kLost, 70});
  const auto links = read_link_records(write("link.csv", link));
  ASSERT_EQ(links.size(), 1u);
  EXPECT_EQ(links[0].link, protocol::LinkState::kLost);
  EXPECT_EQ(links[0].t_ns, 9'000'000'000);

  std::string truth = std::string(truth_csv_header()) + "\n";
  TruthRecord t;
  t.t_ns = 1234;
  t.T_W_B.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.T_W_B.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  t.T_C_B = t.T_W_B.inverse();
  t.channel_force_n = {1.0, 2.0, 3.5};
  t.grip_force_n = 6.5;
  append_truth_row(truth, t);
  const auto truths = read_truth_records(write("truth.csv", truth));
  ASSERT_EQ(truths.size(), 1u);
  EXPECT_TRUE(truths[0].T_W_B.isApprox(t.T_W_B, 1e-14));
  EXPECT_TRUE(truths[0].T_C_B.isApprox(t.T_C_B, 1e-14));
  EXPECT_EQ(truths[0].grip_force_n, 6.5);
}

TEST_F(SessionFormat, MalformedRowsNameTheFileLineAndColumn) {
  std::string text = std::string(force_csv_header()) + "\n";
  text += "1.0,1000000000,0,1,0.5,100,0\n";
  text += "1.1,1100000000,0,7,0.5,100,1\n";  // channel 7
  const fs::path p = write("force.csv", text);
  const std::string e = error_of([&] { read_force_records(p); });
  EXPECT_THAT(e, HasSubstr("force.csv:3"));
  EXPECT_THAT(e, HasSubstr("'channel'"));

  const fs::path q = write("imu.csv", "t_s,host_ns,gyr_x\n1,2,3\n");
  EXPECT_THAT(error_of([&] { read_imu_records(q); }), HasSubstr("no column 'device_us'"));

  const fs::path r = write("link.csv", std::string(link_csv_header()) + "\n1,1,flying,0\n");
  EXPECT_THAT(error_of([&] { read_link_records(r); }), HasSubstr("'flying' is not a link state"));

  const fs::path s = write("detections.csv", std::string(detections_csv_header()) + "\n1,2,3\n");
  EXPECT_THAT(error_of([&] { read_detection_records(s); }), HasSubstr("detections.csv:2: expected"));
}

TEST_F(SessionFormat, SessionJsonRoundTripsTheConfigurationSnapshot) {
  SessionInfo info;
  info.source = "simulation";
  info.has_device = true;
  info.device.id = "02cbe0000001";
  info.device.name = "cubexr-sim";
  info.device.firmware = "0.1.0";
  info.device.hello.supply_mv = 3300;
  info.device.hello.divider_ohm = 10000;
  info.device.hello.imu_rate_hz = 1000;
  info.device_after_imu = 3;
  imu::ImuCalibration calibration;
  calibration.device_id = "02cbe0000001";
  calibration.has_gyro = true;
  calibration.gyro_bias_rad_s = Eigen::Vector3d(0.01, -0.02, 1.0 / 3.0);
  info.calibration = calibration;
  info.tracker.fusion_mode = "seed";
  info.tracker.inertial_limit_s = 1.5;
  info.tracker.grip.full_scale_n = 25.0;
  info.has_camera = true;
  info.camera_source = "synthetic";
  info.intrinsics = vision::CameraIntrinsics::ideal(640, 480, 500.0);
  info.has_frames = true;
  SessionSimulation sim;
  sim.motion = "slow";
  sim.seed = 9;
  sim.grip = "squeeze";
  sim.T_C_W.translation() = Eigen::Vector3d(0.0, 0.1, 0.6);
  info.simulation = sim;
  info.counts.imu = 6000;
  info.counts.dropped_frames = 2;
  info.duration_s = 6.0;
  info.incomplete = "stopped by a write error: imu.csv: cannot write: No space left on device";
  write_session_info(dir_, info);

  const SessionInfo read = read_session_info(dir_);
  EXPECT_EQ(read.source, "simulation");
  EXPECT_EQ(read.device.id, "02cbe0000001");
  EXPECT_EQ(read.device.hello.supply_mv, 3300);
  EXPECT_EQ(read.device.hello.divider_ohm, 10000u);
  EXPECT_EQ(read.device_after_imu, 3u);
  ASSERT_TRUE(read.calibration.has_value());
  EXPECT_EQ(read.calibration->gyro_bias_rad_s, calibration.gyro_bias_rad_s);
  EXPECT_EQ(read.tracker.fusion_mode, "seed");
  EXPECT_EQ(read.tracker.inertial_limit_s, 1.5);
  EXPECT_EQ(read.tracker.grip.full_scale_n, 25.0);
  ASSERT_TRUE(read.intrinsics.has_value());
  EXPECT_EQ(read.intrinsics->width, 640);
  EXPECT_EQ(read.intrinsics->fx(), 500.0);
  EXPECT_TRUE(read.has_frames);
  ASSERT_TRUE(read.simulation.has_value());
  EXPECT_EQ(read.simulation->seed, 9u);
  EXPECT_TRUE(read.simulation->T_C_W.isApprox(sim.T_C_W, 1e-15));
  EXPECT_EQ(read.counts.imu, 6000u);
  EXPECT_EQ(read.counts.dropped_frames, 2u);
  EXPECT_EQ(read.model.edge_m, info.model.edge_m);
  EXPECT_EQ(read.incomplete, info.incomplete);
}

TEST_F(SessionFormat, SessionJsonThatCannotBeWrittenLeavesThePreviousOne) {
  SessionInfo info;
  info.counts.imu = 10;
  write_session_info(dir_, info);
  const std::string previous = [&] {
    std::ifstream in(dir_ / "session.json");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  // The rewrite goes beside it first: there, a full device.
  fs::create_symlink("/dev/full", dir_ / "session.json.partial");
  info.counts.imu = 20;
  EXPECT_THAT(error_of([&] { write_session_json(dir_, info); }),
              HasSubstr("session.json: cannot write: No space left on device"));
  EXPECT_EQ(read_session_info(dir_).counts.imu, 10u);
  std::ifstream in(dir_ / "session.json");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), previous);
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir_ / "session.json.partial")));
}

TEST_F(SessionFormat, BadSessionJsonNamesTheKey) {
  write("session.json", R"({"format": "cubexr-session", "version": 1, "source": "device", "colour": 3})");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("key 'colour'"));
  write("session.json", R"({"format": "cubexr-session", "version": 2, "source": "device"})");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("key 'version'"));
  write("session.json",
        R"({"format": "cubexr-session", "version": 1, "source": "device", "tracker": {"inertial_limit_s": "long"}})");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("inertial_limit_s"));
  write("session.json", R"({"format": "cubexr-session", "version": 1, "source": "device",
                            "device": {"id": "02cbe0000001", "supply_mv": 70000}})");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("key 'device.supply_mv'"));
  write("session.json", "{ not json");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("not valid JSON"));
  fs::remove(dir_ / "session.json");
  EXPECT_THAT(error_of([&] { read_session_info(dir_); }), HasSubstr("session.json: cannot read"));
}

}  // namespace
}  // namespace cubexr::tracker
