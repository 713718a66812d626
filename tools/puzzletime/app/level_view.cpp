#include "tools/puzzletime/app/level_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

namespace cubexr::puzzletime {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMargin = 40;        // left and right of the track
constexpr int kTopBar = 56;        // height of the top bar
constexpr int kTrackTop = 56;      // the track area, from here ...
constexpr int kTrackBottom = 410;  // ... to here
constexpr int kGroundY = 318;      // the running surface
constexpr int kPanelTop = 418;
constexpr int kFooterH = 26;
constexpr int kBox1X = 24;   // the target picture's left edge
constexpr int kBoxGap = 28;  // between the two pictures
constexpr int kPicDy = 36;   // the pictures' top below the panel's
const cv::Scalar kBarBgr(38, 32, 30);
const cv::Scalar kTextBgr(240, 240, 240);
const cv::Scalar kDimTextBgr(170, 170, 170);
const cv::Scalar kHighlightBgr(0, 215, 255);
const cv::Scalar kHeartBgr(60, 60, 220);
const cv::Scalar kGrassDarkBgr(40, 140, 55);
const cv::Scalar kDirtDarkBgr(35, 70, 105);
const cv::Scalar kLavaBrightBgr(60, 200, 255);
const cv::Scalar kPlankLineBgr(30, 75, 120);

cv::Point pt(double x, double y) {
  return {cvRound(x), cvRound(y)};
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& colour,
          int thickness = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

int text_width(const std::string& s, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).width;
}

void centred_text(cv::Mat& img, const std::string& s, int centre_x, int y, double scale,
                  const cv::Scalar& colour, int thickness) {
  text(img, s, {centre_x - text_width(s, scale, thickness) / 2, y}, scale, colour, thickness);
}

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

double ease_out(double p) {
  return 1.0 - (1.0 - p) * (1.0 - p);
}

// A heart for a life.
void heart(cv::Mat& img, cv::Point c, int r, const cv::Scalar& colour) {
  cv::circle(img, {c.x - r / 2, c.y - r / 4}, r / 2 + 1, colour, cv::FILLED, cv::LINE_AA);
  cv::circle(img, {c.x + r / 2, c.y - r / 4}, r / 2 + 1, colour, cv::FILLED, cv::LINE_AA);
  const cv::Point tri[3] = {{c.x - r, c.y - r / 8}, {c.x + r, c.y - r / 8}, {c.x, c.y + r}};
  cv::fillConvexPoly(img, tri, 3, colour, cv::LINE_AA);
}

void dashed_rect(cv::Mat& img, cv::Rect r, const cv::Scalar& colour, int thickness) {
  const int dash = 8;
  for (int x = r.x; x < r.x + r.width; x += 2 * dash) {
    const int x1 = std::min(x + dash, r.x + r.width);
    cv::line(img, {x, r.y}, {x1, r.y}, colour, thickness);
    cv::line(img, {x, r.y + r.height}, {x1, r.y + r.height}, colour, thickness);
  }
  for (int y = r.y; y < r.y + r.height; y += 2 * dash) {
    const int y1 = std::min(y + dash, r.y + r.height);
    cv::line(img, {r.x, y}, {r.x, y1}, colour, thickness);
    cv::line(img, {r.x + r.width, y}, {r.x + r.width, y1}, colour, thickness);
  }
}

// A wooden bridge tile spanning [x0, x1] with its top at y.
void plank(cv::Mat& img, double x0, double x1, double y) {
  const cv::Rect r(pt(x0 - 3, y), pt(x1 + 3, y + 16));
  cv::rectangle(img, r, kBridgeBgr, cv::FILLED);
  cv::rectangle(img, r, kPlankLineBgr, 2);
  for (int k = 1; k < 4; ++k) {
    const double x = x0 + (x1 - x0) * k / 4.0;
    cv::line(img, pt(x, y + 2), pt(x, y + 14), kPlankLineBgr, 1);
  }
}

const char* hurt_text(TileKind kind) {
  return kind == TileKind::kLava ? "Too slow: the runner got burnt in the lava!"
                                 : "Too slow: the runner fell into the hole!";
}

}  // namespace

LevelView::LevelView(const vision::CubeModel& model, const Params& params)
    : params_(params),
      // A focal length that fits the cube's diagonal (sqrt(3) edges) in ~85 % of the picture at
      // the distance below, whatever its attitude.
      renderer_(model, vision::CameraIntrinsics::ideal(params.cube_px, params.cube_px,
                                                       2.2 * params.cube_px)) {
  distance_m_ = 2.2 * std::sqrt(3.0) * model.edge_m / 0.85;
  render_params_.supersample = std::max(1, params_.supersample);
  render_params_.read_noise = 0.0;
  render_params_.shot_noise = 0.0;
  // The panel's grey, in linear light through the renderer's gamma, so the picture blends in.
  render_params_.background_linear = std::pow(kPanelBgr[0] / 255.0, render_params_.gamma);
  render_params_.ambient = 0.45;
  render_params_.diffuse = 0.55;
  // Neutral cube in the camera (x right, y down, z forward): its +x to the right, +z (up) up the
  // picture, +y (away from the player) into it; then seen from above and from the side.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(1) = Eigen::Vector3d(0, 0, 1);
  R.col(2) = Eigen::Vector3d(0, -1, 0);
  const double e = params_.view_elevation_deg * kPi / 180.0;
  const double a = params_.view_azimuth_deg * kPi / 180.0;
  R_C_B0_ = Eigen::AngleAxisd(e, Eigen::Vector3d::UnitX()).toRotationMatrix() *
            Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix() * R;
}

Eigen::Isometry3d LevelView::T_C_B(const Eigen::Quaterniond& q_rel) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_C_B0_ * q_rel.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, 0.0, distance_m_);
  return T;
}

cv::Rect LevelView::target_rect() const {
  return {kBox1X, kPanelTop + kPicDy, params_.cube_px, params_.cube_px};
}

cv::Rect LevelView::current_rect() const {
  return {kBox1X + params_.cube_px + kBoxGap, kPanelTop + kPicDy, params_.cube_px, params_.cube_px};
}

cv::Rect LevelView::track_rect() const {
  return {0, kTrackTop, params_.width, kTrackBottom - kTrackTop};
}

void LevelView::render_cube(const Eigen::Quaterniond& q_rel, cv::Mat& out_bgr) const {
  const cv::Mat grey = renderer_.render(T_C_B(q_rel), render_params_);
  cv::cvtColor(grey, out_bgr, cv::COLOR_GRAY2BGR);
}

void LevelView::render(const Game& game, const ViewInfo& info, cv::Mat& out) {
  out.create(params_.height, params_.width, CV_8UC3);
  out.setTo(kPanelBgr);
  draw_track(game, out);
  draw_character(game, out);
  draw_banner(game, info, out);
  draw_top_bar(game, info, out);
  draw_panel(game, info, out);
}

void LevelView::draw_top_bar(const Game& game, const ViewInfo& info, cv::Mat& img) const {
  cv::rectangle(img, cv::Rect(0, 0, params_.width, kTopBar), kBarBgr, cv::FILLED);
  text(img, "PuzzleTime", {18, 37}, 0.95, kHighlightBgr, 2);
  char level[160];
  std::snprintf(level, sizeof level, "Level %d / %d: %s", game.level_index() + 1,
                std::max(info.level_count, game.level_index() + 1), game.level().name.c_str());
  text(img, level, {230, 37}, 0.8, kTextBgr, 2);
  const std::string score = "score " + std::to_string(game.score());
  text(img, score, {params_.width - 520, 37}, 0.8, kTextBgr, 2);
  // Lives: full hearts left, empty ones lost.
  const int x0 = params_.width - 330;
  for (int i = 0; i < game.level().lives; ++i) {
    const cv::Point c(x0 + i * 30, 28);
    if (i < game.lives()) {
      heart(img, c, 10, kHeartBgr);
    } else {
      heart(img, c, 10, cv::Scalar(80, 80, 80));
    }
  }
  const std::string t = format("%.1f s", game.level_time_s());
  text(img, t, {params_.width - 20 - text_width(t, 0.7, 2), 37}, 0.7, kDimTextBgr, 2);
}

void LevelView::draw_track(const Game& game, cv::Mat& img) const {
  const Level& level = game.level();
  const int n = static_cast<int>(level.tiles.size());
  const double tw = static_cast<double>(params_.width - 2 * kMargin) / n;
  cv::rectangle(img, cv::Rect(0, kTrackTop, params_.width, kTrackBottom - kTrackTop), kSkyBgr,
                cv::FILLED);
  // Clouds at fixed places (the picture depends on the game only).
  for (int k = 0; k < 4; ++k) {
    const cv::Point c(140 + k * 320 + (k % 2) * 60, 110 + (k % 2) * 40);
    for (int j = -1; j <= 1; ++j) {
      cv::ellipse(img, {c.x + j * 34, c.y - (j == 0 ? 10 : 0)}, {40, 20}, 0, 0, 360,
                  cv::Scalar(250, 250, 250), cv::FILLED, cv::LINE_AA);
    }
  }
  const auto ground = [&](double x0, double x1) {
    cv::rectangle(img, cv::Rect(pt(x0, kGroundY), pt(x1, kTrackBottom)), kDirtBgr, cv::FILLED);
    cv::rectangle(img, cv::Rect(pt(x0, kGroundY), pt(x1, kGroundY + 14)), kGrassBgr, cv::FILLED);
    cv::line(img, pt(x0, kGroundY + 14), pt(x1, kGroundY + 14), kGrassDarkBgr, 2);
  };
  ground(0, kMargin);
  ground(params_.width - kMargin, params_.width);
  const int current = game.current_bridge();
  for (int i = 0; i < n; ++i) {
    const double x0 = kMargin + i * tw, x1 = x0 + tw;
    switch (level.tiles[static_cast<size_t>(i)]) {
      case TileKind::kGround:
        ground(x0, x1);
        // Tile joints in the dirt.
        cv::line(img, pt(x0, kGroundY + 16), pt(x0, kTrackBottom), kDirtDarkBgr, 1);
        break;
      case TileKind::kHole:
        cv::rectangle(img, cv::Rect(pt(x0, kGroundY), pt(x1, kTrackBottom)), kHoleBgr, cv::FILLED);
        break;
      case TileKind::kLava: {
        cv::rectangle(img, cv::Rect(pt(x0, kGroundY + 18), pt(x1, kTrackBottom)), kDirtDarkBgr,
                      cv::FILLED);
        cv::rectangle(img, cv::Rect(pt(x0 + 3, kGroundY + 24), pt(x1 - 3, kTrackBottom)), kLavaBgr,
                      cv::FILLED);
        for (int b = 0; b < 4; ++b) {
          const double bx = x0 + tw * (0.18 + 0.22 * b);
          const double by = kGroundY + 34 + ((i + b) % 3) * 14;
          cv::circle(img, pt(bx, by), 4 + (b % 2) * 2, kLavaBrightBgr, cv::FILLED, cv::LINE_AA);
        }
        break;
      }
    }
    const int b = level.bridge_at(i);
    if (b < 0) continue;
    if (game.bridge_placed(b) && !(b == current && game.phase() == Phase::kPlacing)) {
      plank(img, x0, x1, kGroundY);
    } else if (b == current && game.phase() == Phase::kPlacing) {
      plank(img, x0, x1, kGroundY - (1.0 - ease_out(game.phase_progress())) * 150.0);
    } else if (b == current) {
      dashed_rect(img, cv::Rect(pt(x0 + 2, kGroundY), pt(x1 - 2, kGroundY + 16)), kHighlightBgr, 2);
    }
    if (!game.bridge_placed(b)) {
      const bool next = b == game.next_bridge();
      // Outlined, to read over the lava's bubbles.
      const double scale = next ? 0.9 : 0.7;
      const int cx = cvRound(0.5 * (x0 + x1));
      centred_text(img, std::to_string(b + 1), cx, kGroundY + 62, scale, kBarBgr, 5);
      centred_text(img, std::to_string(b + 1), cx, kGroundY + 62, scale,
                   next ? kHighlightBgr : kTextBgr, 2);
    }
  }
  // The finish flag on the last tile.
  const double fx = kMargin + (n - 0.5) * tw;
  cv::line(img, pt(fx, kGroundY), pt(fx, kGroundY - 90), cv::Scalar(60, 60, 60), 3);
  const cv::Point flag[3] = {pt(fx, kGroundY - 90), pt(fx + 40, kGroundY - 78),
                             pt(fx, kGroundY - 66)};
  cv::fillConvexPoly(img, flag, 3, cv::Scalar(50, 50, 230), cv::LINE_AA);
}

void LevelView::draw_character(const Game& game, cv::Mat& img) const {
  const Level& level = game.level();
  const int n = static_cast<int>(level.tiles.size());
  const double tw = static_cast<double>(params_.width - 2 * kMargin) / n;
  double x_tiles = game.character_x_tiles();
  double drop = 0.0;
  bool burning = false;
  double burn = 0.0;
  const bool hurt = game.phase() == Phase::kHurt && game.current_bridge() >= 0;
  if (hurt) {
    // Steps forward into the obstacle, then falls or burns.
    const double p = game.phase_progress();
    const Bridge& b = level.bridges[static_cast<size_t>(game.current_bridge())];
    x_tiles += std::min(1.0, 3.0 * p);
    if (level.tiles[static_cast<size_t>(b.tile)] == TileKind::kLava) {
      burning = p > 0.25;
      burn = std::clamp((p - 0.25) / 0.5, 0.0, 1.0);
      drop = 20.0 * burn;
    } else {
      drop = std::max(0.0, p - 0.3) / 0.7 * 220.0;
    }
  }
  const double x = kMargin + x_tiles * tw;
  const double feet = kGroundY + drop;
  // Clipped to the track: a fall ends below its bottom edge, out of sight.
  cv::Mat track = img(cv::Rect(0, kTrackTop, params_.width, kTrackBottom - kTrackTop));
  const double oy = -kTrackTop;
  const bool moving = game.phase() == Phase::kRunning;
  const double swing = moving ? std::sin(x_tiles * 2.0 * kPi * 1.2) : 0.0;
  const cv::Scalar body =
      burning ? cv::Scalar(30, 60, 80 + 170 * (1.0 - burn)) : cv::Scalar(190, 90, 40);
  const cv::Scalar skin = burning ? cv::Scalar(40, 60, 110) : cv::Scalar(150, 190, 235);
  const cv::Scalar legs(70, 50, 40);
  const double hip = feet - 28, shoulder = feet - 52;
  cv::line(track, pt(x, hip + oy), pt(x - 10 * swing - 5, feet + oy), legs, 5, cv::LINE_AA);
  cv::line(track, pt(x, hip + oy), pt(x + 10 * swing + 5, feet + oy), legs, 5, cv::LINE_AA);
  cv::line(track, pt(x, hip + oy), pt(x, shoulder + oy), body, 9, cv::LINE_AA);
  const double arm = hurt && !burning ? -1.0 : swing;  // arms up while falling
  cv::line(track, pt(x, shoulder + 4 + oy),
           pt(x + 12 * arm + 4, shoulder + 20 * (arm < -0.5 ? -1 : 1) + oy), body, 4, cv::LINE_AA);
  cv::line(track, pt(x, shoulder + 4 + oy),
           pt(x - 12 * arm - 4, shoulder + 20 * (arm < -0.5 ? -1 : 1) + oy), body, 4, cv::LINE_AA);
  cv::circle(track, pt(x, shoulder - 12 + oy), 11, skin, cv::FILLED, cv::LINE_AA);
  cv::circle(track, pt(x + 4, shoulder - 14 + oy), 2, cv::Scalar(30, 30, 30), cv::FILLED);
  if (burning) {
    for (int k = -2; k <= 2; ++k) {
      const double h = (26 + 10 * ((k + 2) % 2)) * burn;
      const cv::Point flame[3] = {pt(x + 9 * k - 6, feet + oy), pt(x + 9 * k + 6, feet + oy),
                                  pt(x + 9 * k, feet - 20 - h + oy)};
      cv::fillConvexPoly(track, flame, 3, k % 2 == 0 ? kLavaBrightBgr : kLavaBgr, cv::LINE_AA);
    }
  }
}

void LevelView::draw_banner(const Game& game, const ViewInfo& info, cv::Mat& img) const {
  const bool complete = game.phase() == Phase::kLevelComplete;
  if (!complete && game.phase() != Phase::kGameOver) return;
  const cv::Rect r(params_.width / 2 - 330, 110, 660, 150);
  cv::Mat roi = img(r);
  cv::Mat shade(roi.size(), roi.type(), kBarBgr);
  cv::addWeighted(roi, 0.25, shade, 0.75, 0.0, roi);
  cv::rectangle(img, r, complete ? kInsideBgr : kHeartBgr, 3);
  centred_text(img, complete ? "LEVEL COMPLETE" : "GAME OVER", params_.width / 2, 170, 1.6,
               complete ? kInsideBgr : kHeartBgr, 3);
  char line[160];
  std::snprintf(line, sizeof line, "%d of %d tiles placed   score %d", game.bridges_placed(),
                static_cast<int>(game.level().bridges.size()), game.score());
  centred_text(img, line, params_.width / 2, 210, 0.75, kTextBgr, 2);
  if (!info.banner_detail.empty()) {
    centred_text(img, info.banner_detail, params_.width / 2, 245, 0.65, kDimTextBgr, 1);
  }
}

void LevelView::draw_panel(const Game& game, const ViewInfo& info, cv::Mat& img) {
  const Phase phase = game.phase();
  const Level& level = game.level();
  const int s = params_.cube_px;
  const int pic_y = kPanelTop + kPicDy;
  const int box1_x = kBox1X, box2_x = box1_x + s + kBoxGap;
  // The target: the neutral pose while calibrating, else the next bridge's.
  const int target = phase == Phase::kCalibrating ? -1 : game.next_bridge();
  const int wanted = phase == Phase::kCalibrating ? -1 : (target < 0 ? -3 : target);
  if (wanted != cached_target_) {
    if (wanted == -3) {
      target_bgr_.create(s, s, CV_8UC3);
      target_bgr_.setTo(kPanelBgr);
    } else {
      render_cube(wanted < 0 ? Eigen::Quaterniond::Identity()
                             : level.bridges[static_cast<size_t>(wanted)].q_target,
                  target_bgr_);
    }
    cached_target_ = wanted;
  }
  const Eigen::Quaterniond q_now = game.q_rel();
  if (!have_current_ || q_now.angularDistance(cached_q_) * 180.0 / kPi > params_.rerender_deg) {
    render_cube(q_now, current_bgr_);
    cached_q_ = q_now;
    have_current_ = true;
  }
  target_bgr_.copyTo(img(cv::Rect(box1_x, pic_y, s, s)));
  current_bgr_.copyTo(img(cv::Rect(box2_x, pic_y, s, s)));
  const bool inside = game.inside();
  const std::string title1 = phase == Phase::kCalibrating ? "START POSE"
                             : target >= 0 ? "TARGET: bridge " + std::to_string(target + 1) +
                                                 " / " + std::to_string(level.bridges.size())
                                           : "ALL BRIDGES PLACED";
  text(img, title1, {box1_x, kPanelTop + 26}, 0.62, kHighlightBgr, 2);
  text(img, game.neutral_captured() ? "YOUR CUBE" : "YOUR CUBE (after the grip)",
       {box2_x, kPanelTop + 26}, 0.62, kTextBgr, 2);
  cv::rectangle(img, cv::Rect(box1_x - 2, pic_y - 2, s + 4, s + 4), kHighlightBgr, 2);
  cv::rectangle(img, cv::Rect(box2_x - 2, pic_y - 2, s + 4, s + 4),
                inside ? kInsideBgr : cv::Scalar(110, 110, 110), inside ? 4 : 2);

  // Right: what to do, the error gauge, the time left, the input.
  const int x0 = box2_x + s + 36, x1 = params_.width - 24, w = x1 - x0;
  std::string what;
  switch (phase) {
    case Phase::kCalibrating:
      what = "Hold the cube as shown and grip to start";
      break;
    case Phase::kRunning:
      what = "Run! Get ready for the next bridge";
      break;
    case Phase::kAtObstacle:
      what = inside ? "On target: grip to place the tile!"
                    : "Turn the cube to the target pose, then grip";
      break;
    case Phase::kPlacing:
      what = "Tile placed!";
      break;
    case Phase::kHurt: {
      const Bridge& b = level.bridges[static_cast<size_t>(std::max(0, game.current_bridge()))];
      what = hurt_text(level.tiles[static_cast<size_t>(b.tile)]);
      break;
    }
    case Phase::kLevelComplete:
      what = "Level complete!";
      break;
    case Phase::kGameOver:
      what = "Game over: r to try again";
      break;
  }
  text(img, what, {x0, kPanelTop + 30}, 0.72,
       phase == Phase::kHurt || phase == Phase::kGameOver ? kHeartBgr : kTextBgr, 2);

  // Gauge: 0..90 deg, the tolerance marked.
  const int gy = kPanelTop + 76;
  const double tol = target >= 0 ? level.bridges[static_cast<size_t>(target)].tolerance_deg : 0.0;
  const double err = game.error_deg();
  const double full = std::max(90.0, 2.0 * tol);
  std::string label = "pose error ";
  label += std::isfinite(err) ? format("%.1f deg", err) : std::string("--");
  if (target >= 0) label += format("   (tolerance %.0f deg)", tol);
  text(img, label, {x0, gy - 8}, 0.6, kTextBgr, 1);
  const cv::Rect bar(x0, gy, w, 26);
  cv::rectangle(img, bar, cv::Scalar(70, 70, 70), cv::FILLED);
  if (target >= 0) {
    const int tx = x0 + cvRound(w * std::min(1.0, tol / full));
    // The tolerance zone, lit while the pose is inside it.
    cv::rectangle(img, cv::Rect(x0, gy, tx - x0, 26),
                  inside ? cv::Scalar(80, 150, 80) : cv::Scalar(60, 95, 60), cv::FILLED);
  }
  if (std::isfinite(err)) {
    const int ex = cvRound(w * std::min(1.0, err / full));
    cv::rectangle(img, cv::Rect(x0, gy + 5, std::max(ex, 2), 16), inside ? kInsideBgr : kOutsideBgr,
                  cv::FILLED);
  }
  if (target >= 0) {
    const int tx = x0 + cvRound(w * std::min(1.0, tol / full));
    cv::line(img, {tx, gy - 4}, {tx, gy + 30}, kTextBgr, 2);
  }
  cv::rectangle(img, bar, cv::Scalar(140, 140, 140), 1);

  // Time left of the current bridge.
  const int ty = gy + 78;
  const double left = game.time_left_s();
  const int cur = game.current_bridge();
  const double limit = cur >= 0 ? level.bridges[static_cast<size_t>(cur)].time_limit_s : 0.0;
  std::string tlabel = "time left ";
  tlabel += std::isfinite(left) ? format("%.1f s", left) + format(" of %.0f s", limit)
                                : std::string("--");
  text(img, tlabel, {x0, ty - 8}, 0.6, kTextBgr, 1);
  const cv::Rect tbar(x0, ty, w, 20);
  cv::rectangle(img, tbar, cv::Scalar(70, 70, 70), cv::FILLED);
  if (std::isfinite(left) && limit > 0.0) {
    const double f = std::clamp(left / limit, 0.0, 1.0);
    const cv::Scalar c = f > 0.5 ? kInsideBgr : f > 0.25 ? kHighlightBgr : kHeartBgr;
    cv::rectangle(img, cv::Rect(x0, ty, std::max(2, cvRound(w * f)), 20), c, cv::FILLED);
  }
  cv::rectangle(img, tbar, cv::Scalar(140, 140, 140), 1);

  // Progress and the input.
  char progress[192];
  std::snprintf(progress, sizeof progress, "bridges %d / %d    attempts %d%s%s",
                game.bridges_placed(), static_cast<int>(level.bridges.size()),
                static_cast<int>(game.attempts().size()),
                target >= 0 && phase != Phase::kCalibrating ? "    target: " : "",
                target >= 0 && phase != Phase::kCalibrating
                    ? level.bridges[static_cast<size_t>(target)].target_text.c_str()
                    : "");
  text(img, progress, {x0, ty + 56}, 0.6, kTextBgr, 1);
  if (!info.input_status.empty()) {
    text(img, info.input_status, {x0, ty + 88}, 0.58, info.input_ok ? kInsideBgr : kOutsideBgr, 1);
  }
  // Footer.
  cv::rectangle(img, cv::Rect(0, params_.height - kFooterH, params_.width, kFooterH), kBarBgr,
                cv::FILLED);
  text(img, info.footer, {18, params_.height - 8}, 0.5, kDimTextBgr, 1);
}

}  // namespace cubexr::puzzletime
