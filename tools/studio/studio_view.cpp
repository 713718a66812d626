#include "tools/studio/studio_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/plot/text.hpp"
#include "core/plot/time_series_plot.hpp"
#include "core/vision/detection_overlay.hpp"

namespace cubexr::tools::studio {
namespace {

constexpr int kTopBarPx = 44;
constexpr int kTabWidthPx = 130;
constexpr int kTabLeftPx = 220;
constexpr double kLeftFraction = 0.6;  // the camera's share of the width

const cv::Scalar kBackground(38, 38, 38);
const cv::Scalar kPanel(52, 52, 52);
const cv::Scalar kText(235, 235, 235);
const cv::Scalar kDim(160, 160, 160);
const cv::Scalar kAccent(0, 170, 255);
const cv::Scalar kGood(90, 200, 90);
const cv::Scalar kBad(60, 60, 230);
const cv::Scalar kImuCube(255, 200, 0);

std::string format(const char* pattern, double a, double b = 0.0, double c = 0.0) {
  char text[160];
  std::snprintf(text, sizeof text, pattern, a, b, c);
  return text;
}

void text(cv::Mat& image, const std::string& s, cv::Point origin, double scale = 0.5,
          const cv::Scalar& colour = kText, int thickness = 1) {
  cv::putText(image, s, origin, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

void draw_tabs(cv::Mat& image, Mode active, const RecordingStatus& recording) {
  cv::rectangle(image, cv::Rect(0, 0, image.cols, kTopBarPx), cv::Scalar(28, 28, 28), cv::FILLED);
  text(image, "cubexr studio", cv::Point(14, 29), 0.8, kText, 2);
  int x = kTabLeftPx;
  int key = 1;
  for (Mode m : {Mode::kMarker, Mode::kImu, Mode::kFused, Mode::kGrip}) {
    const cv::Rect tab(x, 6, kTabWidthPx - 8, kTopBarPx - 12);
    if (m == active) {
      cv::rectangle(image, tab, kAccent, cv::FILLED);
    } else {
      cv::rectangle(image, tab, kDim, 1);
    }
    text(image, std::to_string(key) + "  " + mode_name(m), cv::Point(x + 14, 29), 0.6,
         m == active ? cv::Scalar(20, 20, 20) : kText, m == active ? 2 : 1);
    x += kTabWidthPx;
    ++key;
  }
  if (recording.active) {
    const cv::Point centre(image.cols - 250, kTopBarPx / 2);
    cv::circle(image, centre, 9, cv::Scalar(0, 0, 230), cv::FILLED, cv::LINE_AA);
    text(image, format("REC %.1f s", recording.seconds), centre + cv::Point(18, 7), 0.6,
         cv::Scalar(80, 80, 255), 2);
  }
}

// Fits `source` into `area` of `image` keeping its aspect; returns the scale used.
double blit_fit(cv::Mat& image, const cv::Mat& source, const cv::Rect& area, cv::Rect& placed) {
  const double scale = std::min(static_cast<double>(area.width) / source.cols,
                                static_cast<double>(area.height) / source.rows);
  const cv::Size size(static_cast<int>(source.cols * scale), static_cast<int>(source.rows * scale));
  placed = cv::Rect(area.x + (area.width - size.width) / 2,
                    area.y + (area.height - size.height) / 2, size.width, size.height);
  cv::Mat resized;
  cv::resize(source, resized, size, 0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  resized.copyTo(image(placed));
  return scale;
}

void draw_grip_gauges(cv::Mat& camera, const tracker::PoseSnapshot& s, double full_scale_n) {
  const int bar_w = 26;
  const int bar_h = camera.rows / 2;
  const int x0 = camera.cols - 4 * (bar_w + 14) - 10;
  const int y0 = camera.rows - bar_h - 30;
  cv::rectangle(camera, cv::Rect(x0 - 10, y0 - 26, 4 * (bar_w + 14) + 14, bar_h + 50),
                cv::Scalar(30, 30, 30), cv::FILLED);
  const std::array<double, 4> forces{s.channel_force_n[0], s.channel_force_n[1],
                                     s.channel_force_n[2], s.grip_force_n};
  const std::array<const char*, 4> labels{"F0", "F1", "F2", "sum"};
  for (int i = 0; i < 4; ++i) {
    const int x = x0 + i * (bar_w + 14);
    const double fraction = std::clamp(forces[static_cast<size_t>(i)] / full_scale_n, 0.0, 1.0);
    const int h = static_cast<int>(fraction * bar_h);
    cv::rectangle(camera, cv::Rect(x, y0, bar_w, bar_h), kDim, 1);
    cv::rectangle(camera, cv::Rect(x, y0 + bar_h - h, bar_w, h),
                  i == 3 ? (s.click ? kBad : kAccent) : kGood, cv::FILLED);
    text(camera, labels[static_cast<size_t>(i)], cv::Point(x, y0 + bar_h + 16), 0.45, kText);
  }
  text(camera, s.click ? "CLICK" : format("%.1f N", s.grip_force_n), cv::Point(x0, y0 - 8), 0.55,
       s.click ? kBad : kText, s.click ? 2 : 1);
}

cv::Mat camera_view(const StudioViewInputs& in) {
  const FrameView& frame = *in.frame;
  cv::Mat camera;
  if (frame.image.channels() == 1) {
    cv::cvtColor(frame.image, camera, cv::COLOR_GRAY2BGR);
  } else {
    camera = frame.image.clone();
  }
  const StudioState& state = *in.state;
  const vision::CubeModel& model = *in.model;
  const vision::CameraIntrinsics& intrinsics = *in.intrinsics;
  vision::draw_markers(camera, frame.detection, model);
  const int thick = std::max(2, camera.cols / 320);
  std::string line;
  switch (in.mode) {
    case Mode::kMarker:
      if (frame.detection.pose.ok) {
        vision::draw_cube_pose(camera, frame.detection.pose.T_C_B(), model, intrinsics,
                               kVirtualCubeBgr, thick, true);
        line = std::to_string(frame.detection.pose.marker_ids.size()) + " markers, " +
               format("%.2f px reprojection rms", frame.detection.pose.reprojection_rms_px);
      } else {
        line = "no cube pose in this frame";
      }
      break;
    case Mode::kImu: {
      const std::optional<Eigen::Isometry3d> T = state.imu_T_C_B();
      if (T) {
        vision::draw_cube_pose(camera, *T, model, intrinsics, kVirtualCubeBgr, thick, true);
        line = "IMU-only attitude at the last camera position (a: re-align heading)";
      } else {
        line = "IMU-only attitude: waiting for a camera pose to align the heading";
      }
      break;
    }
    case Mode::kFused:
    case Mode::kGrip: {
      const tracker::PoseSnapshot& s = state.snapshot();
      const std::optional<Eigen::Isometry3d> T =
          tracker::predict_T_C_B(s, frame.t_exposure_ns, 0.1);
      if (T) {
        vision::draw_cube_pose(camera, *T, model, intrinsics, kVirtualCubeBgr, thick,
                               in.mode == Mode::kFused);
        line = std::string("fused pose (") + tracker::to_string(s.state) + ")";
      } else {
        line = std::string("fused: no position yet (") + tracker::to_string(s.state) + ")";
      }
      if (in.mode == Mode::kGrip) draw_grip_gauges(camera, s, 40.0);
      break;
    }
  }
  if (in.board != nullptr && in.board->found) {
    // The board's corners in their order, joined, so that a skewed detection shows.
    const std::vector<cv::Point2f>& c = in.board->corners_px;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (i > 0) cv::line(camera, c[i - 1], c[i], cv::Scalar(0, 200, 255), 1, cv::LINE_AA);
      cv::circle(camera, c[i], 3, cv::Scalar(0, 220, 0), 1, cv::LINE_AA);
    }
  }
  cv::putText(camera, line, cv::Point(10, camera.rows - 12), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  text(camera, line, cv::Point(10, camera.rows - 12), 0.55, kText);
  return camera;
}

void draw_status(cv::Mat& image, const cv::Rect& area, const StudioViewInputs& in) {
  cv::rectangle(image, area, kPanel, cv::FILLED);
  const StudioState& state = *in.state;
  const tracker::PoseSnapshot& s = state.snapshot();
  const tracker::TrackerStats& st = in.stats;
  int y = area.y + 24;
  const int x = area.x + 14;
  const int step = 22;
  // The source may be long (a camera URL): cut to the panel's width.
  std::string source = in.source;
  const int max_chars = std::max(20, (area.width - 28) / 10);
  if (static_cast<int>(source.size()) > max_chars)
    source = source.substr(0, static_cast<std::size_t>(max_chars - 3)) + "...";
  text(image, source, cv::Point(x, y), 0.55, kAccent);
  y += step;
  const bool good = s.state == tracker::TrackingState::kTracking;
  text(image,
       std::string("tracker: ") + tracker::to_string(s.state) +
           "   link: " + protocol::to_string(st.link) + "   world " +
           (s.world_aligned ? "aligned" : "not aligned yet (hold the cube still in view)"),
       cv::Point(x, y), 0.5, good ? kGood : kText);
  y += step;
  text(image,
       std::string("flags: orientation ") + (s.orientation_valid ? "valid" : "-") +
           (s.orientation_tracked ? "+tracked" : "") + ", position " +
           (s.position_valid ? "valid" : "-") + (s.position_tracked ? "+tracked" : "") +
           format(",  sigma %.1f mm / %.2f deg", 1e3 * s.position_sigma_m,
                  s.orientation_sigma_rad * 57.29577951308232),
       cv::Point(x, y));
  y += step;
  text(image,
       format("IMU %.0f samples/s, loss %.2f %%", state.imu_rate_hz(), state.imu_loss_percent()) +
           format(";  camera %.1f frames/s, cube in %.0f %%", state.camera_rate_hz(),
                  state.detected_percent()) +
           (state.calibration_applied() ? ";  calibration applied" : ";  uncalibrated"),
       cv::Point(x, y));
  y += step;
  text(image,
       format("occlusions %.0f, re-acquisitions %.0f, times lost %.0f",
              static_cast<double>(st.occlusions), static_cast<double>(st.reacquisitions),
              static_cast<double>(st.times_lost)) +
           format(";  grip %.1f N, squeeze %.2f", s.grip_force_n, s.squeeze) +
           (s.click ? ", click" : ""),
       cv::Point(x, y));
  y += step;
  if (state.has_truth()) {
    const auto shown = [](double v, const char* pattern) {
      return std::isfinite(v) ? format(pattern, v) : std::string("-");
    };
    text(image,
         "vs truth: fused " + shown(state.fused_position_error_mm(), "%.1f mm") + " / " +
             shown(state.fused_rotation_error_deg(), "%.2f deg") + ";  marker " +
             shown(state.marker_position_error_mm(), "%.1f mm") + " / " +
             shown(state.marker_rotation_error_deg(), "%.2f deg") + ";  IMU tilt " +
             shown(state.imu_tilt_error_deg(), "%.2f deg"),
         cv::Point(x, y), 0.5, kImuCube);
    y += step;
  }
  const RecordingStatus& r = in.recording;
  if (r.active) {
    text(image,
         "recording " + r.dir + format(": %.1f s, %.0f IMU, ", r.seconds, double(r.imu)) +
             format("%.0f frames, %.0f poses", double(r.frames), double(r.poses)),
         cv::Point(x, y), 0.5, cv::Scalar(80, 80, 255));
    y += step;
  } else if (!r.last_message.empty()) {
    text(image, r.last_message, cv::Point(x, y), 0.5, kDim);
    y += step;
  }
  if (in.calibration) {
    const CalibrationPanel& c = *in.calibration;
    y += 4;
    text(image, c.title, cv::Point(x, y), 0.55, kAccent, 1);
    y += 10;
    const cv::Rect bar(x, y, 360, 14);
    cv::rectangle(image, bar, kDim, 1);
    cv::rectangle(image,
                  cv::Rect(x, y, static_cast<int>(360 * std::clamp(c.fraction, 0.0, 1.0)), 14),
                  c.failed ? kBad : kGood, cv::FILLED);
    text(image, format("%.0f %%", 100.0 * std::clamp(c.fraction, 0.0, 1.0)),
         cv::Point(x + 370, y + 12), 0.45);
    y += 32;
    text(image, c.advice, cv::Point(x, y), 0.5, c.failed ? kBad : kText);
    y += step;
    for (const std::string& l : c.result_lines) {
      if (y > area.y + area.height - 30) break;
      text(image, l, cv::Point(x, y), 0.42, kDim);
      y += 18;
    }
  }
  text(image,
       "keys: 1-4 mode  r record  g c m f i calibrate gyro accel mag force camera  space go on  "
       "x close  a re-align  s shot  q quit",
       cv::Point(x, area.y + area.height - 12), 0.42, kDim);
}

}  // namespace

std::optional<Mode> tab_at(int x, int y, int /*width_px*/) {
  if (y < 0 || y >= kTopBarPx || x < kTabLeftPx) return std::nullopt;
  const int index = (x - kTabLeftPx) / kTabWidthPx;
  if (index < 0 || index > 3) return std::nullopt;
  return static_cast<Mode>(index);
}

cv::Mat render_studio(const StudioViewInputs& in) {
  cv::Mat image(in.height_px, in.width_px, CV_8UC3, kBackground);
  draw_tabs(image, in.mode, in.recording);
  const int left_w = static_cast<int>(in.width_px * kLeftFraction);
  const int camera_h = left_w * 9 / 16;
  const cv::Rect camera_area(0, kTopBarPx, left_w, camera_h);
  if (in.frame != nullptr && !in.frame->image.empty() && in.state != nullptr) {
    cv::Rect placed;
    blit_fit(image, camera_view(in), camera_area, placed);
  } else {
    cv::rectangle(image, camera_area, cv::Scalar(20, 20, 20), cv::FILLED);
    text(image, "no camera image (IMU and grip only)",
         cv::Point(camera_area.x + 30, camera_area.y + camera_area.height / 2), 0.8, kDim, 1);
  }
  const cv::Rect status_area(0, kTopBarPx + camera_h, left_w, in.height_px - kTopBarPx - camera_h);
  if (in.state != nullptr) draw_status(image, status_area, in);

  // The plots on the right, the panels sharing the height; a finished calibration's plot
  // instead, until it is closed (x).
  const cv::Rect right_area(left_w, kTopBarPx, in.width_px - left_w, in.height_px - kTopBarPx);
  if (in.calibration && !in.calibration->plot.empty()) {
    cv::rectangle(image, right_area, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::Rect placed;
    blit_fit(image, in.calibration->plot,
             cv::Rect(right_area.x, right_area.y + 30, right_area.width, right_area.height - 30),
             placed);
    text(image, in.calibration->title + " (x closes)",
         cv::Point(right_area.x + 12, right_area.y + 22), 0.5, cv::Scalar(40, 40, 40));
  } else if (in.state != nullptr) {
    const std::vector<plot::Panel> panels = in.state->panels(in.mode);
    plot::TimeSeriesPlotParams p;
    p.width_px = in.width_px - left_w;
    const int available = in.height_px - kTopBarPx - plot::kTimeAxisHeightPx;
    p.panel_height_px =
        std::max(80, available / static_cast<int>(std::max<std::size_t>(1, panels.size())));
    p.time_label = "t [s] (the last seconds)";
    const cv::Mat plots = plot::render_time_series(panels, p);
    const cv::Rect where(left_w, kTopBarPx, plots.cols,
                         std::min(plots.rows, in.height_px - kTopBarPx));
    plots(cv::Rect(0, 0, where.width, where.height)).copyTo(image(where));
  }
  return image;
}

}  // namespace cubexr::tools::studio
