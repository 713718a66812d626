// `cubexr render` in-process: images at the poses of a CSV where OpenCV finds the markers at
// the ground-truth corners, and errors naming file, line and column.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/commands.hpp"

namespace {

namespace fs = std::filesystem;
using cubexr::vision::CameraIntrinsics;
const std::string kCubeModel = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";

class RenderCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cubexr::vision::save_intrinsics(path("cam.yaml"), camera());
  }

  static CameraIntrinsics camera() { return CameraIntrinsics::ideal(640, 480, 600); }

  int run(const std::vector<std::string>& args, std::string* err = nullptr) {
    std::string ignored_out;  // the command's progress lines stay out of the test log
    return cubexr::testing::run_cli_command(cubexr::tools::register_render, "render", args, err,
                                            &ignored_out);
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_poses(const std::string& body) {
    std::ofstream out(path("poses.csv"));
    out << body;
    return path("poses.csv");
  }

  std::vector<std::string> args(const std::string& poses) {
    return {"--intrinsics", path("cam.yaml"), "--cube", kCubeModel, "--poses", poses,
            "--out", path("out"), "--noise", "1", "--blur", "0.5", "--seed", "3"};
  }

  cubexr::testing::TempDir tmp_{"cubexr_render_cli"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(RenderCliTest, WritesImagesWhereArucoFindsTheMarkers) {
  // Three faces, then one face-on.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitX()));
  std::ostringstream csv;
  csv << "image,px,py,pz,qw,qx,qy,qz\n";
  csv.precision(17);
  csv << "a.png,0.01,-0.01,0.35," << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << "\n";
  csv << "b.png, 0, 0, 0.5, 1, 0, 0, 0\n";
  ASSERT_EQ(run(args(write_poses(csv.str()))), 0);

  const cubexr::sim::CubeRenderer truth(cubexr::vision::CubeModel::default_model(), camera());
  std::vector<Eigen::Isometry3d> poses(2, Eigen::Isometry3d::Identity());
  poses[0].linear() = q.toRotationMatrix();
  poses[0].translation() = Eigen::Vector3d(0.01, -0.01, 0.35);
  poses[1].translation() = Eigen::Vector3d(0, 0, 0.5);
  const char* names[] = {"a.png", "b.png"};
  for (size_t i = 0; i < 2; ++i) {
    const cv::Mat image = cv::imread(path("out/") + names[i], cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << names[i];
    EXPECT_EQ(image.type(), CV_8UC1);
    EXPECT_EQ(image.size(), cv::Size(640, 480));
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(image, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50),
                             corners, ids);
    const auto visible = truth.visible_markers(poses[i]);
    EXPECT_EQ(ids.size(), visible.size()) << names[i];
    for (const auto& marker : visible) {
      const auto it = std::find(ids.begin(), ids.end(), marker.id);
      ASSERT_NE(it, ids.end()) << names[i] << " marker " << marker.id;
      const auto& c = corners[static_cast<size_t>(it - ids.begin())];
      for (size_t k = 0; k < 4; ++k) {
        // Stock corners (no refinement) are within about a pixel.
        EXPECT_LT(cv::norm(cv::Point2d(c[k]) - marker.corners_px[k]), 1.5) << names[i];
      }
    }
  }
}

TEST_F(RenderCliTest, MalformedRowsNameFileLineAndColumn) {
  std::string err;
  const std::string poses =
      write_poses("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0,0\nb.png,0,0,abc,1,0,0,0\n");
  EXPECT_EQ(run(args(poses), &err), 4);
  EXPECT_NE(err.find("poses.csv:3"), std::string::npos) << err;
  EXPECT_NE(err.find("column 'pz'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("out/a.png")));  // checked before anything is rendered

  write_poses("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0\n");
  EXPECT_EQ(run(args(poses), &err), 4);
  EXPECT_NE(err.find("poses.csv:2: expected 8 columns"), std::string::npos) << err;

  write_poses("image,x,y,z,qw,qx,qy,qz\n");
  EXPECT_EQ(run(args(poses), &err), 4);
  EXPECT_NE(err.find("poses.csv:1: expected the header"), std::string::npos) << err;

  write_poses("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,2,0,0,0\n");
  EXPECT_EQ(run(args(poses), &err), 4);
  EXPECT_NE(err.find("poses.csv:2: columns 'qw'..'qz': expected a unit quaternion"),
            std::string::npos)
      << err;

  write_poses("image,px,py,pz,qw,qx,qy,qz\n../a.jpg,0,0,0.5,1,0,0,0\n");
  EXPECT_EQ(run(args(poses), &err), 4);
  EXPECT_NE(err.find("column 'image'"), std::string::npos) << err;
}

TEST_F(RenderCliTest, BadInputFilesAreNamed) {
  const std::string poses = write_poses("image,px,py,pz,qw,qx,qy,qz\na.png,0,0,0.5,1,0,0,0\n");
  std::vector<std::string> a = args(poses);
  a[1] = path("nope.yaml");
  std::string err;
  EXPECT_EQ(run(a, &err), 4);
  EXPECT_NE(err.find("nope.yaml"), std::string::npos) << err;
  a = args(poses);
  a[3] = path("nope.json");
  EXPECT_EQ(run(a, &err), 4);
  EXPECT_NE(err.find("nope.json"), std::string::npos) << err;
  a = args(path("missing.csv"));
  EXPECT_EQ(run(a, &err), 4);
  EXPECT_NE(err.find("missing.csv"), std::string::npos) << err;
}

}  // namespace
