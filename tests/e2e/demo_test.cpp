// `cubexr demo` as a user runs it (the real binary): the simulated cube and camera in the demo's
// process, cubexr-probe through the loader, the headless test runtime and this build's layer; its
// JSON summary, its CSV rows and its PNG plot.
#include <gtest/gtest.h>
#include <json/reader.h>
#include <json/value.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "tests/e2e/e2e_fixture.hpp"
#include "tests/support/shell.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/time_scale.hpp"

namespace {

namespace fs = std::filesystem;
using cubexr::e2e::e2e_camera_profile;
using cubexr::test::run_shell;
using cubexr::test::sh_quote;

using cubexr::test::kSanitized;

// The demo's defaults (a 640x360 camera), shorter.
std::string demo_command(const fs::path& out, const std::string& extra) {
  return sh_quote(CUBEXR_E2E_CLI) + " demo --seconds 7 --hold 2.5 --rate 30 --json --out " +
         sh_quote(out.string()) + " --camera-profile " + sh_quote(e2e_camera_profile()) + " " +
         extra;
}

// The summary: the last line of the output that is a JSON object.
Json::Value summary_of(const std::string& output) {
  std::istringstream lines(output);
  std::string line, last;
  while (std::getline(lines, line)) {
    if (!line.empty() && line.front() == '{') last = line;
  }
  Json::Value v;
  Json::CharReaderBuilder builder;
  std::istringstream in(last);
  std::string errors;
  if (!Json::parseFromStream(builder, in, &v, &errors)) return Json::Value();
  return v;
}

size_t line_count(const fs::path& path) {
  std::ifstream in(path);
  size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

TEST(DemoTest, ShowsTheCubeTrackedThroughTheLoaderAndPlotsIt) {
  cubexr::testing::TempDir dir("cubexr-demo-test");
  const fs::path out = dir.path() / "demo";
  const auto r = run_shell(demo_command(out, ""));
  ASSERT_EQ(r.status, 0) << r.output;
  const Json::Value s = summary_of(r.output);
  ASSERT_TRUE(s.isObject()) << r.output;
  EXPECT_EQ(s["profile"].asString(), "/interaction_profiles/cubexr/instrumented_cube");
  const double rows = s["rows"].asDouble();
  EXPECT_GE(rows, 100.0) << r.output;  // 7 s at 30 rows/s
  EXPECT_GT(s["position_tracked_rows"].asDouble(), 0.0);
  if (!kSanitized) {
    // The cube is seen from the first camera frames; the alignment takes well under 2 s.
    EXPECT_GE(s["position_tracked_rows"].asDouble(), 0.5 * rows) << r.output;
    // The demo's comparison, not the tracker's accuracy (DriverE2eTest judges that, 5 mm / 1 deg):
    // a frame mixed up in the comparison is off by the cube's 0.5 m from the camera; a quiet
    // machine measures ~0.7 mm / 0.3 deg, a loaded one several times that (late camera frames).
    EXPECT_LT(s["position_rms_mm"].asDouble(), 25.0) << r.output;
    EXPECT_LT(s["angle_rms_deg"].asDouble(), 5.0) << r.output;
    EXPECT_LT(s["grip_force_rms_n"].asDouble(), 2.0) << r.output;
  }

  // One CSV row per probe row, after the header.
  EXPECT_EQ(static_cast<double>(line_count(out / "demo.csv")), rows + 1.0);
  const cv::Mat plot = cv::imread((out / "demo.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(plot.empty());
  EXPECT_GE(plot.rows, 600);
  // Not blank: the estimated curves (plot::kBlue, RGB (31, 119, 180)) are drawn.
  cv::Mat blue;
  cv::inRange(plot, cv::Scalar(150, 90, 10), cv::Scalar(210, 150, 60), blue);
  EXPECT_GT(cv::countNonZero(blue), 500);
  // The layer's configuration and log are where the demo says.
  EXPECT_TRUE(fs::exists(out / "config.json"));
  EXPECT_TRUE(fs::exists(out / "layer.log"));
}

TEST(DemoTest, AMissingRuntimeIsNamed) {
  cubexr::testing::TempDir dir("cubexr-demo-test");
  const auto r = run_shell(demo_command(dir.path() / "demo", "--runtime /nonexistent/rt.json"));
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/rt.json"), std::string::npos) << r.output;
}

TEST(DemoTest, AMissingProbeIsNamed) {
  cubexr::testing::TempDir dir("cubexr-demo-test");
  const auto r = run_shell(demo_command(dir.path() / "demo", "--probe /nonexistent/probe"));
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/probe"), std::string::npos) << r.output;
}

}  // namespace
