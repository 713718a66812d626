// `cubexr fuse` and `cubexr camsim` in-process on small generated CSV files (and on a BROAD
// recording when ../shared is there).
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/fusion/fusion_metrics.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/imu_csv.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/commands.hpp"

namespace {

namespace fs = std::filesystem;
namespace fusion = cubexr::fusion;
constexpr double kG = 9.80665;
const Eigen::Vector3d kRestPosition(0.1, -0.2, 0.8);

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class FusionCliTest : public ::testing::Test {
 protected:
  // A BROAD-format recording at rest, z up (specific force +g on z), 200 Hz, `seconds` long from
  // t = 5 s, with its reference (identity, kRestPosition) and an extra column.
  std::string write_broad(double seconds, bool with_ref = true) {
    const std::string path = tmp_.file("broad.csv");
    std::ofstream out(path);
    out << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,extra";
    if (with_ref) out << ",ref_qw,ref_qx,ref_qy,ref_qz,ref_px,ref_py,ref_pz,movement";
    out << "\n";
    const int n = static_cast<int>(seconds * 200.0);
    for (int i = 0; i < n; ++i) {
      out << 5.0 + 0.005 * i << ",0,0,0,0,0," << kG << ",0,20,-40,7";
      if (with_ref) {
        out << ",1,0,0,0," << kRestPosition.x() << "," << kRestPosition.y() << ","
            << kRestPosition.z() << ",1";
      }
      out << "\n";
    }
    return path;
  }

  int fuse(const std::vector<std::string>& args, std::string* err, std::string* out = nullptr) {
    return cubexr::testing::run_cli_command(cubexr::tools::register_fuse, "fuse", args, err, out);
  }
  int camsim(const std::vector<std::string>& args, std::string* err) {
    return cubexr::testing::run_cli_command(cubexr::tools::register_camsim, "camsim", args, err);
  }

  cubexr::testing::TempDir tmp_{"cubexr_fusion_cli"};
};

TEST_F(FusionCliTest, CamsimWritesTheRequestedStream) {
  const std::string ref = write_broad(10.0);
  const std::string cam = tmp_.file("cam.csv");
  std::string err;
  ASSERT_EQ(
      camsim({"--reference", ref, "--out", cam, "--rate", "20", "--latency-ms", "35", "--drop", "0",
              "--occlude", "0", "--pos-mm", "1,3", "--rot-deg", "0.5", "--seed", "7"},
             &err),
      0)
      << err;
  const auto frames = fusion::read_camera_csv(cam);
  // 5.000 .. 14.995 s at 20 Hz: 200 frames.
  ASSERT_EQ(frames.size(), 200u);
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_NEAR(frames[k].t_s, 5.0 + 0.05 * static_cast<double>(k), 1e-6);
    EXPECT_NEAR(frames[k].arrival_s - frames[k].t_s, 0.035, 2e-6);
    EXPECT_LT((frames[k].p_W_M - kRestPosition).norm(), 0.02);  // 3 mm depth sigma: > 6 sigma
    EXPECT_LT(frames[k].q_W_M.angularDistance(Eigen::Quaterniond::Identity()), 0.05);
  }
  // Same seed, same file; another seed, another one.
  const std::string again = tmp_.file("again.csv");
  const std::string other = tmp_.file("other.csv");
  ASSERT_EQ(
      camsim({"--reference", ref, "--out", again, "--rate", "20", "--latency-ms", "35", "--drop",
              "0", "--occlude", "0", "--pos-mm", "1,3", "--rot-deg", "0.5", "--seed", "7"},
             &err),
      0);
  ASSERT_EQ(
      camsim({"--reference", ref, "--out", other, "--rate", "20", "--latency-ms", "35", "--drop",
              "0", "--occlude", "0", "--pos-mm", "1,3", "--rot-deg", "0.5", "--seed", "8"},
             &err),
      0);
  EXPECT_EQ(slurp(cam), slurp(again));
  EXPECT_NE(slurp(cam), slurp(other));
  // Defaults: 30 Hz, drops and occlusions (the first burst starts 7.5-12.5 s in: maybe absent
  // in 10 s, so only drops are certain to remove frames).
  ASSERT_EQ(camsim({"--reference", ref, "--out", cam}, &err), 0) << err;
  const auto defaults = fusion::read_camera_csv(cam);
  EXPECT_LT(defaults.size(), 300u);
  EXPECT_GT(defaults.size(), 200u);
  EXPECT_NEAR(defaults[0].arrival_s - defaults[0].t_s, 0.040, 2e-6);
}

// --exposure-ms: frames exposed while the body moves fast are lost, the limit is --max-smear-px.
TEST_F(FusionCliTest, CamsimExposureLosesFastFrames) {
  // 200 Hz: 2 s still, 2 s at 1 m/s along x (across the default depth axis y: 18 px in 10 ms at
  // 0.5 m and 900 px), 2 s still.
  const std::string ref = tmp_.file("moving.csv");
  {
    std::ofstream out(ref);
    out << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_qw,ref_qx,ref_qy,ref_qz,ref_px,ref_py,"
           "ref_pz,movement\n";
    for (int i = 0; i < 1200; ++i) {
      const double t = 0.005 * i;
      const double x = std::clamp(t - 2.0, 0.0, 2.0);
      out << t << ",0,0,0,0,0," << kG << ",0,20,-40,1,0,0,0," << x << ",0,0,1\n";
    }
  }
  const std::string cam = tmp_.file("cam.csv");
  const auto frames_between = [&](double from, double to) {
    size_t n = 0;
    for (const auto& f : fusion::read_camera_csv(cam)) n += f.t_s > from && f.t_s < to ? 1 : 0;
    return n;
  };
  std::string err;
  const std::vector<std::string> clean = {"--reference", ref, "--out", cam, "--drop", "0",
                                          "--occlude", "0"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = clean;
    args.insert(args.end(), extra.begin(), extra.end());
    return camsim(args, &err);
  };
  ASSERT_EQ(with({"--exposure-ms", "10"}), 0) << err;
  EXPECT_EQ(frames_between(2.01, 3.99), 0u);
  EXPECT_GT(frames_between(0.0, 1.99), 55u);
  EXPECT_GT(frames_between(4.01, 6.0), 55u);
  ASSERT_EQ(with({"--exposure-ms", "10", "--max-smear-px", "20"}), 0) << err;
  EXPECT_GT(frames_between(2.01, 3.99), 55u);
  // Farther away the smear is smaller: 9 px at 1 m.
  ASSERT_EQ(with({"--exposure-ms", "10", "--distance-m", "1"}), 0) << err;
  EXPECT_GT(frames_between(2.01, 3.99), 55u);
  EXPECT_NE(with({"--exposure-ms", "-1"}), 0);
  EXPECT_NE(with({"--exposure-ms", "10", "--max-smear-px", "0"}), 0);
}

TEST_F(FusionCliTest, CamsimBadInputIsNamed) {
  const std::string ref = write_broad(1.0);
  const std::string cam = tmp_.file("cam.csv");
  std::string err;
  EXPECT_EQ(camsim({"--reference", ref, "--out", cam, "--pos-mm", "2"}, &err), 4);
  EXPECT_NE(err.find("--pos-mm"), std::string::npos) << err;
  EXPECT_EQ(camsim({"--reference", ref, "--out", cam, "--occlude", "1.2,x"}, &err), 4);
  EXPECT_NE(err.find("--occlude"), std::string::npos) << err;
  EXPECT_EQ(camsim({"--reference", ref, "--out", cam, "--depth-axis", "0,0,0"}, &err), 4);
  EXPECT_NE(err.find("depth_axis"), std::string::npos) << err;
  EXPECT_EQ(camsim({"--reference", tmp_.file("absent.csv"), "--out", cam}, &err), 4);
  EXPECT_NE(err.find("absent.csv"), std::string::npos) << err;
  EXPECT_EQ(camsim({"--reference", ref, "--out", tmp_.file("no/dir/cam.csv")}, &err), 4);
  EXPECT_NE(err.find("--out"), std::string::npos) << err;
  EXPECT_NE(camsim({"--reference", ref, "--out", cam, "--rate", "0"}, &err), 0);
  // No reference columns: no frame can be made.
  const std::string bare = write_broad(1.0, false);
  EXPECT_EQ(camsim({"--reference", bare, "--out", cam}, &err), 1);
  EXPECT_NE(err.find("reference"), std::string::npos) << err;
}

// A cube at rest seen by the camera: every mode is invalid before the first frame arrives, then
// holds the camera's pose; one output row per IMU row.
TEST_F(FusionCliTest, FuseOneRowPerImuRowNanBeforeValid) {
  const std::string imu = write_broad(4.0);
  const std::string cam = tmp_.file("cam.csv");
  std::string err;
  ASSERT_EQ(camsim({"--reference", imu, "--out", cam, "--drop", "0", "--occlude", "0", "--pos-mm",
                    "0.5,1", "--rot-deg", "0.2"},
                   &err),
            0)
      << err;
  const double first_arrival = fusion::read_camera_csv(cam).front().arrival_s;
  for (const std::string& mode : fusion::fusion_mode_names()) {
    const std::string out = tmp_.file("out_" + mode + ".csv");
    std::string stdout_text;
    ASSERT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out, "--mode", mode, "--stats"},
                   &err, &stdout_text),
              0)
        << mode << ": " << err;
    std::ifstream in(out);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "t_s,px,py,pz,qw,qx,qy,qz");
    const auto rows = fusion::read_pose_csv(out);
    ASSERT_EQ(rows.size(), 800u) << mode;
    size_t valid = 0;
    double sum_sq = 0.0;
    size_t settled = 0;
    for (const auto& row : rows) {
      const bool nan = std::isnan(row.p_W_M.x());
      EXPECT_EQ(nan, std::isnan(row.q_W_M.w())) << mode << " " << row.t_s;
      if (row.t_s < first_arrival - 1e-6) {
        EXPECT_TRUE(nan) << mode << " " << row.t_s;
        continue;
      }
      if (nan) continue;
      ++valid;
      if (row.t_s > first_arrival + 1.0) {
        // Camera noise 0.5/1 mm per frame: the modes smooth it differently (the seed's method
        // follows each frame more closely), so the bound is on the RMS, with a loose per-row one.
        const double e = (row.p_W_M - kRestPosition).norm();
        sum_sq += e * e;
        ++settled;
        EXPECT_LT(e, 0.010) << mode << " " << row.t_s;
        EXPECT_LT(row.q_W_M.angularDistance(Eigen::Quaterniond::Identity()), 0.02)
            << mode << " " << row.t_s;
      }
    }
    EXPECT_GT(valid, 600u) << mode;
    ASSERT_GT(settled, 0u) << mode;
    EXPECT_LT(std::sqrt(sum_sq / static_cast<double>(settled)), 0.003) << mode;
    // --stats: one JSON object on stdout with the counters.
    EXPECT_NE(stdout_text.find("\"imu_samples\":800"), std::string::npos) << stdout_text;
    EXPECT_NE(stdout_text.find("\"camera_poses\":"), std::string::npos) << stdout_text;
    EXPECT_NE(stdout_text.find("\"mode\":\"" + mode + "\""), std::string::npos) << stdout_text;
  }
  // Default mode and a known lever arm.
  ASSERT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", tmp_.file("d.csv"), "--lever-arm",
                  "0.01,0,0.02"},
                 &err),
            0)
      << err;
  EXPECT_EQ(fusion::read_pose_csv(tmp_.file("d.csv")).size(), 800u);
}

TEST_F(FusionCliTest, FuseBadInputIsNamed) {
  const std::string imu = write_broad(1.0);
  const std::string cam = tmp_.file("cam.csv");
  const std::string out = tmp_.file("out.csv");
  std::string err;
  std::ofstream(cam) << "t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n5.1,5.14,0,0,0,1,0,0,0\n"
                        "5.2,5.24,0,0,oops,1,0,0,0\n";
  EXPECT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out}, &err), 4);
  EXPECT_NE(err.find(cam + ":3:"), std::string::npos) << err;
  EXPECT_NE(err.find("'pz'"), std::string::npos) << err;
  std::ofstream(cam) << "t_s,arrival_s,px,py,pz,qw,qx,qy\n";
  EXPECT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out}, &err), 4);
  EXPECT_NE(err.find("'qz'"), std::string::npos) << err;
  std::ofstream(cam) << "t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n";
  EXPECT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out, "--lever-arm", "0.1,0.2"}, &err),
            4);
  EXPECT_NE(err.find("--lever-arm"), std::string::npos) << err;
  EXPECT_EQ(fuse({"--imu", tmp_.file("none.csv"), "--camera", cam, "--output", out}, &err), 4);
  EXPECT_NE(err.find("none.csv"), std::string::npos) << err;
  EXPECT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", tmp_.file("x/y/out.csv")}, &err), 4);
  EXPECT_NE(err.find("--output"), std::string::npos) << err;
  EXPECT_NE(fuse({"--imu", imu, "--camera", cam, "--output", out, "--mode", "bogus"}, &err), 0);
  // An IMU file with a header only: no samples.
  std::ofstream(tmp_.file("empty.csv"))
      << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
  EXPECT_EQ(fuse({"--imu", tmp_.file("empty.csv"), "--camera", cam, "--output", out}, &err), 1);
  // No camera frame at all: every row NaN, still one per IMU row.
  ASSERT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out}, &err), 0) << err;
  const auto rows = fusion::read_pose_csv(out);
  ASSERT_EQ(rows.size(), 200u);
  for (const auto& row : rows) EXPECT_TRUE(std::isnan(row.p_W_M.x()));
}

// Issue 19: camera poses that never meet the IMU recording (another clock) gave an all-NaN
// output and exit 0. Now a warning naming both files and exit 1; the output is still written.
TEST_F(FusionCliTest, FuseWithoutOverlapWarnsAndFails) {
  const std::string imu = write_broad(1.0);  // t_s 5 .. 6
  const std::string cam = tmp_.file("cam.csv");
  std::ofstream(cam) << "t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n100.0,100.04,0,0,0,1,0,0,0\n"
                        "100.1,100.14,0,0,0,1,0,0,0\n";
  const std::string out = tmp_.file("out.csv");
  std::string err;
  EXPECT_EQ(fuse({"--imu", imu, "--camera", cam, "--output", out}, &err), 1);
  EXPECT_NE(err.find("warning"), std::string::npos) << err;
  EXPECT_NE(err.find("cam.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("broad.csv"), std::string::npos) << err;
  EXPECT_EQ(fusion::read_pose_csv(out).size(), 200u);
}

// The whole pipeline on a real recording: camsim from the optical reference, then fuse; the
// ESKF must track the reference.
TEST_F(FusionCliTest, BroadCamsimThenFuse) {
  const fs::path file = fs::path(CUBEXR_BROAD_DIR) / "02_undisturbed_slow_rotation_B.csv";
  if (!fs::exists(file)) GTEST_SKIP() << file << " absent (no ../shared)";
  const std::string cam = tmp_.file("cam.csv");
  const std::string out = tmp_.file("out.csv");
  std::string err;
  ASSERT_EQ(camsim({"--reference", file.string(), "--out", cam, "--seed", "3"}, &err), 0) << err;
  ASSERT_EQ(fuse({"--imu", file.string(), "--camera", cam, "--output", out}, &err), 0) << err;
  const auto imu = cubexr::imu::read_imu_csv(file.string());
  const auto rows = fusion::read_pose_csv(out);
  ASSERT_EQ(rows.size(), imu.size());
  std::vector<bool> valid;
  valid.reserve(rows.size());
  for (const auto& row : rows) valid.push_back(!std::isnan(row.p_W_M.x()));
  const auto errors =
      fusion::fusion_errors(rows, valid, fusion::reference_rows(imu), fusion::read_camera_csv(cam));
  ASSERT_GT(errors.rows_scored, imu.size() / 4);
  EXPECT_LT(errors.rows_invalid, errors.rows_scored / 100 + 1);
  // Camera noise alone is 0.7 deg and 2/8 mm per frame; a working fusion does no worse than
  // a few times that, occlusions included.
  EXPECT_LT(errors.orientation_rmse_deg, 3.0);
  EXPECT_LT(errors.position_rmse_mm, 30.0);
  RecordProperty("orientation_rmse_deg", std::to_string(errors.orientation_rmse_deg));
  RecordProperty("position_rmse_mm", std::to_string(errors.position_rmse_mm));
  std::cerr << "BROAD 02 eskf: orientation RMSE " << errors.orientation_rmse_deg
            << " deg, position RMSE " << errors.position_rmse_mm << " mm, occlusion median 0.5 s "
            << errors.median_after_0_5s_mm << " mm, 1 s " << errors.median_after_1s_mm << " mm\n";
}

}  // namespace
