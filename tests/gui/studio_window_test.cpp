// `cubexr studio` as a user starts it from the README, on a virtual display: the real binary with
// a simulated cube, driven by keys sent to its window (xdotool), screenshots of the window taken
// and checked — not blank, the virtual cube drawn over the camera image, the recording indicator
// — and the session it recorded on the key readable.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "tests/gui/xvfb_display.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/text_file.hpp"
#include "tests/support/time_scale.hpp"
#include "tools/child_process.hpp"

namespace cubexr::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using cubexr::test::read_text;

// The exit code; -1 (killed) after `timeout`, scaled (test::time_scale()).
int wait_exit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + cubexr::test::scaled(timeout);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid)
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    std::this_thread::sleep_for(50ms);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

void send_key(const XvfbDisplay& display, const std::string& window, const std::string& key) {
  ASSERT_TRUE(display.send_key(window, key)) << "xdotool key " << key << " to " << window;
}

std::size_t count_lines(const fs::path& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST(StudioWindowTest, ShowsTheVirtualCubeOverTheSimulatedCameraAndRecordsOnTheKey) {
  const std::string missing = missing_display_tools();
  ASSERT_TRUE(missing.empty()) << missing;
  const TempDir dir("cubexr_studio_window");
  const XvfbDisplay display(1600, 900);
  const fs::path records = dir.path() / "records";
  fs::create_directories(records);
  const char* home = std::getenv("HOME");
  const pid_t pid = tools::spawn_with_output(
      // Closed by its q key once the test is done; --seconds only bounds a studio that missed it
      // (a fixed run time ran out under load before the screenshots were taken).
      {CUBEXR_GUI_CLI, "studio", "--simulate", "slow", "--seconds", "120", "--mode", "fused",
       "--record-dir", records.string(), "--screenshot", dir.file("last.png")},
      {display.env(), "PATH=/usr/bin:/bin", std::string("HOME=") + (home ? home : "/tmp"),
       "XDG_DATA_HOME=" + dir.file("data"), "XDG_RUNTIME_DIR=" + dir.path().string(),
       // Under AddressSanitizer: the GUI toolkit's (Qt's) allocations kept until exit are not
       // the studio's leaks; its own code is leak-checked in cubexr_studio_test.
       "ASAN_OPTIONS=detect_leaks=0"},
      dir.file("out.txt"), dir.file("err.txt"));
  ASSERT_GT(pid, 0);
  const std::optional<std::string> window = display.wait_for_window("cubexr studio", 20s);
  if (!window) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    FAIL() << "no studio window; stderr: " << read_text(dir.file("err.txt"));
  }
  // The simulated cube lies still 2.5 s (the world is aligned on it), then moves.
  std::this_thread::sleep_for(6s);
  send_key(display, *window, "r");
  std::this_thread::sleep_for(3s);
  const cv::Mat fused = display.screenshot(dir.file("fused.png"), *window);
  send_key(display, *window, "4");
  std::this_thread::sleep_for(1500ms);
  const cv::Mat grip = display.screenshot(dir.file("grip.png"), *window);
  send_key(display, *window, "r");
  send_key(display, *window, "q");
  const int code = wait_exit(pid, 40s);
  const std::string out = read_text(dir.file("out.txt"));
  ASSERT_EQ(code, 0) << out << read_text(dir.file("err.txt"));

  ASSERT_GE(fused.cols, 1600);
  ASSERT_GE(fused.rows, 900);
  const ImageContent content = image_content(fused);
  EXPECT_FALSE(content.blank()) << "stddev " << content.grey_stddev << ", colours "
                                << content.distinct_colours;
  // The camera area (the left 60 % under the 44 px bar) shows the magenta virtual cube.
  const cv::Mat camera = fused(cv::Rect(0, 44, 960, 540));
  EXPECT_GT(colour_fraction(camera, cv::Scalar(255, 0, 255), 60), 0.0005)
      << "no virtual cube in " << dir.file("fused.png");
  // The recording indicator (red dot and "REC") in the top bar.
  EXPECT_GT(colour_fraction(fused(cv::Rect(1300, 0, 300, 44)), cv::Scalar(0, 0, 230), 40), 0.002);
  // Grip mode shows other plots and the gauges: the images differ.
  cv::Mat difference;
  cv::absdiff(fused, grip, difference);
  EXPECT_GT(cv::norm(difference, cv::NORM_L1) / static_cast<double>(difference.total()), 5.0);

  // The session recorded between the two r keys: the #5 format, with the simulation's truth.
  fs::path session;
  for (const fs::directory_entry& e : fs::directory_iterator(records)) session = e.path();
  ASSERT_FALSE(session.empty()) << "no recording in " << records;
  EXPECT_NE(out.find("saved " + session.string()), std::string::npos) << out;
  for (const char* file : {"session.json", "imu.csv", "poses.csv", "detections.csv", "truth.csv"}) {
    EXPECT_TRUE(fs::exists(session / file)) << file;
  }
  EXPECT_GT(count_lines(session / "imu.csv"), 1500u);  // ~3 s at 1 kHz
  // The live camera drops the frames the detector is too late for: a slower (sanitizer) build
  // measures fewer in the same time, hence the count divided by the time scale.
  const auto min_frames = static_cast<std::size_t>(45.0 / cubexr::test::time_scale());
  EXPECT_GT(count_lines(session / "detections.csv"), min_frames);
  // The camera frames it measured, saved as the tracker saw them.
  EXPECT_GT(count_lines(session / "frames" / "times.csv"), min_frames);
  std::size_t pngs = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(session / "frames")) {
    pngs += e.path().extension() == ".png" ? 1 : 0;
  }
  EXPECT_GT(pngs, min_frames);
  EXPECT_TRUE(fs::exists(dir.file("last.png")));
}

TEST(StudioWindowTest, WithoutADisplayItSaysSoAndExits) {
  const TempDir dir("cubexr_studio_window");
  const pid_t pid =
      tools::spawn_with_output({CUBEXR_GUI_CLI, "studio", "--simulate", "slow"},
                               {"PATH=/usr/bin:/bin"}, dir.file("out.txt"), dir.file("err.txt"));
  ASSERT_GT(pid, 0);
  EXPECT_EQ(wait_exit(pid, 20s), 4);
  EXPECT_NE(read_text(dir.file("err.txt")).find("DISPLAY"), std::string::npos);
}

}  // namespace
}  // namespace cubexr::testing
