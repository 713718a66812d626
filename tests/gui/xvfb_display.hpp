// A virtual X display for the window tests: Xvfb started on a free display number (it picks one
// and writes it to a pipe, -displayfd), screenshots of the root window taken with ImageMagick's
// `import`, windows found with xdotool. The packages come from installer/deps-debian.sh (xvfb,
// imagemagick, xdotool); a missing one is a test failure that names it, not a skip.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace cubexr::testing {

// Empty when Xvfb, import and xdotool are all on PATH; otherwise what is missing and the package.
std::string missing_display_tools();

class XvfbDisplay {
 public:
  // Starts Xvfb with one screen of width x height x 24 and waits until it accepts clients.
  // Throws std::runtime_error (with Xvfb's stderr) when it does not start within 10 s.
  XvfbDisplay(int width = 1600, int height = 900);
  // Stops the server (SIGTERM, then SIGKILL).
  ~XvfbDisplay();
  XvfbDisplay(const XvfbDisplay&) = delete;
  XvfbDisplay& operator=(const XvfbDisplay&) = delete;

  // ":N", for DISPLAY.
  const std::string& name() const { return name_; }
  // "DISPLAY=:N", for a child's environment.
  std::string env() const { return "DISPLAY=" + name_; }

  // Waits (at most `timeout`, scaled: test::time_scale()) until a window whose title contains
  // `title` is mapped; its X window id, or nullopt.
  std::optional<std::string> wait_for_window(const std::string& title,
                                             std::chrono::milliseconds timeout) const;
  // Sends a key (xdotool's name: "r", "Escape") to the window; whether xdotool succeeded (it is
  // bounded in time, as every tool call here).
  bool send_key(const std::string& window_id, const std::string& key) const;
  // The root window (or one window, by id) as BGR, also written to `png_path`. Throws
  // std::runtime_error when import fails.
  cv::Mat screenshot(const std::string& png_path, const std::string& window_id = "root") const;

 private:
  pid_t pid_ = -1;
  std::string name_;
  std::string log_path_;
};

// How much an image shows: a blank (one colour, or a window never drawn) has no spread.
struct ImageContent {
  double grey_stddev = 0.0;  // over every pixel
  int distinct_colours = 0;  // on a 4x4x4 colour cube (at most 64)
  bool blank() const { return grey_stddev < 5.0 || distinct_colours < 4; }
};
ImageContent image_content(const cv::Mat& bgr);

// Fraction of pixels (0..1) within `tolerance` (per channel) of the BGR colour.
double colour_fraction(const cv::Mat& bgr, const cv::Scalar& colour, int tolerance);

}  // namespace cubexr::testing
