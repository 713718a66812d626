// `cubexr detect` in-process on rendered images: the CSV format of issue 4, an unreadable image,
// and errors naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <random>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/in_hand_frames.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/commands.hpp"

namespace {

namespace fs = std::filesystem;
using cubexr::vision::CameraIntrinsics;
using cubexr::vision::CubeModel;

// A corner of the cube towards the camera (three faces), 0.5 m away.
Eigen::Isometry3d three_faces_at_half_a_metre() {
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, -1, 0).normalized()))
                       .toRotationMatrix();
  T_C_B.translation() = Eigen::Vector3d(0.02, -0.01, 0.5);
  return T_C_B;
}

cubexr::sim::RenderParams plain_render() {
  cubexr::sim::RenderParams rp;
  rp.blur_px = 0.6;
  rp.read_noise = 2.0 / 255.0;
  return rp;
}

class DetectCliTest : public ::testing::Test {
 protected:

  int run(const std::vector<std::string>& args, std::string* err = nullptr) {
    return cubexr::testing::run_cli_command(cubexr::tools::register_detect, "detect", args, err);
  }

  static std::vector<std::vector<std::string>> read_csv(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::vector<std::string>> rows;
    std::string line;
    while (std::getline(in, line)) {
      std::vector<std::string> fields;
      std::stringstream ss(line);
      std::string f;
      while (std::getline(ss, f, ',')) fields.push_back(f);
      if (!line.empty() && line.back() == ',') fields.emplace_back();
      rows.push_back(fields);
    }
    return rows;
  }

  const std::string manifest_ = CUBEXR_MANIFEST_DIR;
  cubexr::testing::TempDir tmp_{"cubexr_detect_cli"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(DetectCliTest, WritesOneRowPerImageWithThePose) {
  const CameraIntrinsics cam = cubexr::vision::load_intrinsics(manifest_ + "/camera-default.yaml");
  const cubexr::sim::CubeRenderer renderer(CubeModel::default_model(), cam);
  const Eigen::Isometry3d T_C_B = three_faces_at_half_a_metre();
  const cubexr::sim::RenderParams rp = plain_render();
  const std::string with_cube = (dir_ / "cube.png").string();
  ASSERT_TRUE(cv::imwrite(with_cube, renderer.render(T_C_B, rp)));
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.translation() = Eigen::Vector3d(30, 0, 1);
  const std::string without = (dir_ / "empty.png").string();
  ASSERT_TRUE(cv::imwrite(without, renderer.render(away, rp)));

  const std::string out = (dir_ / "poses.csv").string();
  std::string err;
  ASSERT_EQ(run({"--intrinsics", manifest_ + "/camera-default.yaml", "--cube",
                 manifest_ + "/cube-default.json", "--output", out, with_cube, without},
                &err),
            0)
      << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<std::string> header = {"image", "ok", "n_markers", "ids", "px", "py",
                                           "pz", "qw", "qx", "qy", "qz", "reproj_px"};
  EXPECT_EQ(rows[0], header);
  ASSERT_EQ(rows[1].size(), 12u);
  EXPECT_EQ(rows[1][0], with_cube);
  EXPECT_EQ(rows[1][1], "1");
  EXPECT_GE(std::stoi(rows[1][2]), 2);
  EXPECT_NE(rows[1][3].find(';'), std::string::npos);  // ids separated by ';'
  const Eigen::Vector3d p(std::stod(rows[1][4]), std::stod(rows[1][5]), std::stod(rows[1][6]));
  const Eigen::Quaterniond q(std::stod(rows[1][7]), std::stod(rows[1][8]), std::stod(rows[1][9]),
                             std::stod(rows[1][10]));
  EXPECT_LT((p - T_C_B.translation()).norm(), 1e-3);
  EXPECT_LT(q.angularDistance(Eigen::Quaterniond(T_C_B.linear())), 0.3 * std::numbers::pi / 180);
  ASSERT_EQ(rows[2].size(), 12u);
  EXPECT_EQ(rows[2][1], "0");
  for (size_t i = 4; i < 12; ++i) EXPECT_TRUE(rows[2][i].empty()) << i;
}

// A linear camera (issue 14): the default settings (linearisation gamma 2.2) give the pose
// because the edge bias is measured and removed; --gamma 1 as an override gives it too, with or
// without the correction; without the correction the wrong curve is millimetres off in depth.
TEST_F(DetectCliTest, AnyToneCurveWithDefaultsAndGammaAsAnOverride) {
  const CameraIntrinsics cam = cubexr::vision::load_intrinsics(manifest_ + "/camera-default.yaml");
  const cubexr::sim::CubeRenderer renderer(CubeModel::default_model(), cam);
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.linear() = (Eigen::AngleAxisd(1.3, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, -1, 0).normalized()))
                       .toRotationMatrix();
  T_C_B.translation() = Eigen::Vector3d(-0.01, 0.02, 0.5);
  cubexr::sim::RenderParams rp;
  rp.blur_px = 0.6;
  cubexr::sim::CameraPipelineParams linear_camera;
  linear_camera.tone = cubexr::sim::ToneCurve::linear();
  linear_camera.read_noise = 2.0 / 255.0;
  rp.camera = linear_camera;
  const std::string image = (dir_ / "linear.png").string();
  ASSERT_TRUE(cv::imwrite(image, renderer.render(T_C_B, rp)));

  const auto position_error_m = [&](const std::vector<std::string>& extra) {
    const std::string out = (dir_ / "poses.csv").string();
    std::vector<std::string> args = {"--intrinsics", manifest_ + "/camera-default.yaml",
                                     "--cube", manifest_ + "/cube-default.json", "--output", out};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back(image);
    std::string err;
    EXPECT_EQ(run(args, &err), 0) << err;
    const auto rows = read_csv(out);
    if (rows.size() != 2 || rows[1].size() != 12 || rows[1][1] != "1") return 1e9;
    const Eigen::Vector3d p(std::stod(rows[1][4]), std::stod(rows[1][5]), std::stod(rows[1][6]));
    return (p - T_C_B.translation()).norm();
  };
  EXPECT_LT(position_error_m({}), 0.5e-3);
  EXPECT_LT(position_error_m({"--gamma", "1"}), 0.5e-3);
  EXPECT_LT(position_error_m({"--gamma", "1", "--no-edge-bias"}), 0.5e-3);
  EXPECT_GT(position_error_m({"--no-edge-bias"}), 2e-3);
}

TEST_F(DetectCliTest, BadInputsAreNamed) {
  const std::string out = (dir_ / "poses.csv").string();
  std::string err;
  const std::string bad_cube = (dir_ / "cube.json").string();
  std::ofstream(bad_cube) << R"({"name": "x", "edge_m": -1})";
  EXPECT_EQ(run({"--intrinsics", manifest_ + "/camera-default.yaml", "--cube", bad_cube,
                 "--output", out, "x.png"},
                &err),
            4);
  EXPECT_NE(err.find("cube.json"), std::string::npos) << err;
  EXPECT_NE(err.find("edge_m"), std::string::npos) << err;

  EXPECT_EQ(run({"--intrinsics", (dir_ / "nope.yaml").string(), "--cube",
                 manifest_ + "/cube-default.json", "--output", out, "x.png"},
                &err),
            4);
  EXPECT_NE(err.find("nope.yaml"), std::string::npos) << err;

  // An unreadable image: its row says ok 0, the others are still written, exit code 1.
  const std::string missing = (dir_ / "missing.png").string();
  EXPECT_EQ(run({"--intrinsics", manifest_ + "/camera-default.yaml", "--cube",
                 manifest_ + "/cube-default.json", "--output", out, missing},
                &err),
            1);
  EXPECT_NE(err.find("missing.png"), std::string::npos) << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][1], "0");
}

// `cubexr detect` with a manifest camera ("camera-640x360") and the default cube.
int detect_with(const std::string& camera, const std::string& output,
                const std::vector<std::string>& images, std::string* err) {
  const std::string manifest = CUBEXR_MANIFEST_DIR;
  std::vector<std::string> args = {"--intrinsics", manifest + "/" + camera + ".yaml",
                                   "--cube",       manifest + "/cube-default.json",
                                   "--output",     output};
  args.insert(args.end(), images.begin(), images.end());
  return cubexr::testing::run_cli_command(cubexr::tools::register_detect, "detect", args, err);
}

// The PNG signature and one chunk: length, type, data, CRC-32 of type and data (big-endian).
std::string png_chunk(const std::string& type, const std::string& data) {
  const auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  uint32_t crc = 0xffffffffu;
  for (const unsigned char byte : type + data) {
    crc ^= byte;
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return be32(static_cast<uint32_t>(data.size())) + type + data + be32(~crc);
}

// A 40000 x 40000 8-bit grey PNG as far as its header goes (OpenCV checks the size from the
// header, before it decodes anything): what issue 19's 1.6 MB file is to cv::imread, in 70 bytes.
void write_oversized_png(const std::string& path) {
  const std::string ihdr{0, 0, '\x9c', '\x40', 0, 0, '\x9c', '\x40', 8, 0, 0, 0, 0};
  const std::string empty_zlib{'\x78', '\x9c', '\x03', 0, 0, 0, 0, 1};
  std::ofstream(path, std::ios::binary) << "\x89PNG\r\n\x1a\n" + png_chunk("IHDR", ihdr) +
                                               png_chunk("IDAT", empty_zlib) +
                                               png_chunk("IEND", "");
}

// Issue 19, bug 6: cv::imread threw, uncaught (rc 134).
TEST_F(DetectCliTest, OversizedImageIsNamedNotACrash) {
  const std::string huge = (dir_ / "huge.png").string();
  write_oversized_png(huge);
  const std::string out = (dir_ / "poses.csv").string();
  std::string err;
  EXPECT_EQ(detect_with("camera-default", out, {huge}, &err), 1);
  EXPECT_NE(err.find("huge.png: cannot decode the image (too large"), std::string::npos) << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][0], huge);
  EXPECT_EQ(rows[1][1], "0");
}

// An image of another resolution than the intrinsics' would give a wrong pose: refused, named.
TEST_F(DetectCliTest, ImageOfTheWrongSizeIsAnError) {
  const std::string small = (dir_ / "small.png").string();
  ASSERT_TRUE(cv::imwrite(small, cv::Mat(100, 120, CV_8UC1, cv::Scalar(128))));
  const std::string out = (dir_ / "poses.csv").string();
  std::string err;
  EXPECT_EQ(detect_with("camera-640x360", out, {small}, &err), 1);
  EXPECT_NE(err.find("small.png: 120x100"), std::string::npos) << err;
  EXPECT_NE(err.find("640x360"), std::string::npos) << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][1], "0");
}

// Issue 19, bug 9: a full disk went unnoticed (exit 0).
TEST_F(DetectCliTest, UnwritableOutputFails) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string blank = (dir_ / "blank.png").string();
  ASSERT_TRUE(cv::imwrite(blank, cv::Mat(360, 640, CV_8UC1, cv::Scalar(128))));
  std::string err;
  EXPECT_EQ(detect_with("camera-640x360", "/dev/full", {blank}, &err), 4);
  EXPECT_NE(err.find("/dev/full"), std::string::npos) << err;
}

// A folder stands for its images in name order (the README's "image folders").
TEST_F(DetectCliTest, FolderStandsForItsImages) {
  const fs::path folder = dir_ / "shots";
  fs::create_directories(folder);
  const cv::Mat blank(360, 640, CV_8UC1, cv::Scalar(128));
  ASSERT_TRUE(cv::imwrite((folder / "b.png").string(), blank));
  ASSERT_TRUE(cv::imwrite((folder / "a.jpg").string(), blank));
  std::ofstream(folder / "notes.txt") << "not an image\n";
  const std::string out = (dir_ / "poses.csv").string();
  std::string err;
  ASSERT_EQ(detect_with("camera-640x360", out, {folder.string()}, &err), 0) << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][0], (folder / "a.jpg").string());
  EXPECT_EQ(rows[2][0], (folder / "b.png").string());
  // An empty folder is an error naming it.
  fs::create_directories(dir_ / "none");
  EXPECT_EQ(detect_with("camera-640x360", out, {(dir_ / "none").string()}, &err), 4);
  EXPECT_NE(err.find("none"), std::string::npos) << err;
}

}  // namespace

namespace {

// --prior: the tracking mode on single images (issue 14). Two finger-wide bars across the cube
// defeat the frame-by-frame detection; with the predicted pose 10 mm / 3° off, the edge fit holds.
TEST_F(DetectCliTest, PriorRunsTheTrackingModeThroughFingers) {
  const CameraIntrinsics cam = cubexr::vision::load_intrinsics(manifest_ + "/camera-default.yaml");
  const CubeModel cube = CubeModel::default_model();
  const cubexr::sim::CubeRenderer renderer(cube, cam);
  std::mt19937_64 rng(14);
  const Eigen::Isometry3d T_C_B = three_faces_at_half_a_metre();
  const cubexr::sim::RenderParams rp = plain_render();
  cv::Mat image = renderer.render(T_C_B, rp);
  cubexr::test_support::FingerBarParams bars;
  bars.width_min_m = bars.width_max_m = 0.020;
  cubexr::test_support::draw_finger_bars(image, T_C_B, cam, cube.edge_m, rng, bars);
  const std::string held = (dir_ / "held.png").string();
  ASSERT_TRUE(cv::imwrite(held, image));
  const std::string unlisted = (dir_ / "unlisted.png").string();
  ASSERT_TRUE(cv::imwrite(unlisted, renderer.render(T_C_B, rp)));

  const Eigen::Isometry3d predicted =
      cubexr::test_support::perturbed(T_C_B, 0.010, 3.0 * std::numbers::pi / 180, rng);
  const Eigen::Quaterniond q_pred(predicted.linear());
  const std::string prior = (dir_ / "prior.csv").string();
  {
    std::ofstream f(prior);
    f << std::setprecision(12) << "image,px,py,pz,qw,qx,qy,qz\n"
      << "held.png," << predicted.translation().x() << "," << predicted.translation().y() << ","
      << predicted.translation().z() << "," << q_pred.w() << "," << q_pred.x() << ","
      << q_pred.y() << "," << q_pred.z() << "\n";
  }
  const std::vector<std::string> common = {"--intrinsics", manifest_ + "/camera-default.yaml",
                                           "--cube", manifest_ + "/cube-default.json"};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = common;
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  };
  std::string err;
  const std::string frame_by_frame = (dir_ / "fbf.csv").string();
  ASSERT_EQ(run(with({"--output", frame_by_frame, held}), &err), 0) << err;
  EXPECT_EQ(read_csv(frame_by_frame)[1][1], "0") << "the fingers should defeat frame by frame";

  const std::string out = (dir_ / "tracked.csv").string();
  ASSERT_EQ(run(with({"--prior", prior, "--output", out, held, unlisted}), &err), 0) << err;
  const auto rows = read_csv(out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].back(), "path");
  ASSERT_EQ(rows[1].size(), 13u);
  EXPECT_EQ(rows[1][1], "1");
  EXPECT_EQ(rows[1][12], "edge_fit");
  EXPECT_GE(std::stoi(rows[1][2]), 1);  // the markers whose edges were used
  const Eigen::Vector3d p(std::stod(rows[1][4]), std::stod(rows[1][5]), std::stod(rows[1][6]));
  const Eigen::Quaterniond q(std::stod(rows[1][7]), std::stod(rows[1][8]), std::stod(rows[1][9]),
                             std::stod(rows[1][10]));
  EXPECT_LT((p - T_C_B.translation()).norm(), 2e-3);
  EXPECT_LT(q.angularDistance(Eigen::Quaterniond(T_C_B.linear())), 1.0 * std::numbers::pi / 180);
  // An image without a row: frame by frame.
  EXPECT_EQ(rows[2][1], "1");
  EXPECT_EQ(rows[2][12], "full_frame");
}

TEST_F(DetectCliTest, MalformedPriorFileNamesFileLineAndColumn) {
  const std::string out = (dir_ / "poses.csv").string();
  const auto detect_with_prior = [&](const std::string& content, std::string* err) {
    const std::string prior = (dir_ / "prior.csv").string();
    std::ofstream(prior) << content;
    return run({"--intrinsics", manifest_ + "/camera-default.yaml", "--cube",
                manifest_ + "/cube-default.json", "--prior", prior, "--output", out, "x.png"},
               err);
  };
  std::string err;
  EXPECT_EQ(detect_with_prior("image,px,py\n", &err), 4);
  EXPECT_NE(err.find("prior.csv:1: expected the header 'image,px,py,pz,qw,qx,qy,qz'"),
            std::string::npos) << err;
  EXPECT_EQ(detect_with_prior("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0,0\n"
                              "b.png,0,0,0.5,1,abc,0,0\n", &err), 4);
  EXPECT_NE(err.find("--prior: "), std::string::npos) << err;
  EXPECT_NE(err.find("prior.csv:3: column 'qx': expected a finite number, got 'abc'"),
            std::string::npos) << err;
  EXPECT_EQ(detect_with_prior("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,2,0,0,0\n", &err), 4);
  EXPECT_NE(err.find("prior.csv:2: columns 'qw'..'qz': expected a unit quaternion"),
            std::string::npos) << err;
  EXPECT_EQ(detect_with_prior("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0\n", &err), 4);
  EXPECT_NE(err.find("prior.csv:2: expected 8 columns"), std::string::npos) << err;
  EXPECT_EQ(detect_with_prior("image,px,py,pz,qw,qx,qy,qz\nsub/a.png,0,0,0.5,1,0,0,0\n", &err), 4);
  EXPECT_NE(err.find("prior.csv:2: column 'image'"), std::string::npos) << err;
  EXPECT_EQ(detect_with_prior("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0,0\n"
                              "a.png,0,0,0.5,1,0,0,0\n", &err), 4);
  EXPECT_NE(err.find("prior.csv:3: column 'image': 'a.png' has a row already"), std::string::npos)
      << err;
}

}  // namespace
