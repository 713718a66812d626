// `cubexr puzzletime` as the real binary (issue 7): its window under Xvfb with the simulated cube
// playing a level by itself, a screenshot taken mid-level (not blank, shows the level); and a
// level completed by feeding the simulated cube the target poses from a separate `cubexr sim
// --motion script:FILE.csv` (the script from `cubexr puzzletime script`), read through core's
// tracker and through OpenXR actions via the layer. Behaviour only: no timing is asserted.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/gui/xvfb_display.hpp"
#include "tests/support/time_scale.hpp"
#include "tools/child_process.hpp"
#include "tools/puzzletime/app/level_view.hpp"
#include "tools/puzzletime/logic/level.hpp"

namespace cubexr::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kCli = CUBEXR_GUI_CLI;
const std::string kManifest = CUBEXR_GUI_MANIFEST_DIR;
const std::string kIntrinsics = kManifest + "/camera-640x360.yaml";
// The first level (the shortest: three bridges).
constexpr int kLevel = 1;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A temporary folder for one test (also the children's HOME: no calibration file of this
// machine's cube, no user configuration).
class Scratch {
 public:
  Scratch() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("cubexr_gui_puzzletime_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ignored;
    if (!::testing::Test::HasFailure()) fs::remove_all(path_, ignored);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A child with its output in files; killed if the test leaves it running.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::vector<std::string>& env,
        const std::string& out, const std::string& err)
      : out_(out), err_(err) {
    int error = 0;
    pid_ = tools::spawn_with_output(argv, env, out, err, &error);
    EXPECT_GT(pid_, 0) << "cannot spawn " << argv[0] << ": " << error;
  }
  // A child still running is asked to end (SIGINT: `cubexr puzzletime` then ends its own
  // children, the probe), then killed.
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGINT);
    if (!wait(5s)) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  // The exit code, or nullopt when it is still running after `timeout` (scaled:
  // test::time_scale()).
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + cubexr::test::scaled(timeout);
    while (pid_ > 0) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() >= end) return std::nullopt;
      std::this_thread::sleep_for(50ms);
    }
    return std::nullopt;
  }
  void interrupt() {
    if (pid_ > 0) ::kill(pid_, SIGINT);
  }
  // Waits (at most `timeout`, scaled) until the child's stdout or stderr matches `pattern`; the
  // first match's groups.
  std::optional<std::smatch> wait_for_output(const std::regex& pattern,
                                             std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + cubexr::test::scaled(timeout);
    while (std::chrono::steady_clock::now() < end) {
      text_ = slurp(out_) + "\n" + slurp(err_);
      std::smatch m;
      if (std::regex_search(text_, m, pattern)) return m;
      int status = 0;
      if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return std::nullopt;
      }
      std::this_thread::sleep_for(100ms);
    }
    return std::nullopt;
  }
  std::string output() const { return slurp(out_) + "\n--- stderr ---\n" + slurp(err_); }

 private:
  pid_t pid_ = -1;
  std::string out_, err_;
  std::string text_;
};

std::vector<std::string> child_env(const Scratch& dir, const std::string& display = {}) {
  std::vector<std::string> env{"PATH=/usr/local/bin:/usr/bin:/bin", "HOME=" + dir.path().string(),
                               "XDG_DATA_HOME=" + dir.file("data"),
                               "XDG_CONFIG_HOME=" + dir.file("config"),
                               "XDG_RUNTIME_DIR=" + dir.path().string()};
  if (!display.empty()) {
    env.push_back(display);
    // Under AddressSanitizer: the GUI toolkit's (Qt's) allocations kept until exit are not the
    // game's leaks; its own code is leak-checked in the puzzletime unit tests.
    env.push_back("ASAN_OPTIONS=detect_leaks=0");
  }
  return env;
}

int bridges_of_level(int level) {
  return static_cast<int>(
      puzzletime::load_levels(kManifest + "/puzzletime/levels.json")[static_cast<size_t>(level - 1)]
          .bridges.size());
}

// The attempt log's rows: bridge number -> outcome.
struct LogRows {
  int placed = 0;
  std::vector<int> placed_bridges;
  int rows = 0;
};
LogRows read_log(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  LogRows r;
  std::getline(in, line);  // metadata comment
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++r.rows;
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!cells.empty() && cells.back() == "placed") {
      ++r.placed;
      r.placed_bridges.push_back(std::stoi(cells[2]));
    }
  }
  return r;
}

void expect_every_bridge_placed(const std::string& log_path, int bridges,
                                const std::string& context) {
  const LogRows log = read_log(log_path);
  EXPECT_EQ(log.placed, bridges) << context << "\n" << slurp(log_path);
  for (int b = 1; b <= bridges; ++b) {
    EXPECT_NE(std::find(log.placed_bridges.begin(), log.placed_bridges.end(), b),
              log.placed_bridges.end())
        << "bridge " << b << " not placed\n"
        << slurp(log_path);
  }
}

TEST(PuzzleTimeWindow, ShowsTheLevelAndTheSimulatedCubeCompletesIt) {
  ASSERT_EQ(missing_display_tools(), "");
  Scratch dir;
  XvfbDisplay display(1600, 900);
  const std::string log = dir.file("attempts.csv");
  const std::string last = dir.file("last.png");
  Child game({kCli, "puzzletime", "--simulate", "--autoplay", "--level", std::to_string(kLevel),
              "--exit-when-done", "--log", log, "--screenshot", last, "--seconds", "120"},
             child_env(dir, display.env()), dir.file("out.txt"), dir.file("err.txt"));
  const auto window = display.wait_for_window("cubexr puzzletime", 30s);
  ASSERT_TRUE(window) << game.output();
  // Mid-level: the simulated player has gripped at the start pose, the character runs.
  ASSERT_TRUE(game.wait_for_output(std::regex("neutral pose captured"), 40s)) << game.output();
  std::this_thread::sleep_for(1500ms);
  const cv::Mat shot = display.screenshot(dir.file("window.png"), *window);
  ASSERT_FALSE(shot.empty());
  EXPECT_FALSE(image_content(shot).blank());
  // The level: sky over the track, grass on the ground tiles, the holes.
  EXPECT_GT(colour_fraction(shot, puzzletime::kSkyBgr, 6), 0.12);
  EXPECT_GT(colour_fraction(shot, puzzletime::kGrassBgr, 6), 0.004);
  EXPECT_GT(colour_fraction(shot, puzzletime::kHoleBgr, 6), 0.004);
  const std::optional<int> code = game.wait(90s);
  ASSERT_TRUE(code) << "still running\n" << game.output();
  EXPECT_EQ(*code, 0) << game.output();
  expect_every_bridge_placed(log, bridges_of_level(kLevel), game.output());
  EXPECT_NE(game.output().find("complete: " + std::to_string(bridges_of_level(kLevel)) + "/"),
            std::string::npos)
      << game.output();
  const cv::Mat final_frame = cv::imread(last);
  ASSERT_FALSE(final_frame.empty()) << game.output();
  EXPECT_FALSE(image_content(final_frame).blank());
}

void send_key(const XvfbDisplay& display, const std::string& window, const std::string& key) {
  ASSERT_TRUE(display.send_key(window, key)) << "xdotool key " << key << " to " << window;
}

TEST(PuzzleTimeWindow, KeysGoToTheNextLevelAndQuit) {
  ASSERT_EQ(missing_display_tools(), "");
  Scratch dir;
  XvfbDisplay display(1600, 900);
  const std::string log = dir.file("attempts.csv");
  Child game({kCli, "puzzletime", "--simulate", "--level", "1", "--log", log, "--seconds", "60"},
             child_env(dir, display.env()), dir.file("out.txt"), dir.file("err.txt"));
  const auto window = display.wait_for_window("cubexr puzzletime", 30s);
  ASSERT_TRUE(window) << game.output();
  send_key(display, *window, "n");
  // Level 1 is left unfinished (its summary line), level 2 starts with its own simulated cube.
  ASSERT_TRUE(game.wait_for_output(std::regex("level 1 \\(First bridges\\): not finished"), 20s))
      << game.output();
  ASSERT_TRUE(game.wait_for_output(std::regex("level2\\.csv"), 20s)) << game.output();
  send_key(display, *window, "q");
  const std::optional<int> code = game.wait(20s);
  ASSERT_TRUE(code) << "q did not quit\n" << game.output();
  EXPECT_EQ(*code, 0) << game.output();
  EXPECT_NE(game.output().find("level 2 (Tip and turn): not finished"), std::string::npos)
      << game.output();
}

// `cubexr sim` plays the level's script with its rendered camera; PuzzleTime reads that cube.
void play_from_separate_simulator(const std::string& input) {
  Scratch dir;
  const std::string script = dir.file("level.csv");
  {
    Child writer({kCli, "puzzletime", "script", "--level", std::to_string(kLevel), "--out", script,
                  "--lead-in", "6"},
                 child_env(dir), dir.file("script_out.txt"), dir.file("script_err.txt"));
    const std::optional<int> code = writer.wait(30s);
    ASSERT_TRUE(code && *code == 0) << writer.output();
  }
  Child sim({kCli, "sim", "--motion", "script:" + script, "--port", "0", "--camera-port", "0",
             "--camera-profile", "ideal", "--intrinsics", kIntrinsics, "--seconds", "120"},
            child_env(dir), dir.file("sim_out.txt"), dir.file("sim_err.txt"));
  const auto endpoint =
      sim.wait_for_output(std::regex("listening on (127\\.0\\.0\\.1:[0-9]+)"), 20s);
  ASSERT_TRUE(endpoint) << sim.output();
  const std::string device = (*endpoint)[1];
  const auto camera = sim.wait_for_output(std::regex("(http://[^ ]+) \\("), 20s);
  ASSERT_TRUE(camera) << sim.output();
  const std::string url = (*camera)[1];
  const std::string log = dir.file("attempts.csv");
  Child game({kCli, "puzzletime", "--device", device, "--camera", url, "--intrinsics", kIntrinsics,
              "--input", input, "--level", std::to_string(kLevel), "--exit-when-done",
              "--no-window", "--log", log, "--seconds", "120"},
             child_env(dir), dir.file("out.txt"), dir.file("err.txt"));
  const std::optional<int> code = game.wait(100s);
  ASSERT_TRUE(code) << "still running\n" << game.output();
  EXPECT_EQ(*code, 0) << game.output() << "\n--- sim ---\n" << sim.output();
  expect_every_bridge_placed(log, bridges_of_level(kLevel), game.output());
  sim.interrupt();
  sim.wait(10s);
}

TEST(PuzzleTimeWindow, ALevelIsCompletedByTheSimulatorsScriptThroughCore) {
  play_from_separate_simulator("core");
}

#if defined(CUBEXR_GUI_OPENXR)
TEST(PuzzleTimeWindow, ALevelIsCompletedByTheSimulatorsScriptThroughOpenXr) {
  play_from_separate_simulator("openxr");
}
#endif

}  // namespace
}  // namespace cubexr::testing
