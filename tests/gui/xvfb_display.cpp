#include "tests/gui/xvfb_display.hpp"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "tests/support/time_scale.hpp"

extern char** environ;

namespace cubexr::testing {
namespace {

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (!dir.empty() && ::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
  }
  return false;
}

// Runs a shell command, returns its stdout and whether it exited 0. Bounded (coreutils'
// timeout, 20 s scaled): an X tool that blocks on a server under load or on a window that went
// away (import grabbing an unmapped window) fails the test instead of hanging it.
std::pair<std::string, bool> run(const std::string& command) {
  const auto limit_s = static_cast<long long>(std::ceil(20.0 * cubexr::test::time_scale()));
  const std::string bounded = "timeout -k 5 " + std::to_string(limit_s) + " " + command;
  std::string out;
  FILE* pipe = ::popen(bounded.c_str(), "r");
  if (pipe == nullptr) return {out, false};
  std::array<char, 256> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) out += buffer.data();
  const int status = ::pclose(pipe);
  return {out, WIFEXITED(status) && WEXITSTATUS(status) == 0};
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string missing_display_tools() {
  std::string missing;
  const std::array<std::pair<const char*, const char*>, 3> tools{
      {{"Xvfb", "xvfb"}, {"import", "imagemagick"}, {"xdotool", "xdotool"}}};
  for (const auto& [program, package] : tools) {
    if (!on_path(program)) {
      missing +=
          std::string(missing.empty() ? "" : ", ") + program + " (Debian package " + package + ")";
    }
  }
  return missing.empty() ? missing
                         : "not installed: " + missing + " — run installer/deps-debian.sh";
}

XvfbDisplay::XvfbDisplay(int width, int height) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("Xvfb: pipe() failed");
  char log_template[] = "/tmp/cubexr-xvfb-XXXXXX";
  const int log_fd = ::mkstemp(log_template);
  log_path_ = log_template;
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  // Xvfb writes the display number it chose to fd 3 once it accepts connections.
  posix_spawn_file_actions_adddup2(&files, fds[1], 3);
  if (log_fd >= 0) {
    posix_spawn_file_actions_adddup2(&files, log_fd, STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&files, log_fd, STDERR_FILENO);
  }
  std::vector<std::string> argv{
      "Xvfb",      "-displayfd", "3",
      "-screen",   "0",          std::to_string(width) + "x" + std::to_string(height) + "x24",
      "-nolisten", "tcp",        "-noreset"};
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const int spawned = ::posix_spawnp(&pid_, "Xvfb", &files, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  ::close(fds[1]);
  if (log_fd >= 0) ::close(log_fd);
  if (spawned != 0) {
    ::close(fds[0]);
    pid_ = -1;
    throw std::runtime_error("Xvfb could not be started: " + missing_display_tools());
  }
  std::string number;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (number.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char c[16];
    const ssize_t n = ::read(fds[0], c, sizeof c);
    if (n <= 0) break;  // Xvfb exited
    number.append(c, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (number.find('\n') == std::string::npos) {
    const std::string log = read_file(log_path_);
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    throw std::runtime_error("Xvfb did not start within 10 s: " + log);
  }
  name_ = ":" + number.substr(0, number.find('\n'));
}

XvfbDisplay::~XvfbDisplay() {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 50; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  ::unlink(log_path_.c_str());
}

std::optional<std::string> XvfbDisplay::wait_for_window(const std::string& title,
                                                        std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + cubexr::test::scaled(timeout);
  do {
    const auto [out, ok] = run("env DISPLAY=" + name_ + " xdotool search --onlyvisible --name '" +
                               title + "' 2>/dev/null");
    if (ok && !out.empty()) return out.substr(0, out.find('\n'));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (std::chrono::steady_clock::now() < deadline);
  return std::nullopt;
}

bool XvfbDisplay::send_key(const std::string& window_id, const std::string& key) const {
  return run("env DISPLAY=" + name_ + " xdotool key --window " + window_id + " " + key +
             " >/dev/null 2>&1")
      .second;
}

cv::Mat XvfbDisplay::screenshot(const std::string& png_path, const std::string& window_id) const {
  const auto [out, ok] =
      run("import -display " + name_ + " -window " + window_id + " '" + png_path + "' 2>&1");
  if (!ok) throw std::runtime_error("import -window " + window_id + " failed: " + out);
  cv::Mat image = cv::imread(png_path, cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error("the screenshot " + png_path + " cannot be read");
  return image;
}

ImageContent image_content(const cv::Mat& bgr) {
  ImageContent content;
  if (bgr.empty()) return content;
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(grey, mean, stddev);
  content.grey_stddev = stddev[0];
  std::set<int> bins;
  for (int y = 0; y < bgr.rows; y += 2) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; x += 2) {
      bins.insert((row[x][0] >> 6) | ((row[x][1] >> 6) << 2) | ((row[x][2] >> 6) << 4));
    }
  }
  content.distinct_colours = static_cast<int>(bins.size());
  return content;
}

double colour_fraction(const cv::Mat& bgr, const cv::Scalar& colour, int tolerance) {
  if (bgr.empty()) return 0.0;
  const cv::Scalar lo(colour[0] - tolerance, colour[1] - tolerance, colour[2] - tolerance);
  const cv::Scalar hi(colour[0] + tolerance, colour[1] + tolerance, colour[2] + tolerance);
  cv::Mat mask;
  cv::inRange(bgr, lo, hi, mask);
  return static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(bgr.total());
}

}  // namespace cubexr::testing
