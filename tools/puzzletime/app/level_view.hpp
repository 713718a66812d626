// The PuzzleTime screen: a Game (tools/puzzletime/logic/game.hpp) drawn into a BGR image.
//
// Layout (1280 x 720 by default):
//   top bar     the level's number and name, the score, the lives, the level time;
//   track       the runner level seen from the side: ground tiles, holes and lava as the level
//               file has them, the bridge tiles placed, the current gap outlined (the tile
//               settling into it during kPlacing), the finish flag and the character at
//               character_x_tiles() (running, falling into a hole or burning in lava during kHurt);
//               the level complete / game over banners over it;
//   panel       the TARGET pose of the next bridge drawn as the real cube (sim::CubeRenderer with
//               the cube model, seen from a virtual camera in front of it, as the player holds
//               it), the player's cube at its current pose relative to the neutral beside it, the
//               pose error against the tolerance (a gauge, green when inside), the time left, what
//               to do now and the input's state.
// A pure function of the Game and a few display values (ViewInfo): no I/O, no clock, so the
// frame for a given game state is always the same (the tests compare frames).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/cube_model.hpp"
#include "tools/puzzletime/logic/game.hpp"

namespace cubexr::puzzletime {

// Flat colours (BGR) of the level, so that a screenshot can be checked for the level's content.
inline const cv::Scalar kSkyBgr(235, 206, 150);
inline const cv::Scalar kGrassBgr(60, 180, 80);
inline const cv::Scalar kDirtBgr(50, 95, 140);
inline const cv::Scalar kHoleBgr(40, 28, 24);
inline const cv::Scalar kLavaBgr(20, 80, 235);
inline const cv::Scalar kBridgeBgr(60, 130, 190);
inline const cv::Scalar kPanelBgr(45, 45, 45);
inline const cv::Scalar kInsideBgr(70, 200, 70);    // the gauge inside the tolerance
inline const cv::Scalar kOutsideBgr(40, 140, 240);  // ... outside it

// What the screen shows besides the game.
struct ViewInfo {
  int level_count = 1;        // levels in the file: "Level 2 / 5"
  std::string input_status;   // e.g. "cube tracked (camera + IMU)", "waiting for the cube"
  bool input_ok = false;      // the status is drawn green, else orange
  std::string banner_detail;  // under the complete / game-over banner: "next level in 3 s"
  std::string footer = "q quit   r restart level   n next level";
};

class LevelView {
 public:
  struct Params {
    int width = 1280;
    int height = 720;
    int cube_px = 228;  // side of each cube picture
    // The virtual camera looks at the neutral cube from a little above and to the side, so that
    // three faces show (any attitude is then recognisable from its markers).
    double view_elevation_deg = 22.0;
    double view_azimuth_deg = 28.0;
    int supersample = 3;  // of the cube pictures (anti-aliased edges)
    // The current cube is re-rendered only when it turned by more than this since the last one.
    double rerender_deg = 0.3;
  };

  LevelView(const vision::CubeModel& model, const Params& params);
  explicit LevelView(const vision::CubeModel& model) : LevelView(model, Params{}) {}

  // Draws the screen into `out` (made params.width x params.height CV_8UC3; reused when it
  // already is).
  void render(const Game& game, const ViewInfo& info, cv::Mat& out);

  // The virtual camera's view of the cube at `q_rel` (relative to the neutral pose).
  Eigen::Isometry3d T_C_B(const Eigen::Quaterniond& q_rel) const;
  const Params& params() const { return params_; }
  // Where the target's and the current cube's pictures are in the frame.
  cv::Rect target_rect() const;
  cv::Rect current_rect() const;
  // The track (sky, ground, obstacles, character).
  cv::Rect track_rect() const;

 private:
  // The cube at q_rel as a BGR picture of cube_px x cube_px.
  void render_cube(const Eigen::Quaterniond& q_rel, cv::Mat& out_bgr) const;
  void draw_top_bar(const Game& game, const ViewInfo& info, cv::Mat& img) const;
  void draw_track(const Game& game, cv::Mat& img) const;
  void draw_character(const Game& game, cv::Mat& img) const;
  void draw_banner(const Game& game, const ViewInfo& info, cv::Mat& img) const;
  void draw_panel(const Game& game, const ViewInfo& info, cv::Mat& img);

  Params params_;
  sim::CubeRenderer renderer_;
  sim::RenderParams render_params_;
  Eigen::Matrix3d R_C_B0_;  // the neutral cube in the virtual camera
  double distance_m_ = 0.0;
  // Cached pictures: the target (per bridge; -2: none yet, -1: the neutral pose) and the
  // current cube (at cached_q_).
  int cached_target_ = -2;
  cv::Mat target_bgr_;
  bool have_current_ = false;
  Eigen::Quaterniond cached_q_ = Eigen::Quaterniond::Identity();
  cv::Mat current_bgr_;
};

}  // namespace cubexr::puzzletime
