// Camera model: YAML round trip, errors naming file and key, projection and (un)distortion.
#include "core/vision/camera_model.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/temp_dir.hpp"

namespace cubexr::vision {
namespace {

namespace fs = std::filesystem;

class CameraModelTest : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string error_of(const std::string& path) {
    try {
      load_intrinsics(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no error)";
  }
  cubexr::testing::TempDir tmp_{"cubexr_camera_model"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(CameraModelTest, DefaultManifestIsTheConventionsCamera) {
  const CameraIntrinsics c = load_intrinsics((std::filesystem::path(CUBEXR_MANIFEST_DIR) / "camera-default.yaml").string());
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.height, 720);
  EXPECT_DOUBLE_EQ(c.fx(), 900);
  EXPECT_DOUBLE_EQ(c.fy(), 900);
  EXPECT_DOUBLE_EQ(c.cx(), 640);
  EXPECT_DOUBLE_EQ(c.cy(), 360);
  EXPECT_FALSE(c.has_distortion());
}

TEST_F(CameraModelTest, SaveLoadRoundTrip) {
  CameraIntrinsics c = CameraIntrinsics::ideal(640, 480, 500);
  c.distortion = cv::Vec<double, 5>(-0.2, 0.05, 0.001, -0.002, 0.0);
  const std::string path = (dir_ / "cam.yaml").string();
  save_intrinsics(path, c, 0.12);
  const CameraIntrinsics r = load_intrinsics(path);
  EXPECT_EQ(r.width, 640);
  EXPECT_EQ(r.height, 480);
  EXPECT_LT(cv::norm(r.camera_matrix - c.camera_matrix), 1e-12);
  EXPECT_LT(cv::norm(r.distortion - c.distortion), 1e-12);
}

TEST_F(CameraModelTest, ErrorsNameFileAndKey) {
  EXPECT_NE(error_of((dir_ / "missing.yaml").string()).find("missing.yaml"), std::string::npos);
  const std::string no_header = write("noheader.yaml", "image_width: 1280\n");
  EXPECT_NE(error_of(no_header).find("noheader.yaml"), std::string::npos);
  const std::string no_matrix =
      write("nomatrix.yaml", "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\n");
  const std::string e = error_of(no_matrix);
  EXPECT_NE(e.find("nomatrix.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;
  const std::string bad_width = write("w.yaml", "%YAML:1.0\n---\nimage_width: -3\nimage_height: 720\n");
  EXPECT_NE(error_of(bad_width).find("image_width"), std::string::npos);
}

TEST_F(CameraModelTest, ProjectAndDistortionInverse) {
  CameraIntrinsics c = CameraIntrinsics::ideal(1280, 720, 900);
  std::vector<cv::Point2d> px;
  project_points(c, {cv::Point3d(0.1, -0.05, 0.5)}, px);
  ASSERT_EQ(px.size(), 1u);
  EXPECT_NEAR(px[0].x, 640 + 900 * 0.2, 1e-9);
  EXPECT_NEAR(px[0].y, 360 - 900 * 0.1, 1e-9);

  c.distortion = cv::Vec<double, 5>(-0.25, 0.08, 0.0005, -0.0005, 0.0);
  const std::vector<cv::Point2d> ideal = {{100, 80}, {640, 360}, {1200, 700}, {300, 600}};
  std::vector<cv::Point2d> distorted, back;
  distort_pixels(c, ideal, distorted);
  undistort_pixels(c, distorted, back);
  for (size_t i = 0; i < ideal.size(); ++i) EXPECT_LT(cv::norm(back[i] - ideal[i]), 1e-3) << i;
  EXPECT_GT(cv::norm(distorted[0] - ideal[0]), 1.0);  // the corners do move
}

}  // namespace
}  // namespace cubexr::vision
