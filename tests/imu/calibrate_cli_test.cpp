// `cubexr calibrate` in-process: live against a simulated cube (figure8), and from recordings.
#include <gtest/gtest.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "core/imu/calibration_store.hpp"
#include "core/imu/mag_calibration.hpp"
#include "core/protocol/device_id.hpp"
#include "core/sim/imu_error_model.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/scoped_env.hpp"

namespace cubexr::tools {
void register_calibrate(CLI::App& app);
}

namespace cubexr::imu {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = std::numbers::pi / 180.0;

class CalibrateCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("cubexr_calibrate_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static int run(std::vector<std::string> args) {
    CLI::App app("cubexr");
    tools::register_calibrate(app);
    args.insert(args.begin(), "calibrate");
    std::vector<const char*> argv{"cubexr"};
    for (const std::string& a : args) argv.push_back(a.c_str());
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& e) {
      return e.get_exit_code();
    }
    return 0;
  }

  std::filesystem::path dir_;
};

// A simulated cube at 200 Hz on a free port, its id unique to this process.
fwhost::SimulatedDeviceParams simulated_cube(const std::string& motion, uint64_t seed,
                                             uint64_t id_suffix) {
  fwhost::SimulatedDeviceParams params;
  params.device_id =
      0x020000000000ull | (static_cast<uint64_t>(getpid() & 0xFFFFFF) << 8) | id_suffix;
  params.port = 0;
  params.cube.motion = motion;
  params.cube.seed = seed;
  params.imu_rate_hz = 200;
  return params;
}

TEST_F(CalibrateCliTest, MagAgainstSimulatedFigure8) {
  const fwhost::SimulatedDeviceParams params = simulated_cube("figure8", 3, 0x31);
  fwhost::SimulatedDevice device(params);
  const std::string id = protocol::format_device_id(params.device_id);
  const std::filesystem::path out = dir_ / "cube.json";
  const sim::ImuErrorModel::Constants& truth =
      device.cube().imu_simulator().errors().constants();
  {
    // An accelerometer calibrated before (the alignment needs it): the simulator's own constants.
    ImuCalibration existing;
    existing.has_accel = true;
    existing.accel_bias_m_s2 = truth.acc_bias_m_s2;
    existing.accel_correction = truth.acc_matrix().inverse();
    save_calibration(out, existing);
  }
  device.start();
  const int code = run({"mag", "--device", id, "--target", "127.0.0.1:" + std::to_string(device.port()),
                        "--only-targets", "--seconds", "25", "--out", out.string()});
  device.stop();
  ASSERT_EQ(code, 0);
  const ImuCalibration cal = load_calibration(out);
  ASSERT_TRUE(cal.has_mag);
  EXPECT_EQ(cal.device_id, id);
  EXPECT_TRUE(cal.has_accel);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "cube-mag.png"));
  // The residual is below the simulated distortion's, and the hard iron is recovered.
  EXPECT_LT(cal.mag_residual_uT, 1.0);
  EXPECT_LT((cal.mag_hard_iron_uT - truth.mag_hard_iron_uT).norm(), 1.0);
  // No misalignment is simulated: the estimate stays near identity.
  EXPECT_LT(Eigen::AngleAxisd(cal.mag_alignment_R_I_M).angle(), 2.0 * kDeg);
}

// Writes a CSV recording of the simulated sensor errors for a scripted sequence.
void write_csv(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& gyr,
               const std::vector<Eigen::Vector3d>& acc, double rate_hz) {
  std::ofstream out(path);
  out << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
  char line[512];
  for (std::size_t i = 0; i < gyr.size(); ++i) {
    std::snprintf(line, sizeof line, "%.6f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,20,0,-40\n",
                  static_cast<double>(i) / rate_hz, gyr[i].x(), gyr[i].y(), gyr[i].z(), acc[i].x(),
                  acc[i].y(), acc[i].z());
    out << line;
  }
}

TEST_F(CalibrateCliTest, GyroFromRecording) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 12);
  std::vector<Eigen::Vector3d> gyr, acc;
  Eigen::Vector3d bias_sum = Eigen::Vector3d::Zero();
  const double rate_hz = 1000.0;
  for (int i = 0; i < static_cast<int>(12 * rate_hz); ++i) {
    const auto o = model.apply_imu(i / rate_hz, Eigen::Vector3d(0, 0, kG), Eigen::Vector3d::Zero());
    gyr.push_back(o.gyr_rad_s);
    acc.push_back(o.acc_m_s2);
    bias_sum += model.gyro_bias_rad_s();
  }
  write_csv(dir_ / "rest.csv", gyr, acc, rate_hz);
  const std::filesystem::path out = dir_ / "dev.json";
  const std::filesystem::path plot = dir_ / "allan.png";
  ASSERT_EQ(run({"gyro", "--input", (dir_ / "rest.csv").string(), "--out", out.string(), "--plot",
                 plot.string()}),
            0);
  const ImuCalibration cal = load_calibration(out);
  ASSERT_TRUE(cal.has_gyro);
  const Eigen::Vector3d truth = bias_sum / static_cast<double>(gyr.size());
  EXPECT_LT((cal.gyro_bias_rad_s - truth).cwiseAbs().maxCoeff(), 0.01 * kDeg);
  EXPECT_TRUE(std::filesystem::exists(plot));
  EXPECT_GT(std::filesystem::file_size(plot), 1000u);
}

TEST_F(CalibrateCliTest, AccelFromRecordingKeepsOtherSections) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 13);
  std::vector<Eigen::Vector3d> gyr, acc;
  const double rate_hz = 100.0;
  const Eigen::Vector3d ups[6] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  int i = 0;
  for (const Eigen::Vector3d& up : ups) {
    for (int k = 0; k < 100; ++k, ++i) {  // turning
      const auto o = model.apply_imu(i / rate_hz, kG * up + Eigen::Vector3d(0.8, 0.5, 0),
                                     Eigen::Vector3d(1.0, 0.7, -0.4));
      gyr.push_back(o.gyr_rad_s);
      acc.push_back(o.acc_m_s2);
    }
    for (int k = 0; k < 400; ++k, ++i) {  // at rest
      const auto o = model.apply_imu(i / rate_hz, kG * up, Eigen::Vector3d::Zero());
      gyr.push_back(o.gyr_rad_s);
      acc.push_back(o.acc_m_s2);
    }
  }
  write_csv(dir_ / "six.csv", gyr, acc, rate_hz);
  const std::filesystem::path out = dir_ / "dev.json";
  {
    ImuCalibration existing;
    existing.has_gyro = true;
    existing.gyro_bias_rad_s = {0.1, 0.2, 0.3};
    save_calibration(out, existing);
  }
  ASSERT_EQ(run({"accel", "--input", (dir_ / "six.csv").string(), "--out", out.string()}), 0);
  const ImuCalibration cal = load_calibration(out);
  ASSERT_TRUE(cal.has_accel);
  EXPECT_TRUE(cal.has_gyro);
  EXPECT_EQ(cal.gyro_bias_rad_s, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_LT((cal.accel_bias_m_s2 - model.acc_bias_m_s2()).cwiseAbs().maxCoeff(), 0.002 * kG);
}

TEST_F(CalibrateCliTest, BadArgumentsAndBadFiles) {
  EXPECT_NE(run({"compass"}), 0);
  // Neither --device nor --out.
  std::ofstream(dir_ / "x.csv") << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n0,0,0,0,0,0,9.8,1,2,3\n";
  EXPECT_EQ(run({"gyro", "--input", (dir_ / "x.csv").string()}), 4);
  // A broken existing calibration file is not overwritten.
  std::ofstream(dir_ / "bad.json") << R"({"version": 1, "gyro": {"bias": [0, 0, 0]}})";
  EXPECT_EQ(run({"gyro", "--input", (dir_ / "x.csv").string(), "--out", (dir_ / "bad.json").string()}), 4);
  // Too little data to calibrate.
  EXPECT_EQ(run({"mag", "--input", (dir_ / "x.csv").string(), "--out", (dir_ / "ok.json").string()}), 1);
}

// Issue 19, bug 4: with a fresh XDG_DATA_HOME the plot was written into devices/ before that
// folder existed, and nothing was saved.
TEST_F(CalibrateCliTest, GyroLiveSavesForANewUser) {
  const fwhost::SimulatedDeviceParams params = simulated_cube("rest", 4, 0x32);
  fwhost::SimulatedDevice device(params);
  const std::string id = protocol::format_device_id(params.device_id);
  const std::filesystem::path data_home = dir_ / "fresh-data-home";  // does not exist yet
  const test::EnvVar xdg("XDG_DATA_HOME", data_home.c_str());
  device.start();
  const int code =
      run({"gyro", "--device", id, "--target", "127.0.0.1:" + std::to_string(device.port()),
           "--only-targets", "--seconds", "3"});
  device.stop();
  ASSERT_EQ(code, 0);
  const std::filesystem::path devices = data_home / "cubexr" / "devices";
  const ImuCalibration cal = load_calibration(devices / (id + ".json"));
  EXPECT_TRUE(cal.has_gyro);
  EXPECT_EQ(cal.device_id, id);
  EXPECT_GT(std::filesystem::file_size(devices / (id + "-gyro.png")), 1000u);
}

// Issue 19, bug 5: the first 2000 rows of BROAD trial 02 (1.6 deg of rotation) passed as a
// magnetometer calibration: "coverage 100 %", field 1.15 uT (the trial's is 44.7 uT), rc 0.
TEST_F(CalibrateCliTest, MagRefusesANearlyStillRecording) {
  const std::filesystem::path trial =
      std::filesystem::path(CUBEXR_BROAD_DIR) / "02_undisturbed_slow_rotation_B.csv";
  if (!std::filesystem::exists(trial)) GTEST_SKIP() << trial << " absent (no ../shared)";
  const std::filesystem::path head = dir_ / "head.csv";
  {
    std::ifstream in(trial);
    std::ofstream out(head);
    std::string line;
    for (int i = 0; i < 2001 && std::getline(in, line); ++i) out << line << "\n";
  }
  const std::filesystem::path out = dir_ / "m.json";
  std::string err;
  EXPECT_EQ(cubexr::testing::run_cli_command(
                tools::register_calibrate, "calibrate",
                {"mag", "--input", head.string(), "--out", out.string()}, &err),
            1);
  EXPECT_NE(err.find("outside the Earth's"), std::string::npos) << err;
  EXPECT_NE(err.find("every direction"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(out));  // nothing saved
}

// Issue 19, bug 9: `--out /dev/full` hung reading the device as an existing calibration.
TEST_F(CalibrateCliTest, OutThatIsNotARegularFileIsRefused) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  std::ofstream(dir_ / "x.csv")
      << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n0,0,0,0,0,0,9.8,1,2,3\n";
  std::string err;
  EXPECT_EQ(cubexr::testing::run_cli_command(
                tools::register_calibrate, "calibrate",
                {"mag", "--input", (dir_ / "x.csv").string(), "--out", "/dev/full"}, &err),
            4);
  EXPECT_NE(err.find("/dev/full: not a regular file"), std::string::npos) << err;
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/full"));
}

}  // namespace
}  // namespace cubexr::imu
