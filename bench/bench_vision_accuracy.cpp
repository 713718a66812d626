// Accuracy of the cube's pose from a camera (issue 4), as markdown on stdout. Frames are rendered
// by core/sim's CubeRenderer at 1280x720, f = 900 px, with optical blur, read noise and the
// camera's gamma; seeded random poses. Methods, side by side on the same frames:
//   - joint cube pose (CubeDetector: the default cube's ArUco markers, edge-refined corners,
//     joint PnP + LM over every visible marker) — the project's;
//   - ArUco + IPPE per marker (our detector, one marker at a time);
//   - stock OpenCV: cv::aruco::detectMarkers (CORNER_REFINE_SUBPIX) + IPPE_SQUARE per marker —
//     the baseline the issue measured (0.5 m: median 1.1 mm / 0.16°, p95 5.4 mm / 0.83°);
//   - the seed's method: the seed marker (same cube, family seed:cubexr256) + homography
//     decomposition (eq. 2.6-2.7) per marker.
// Per-marker errors are those of the marker's own pose T_C_M; the cube's of T_C_B.
//
// "In the hand" (issue 14): two finger-wide bars across the cube, and linear motion blur of up to
// 20 px, at 0.5 m; tracking mode (the prediction 10 mm / 3° off; with the blur, the velocities
// 10 % off) against frame-by-frame detection and stock OpenCV on the same frames.
//
//   bench_vision_accuracy [--poses N] [--seed S] [--blur PX] [--noise GREY] [--gamma G]
//                         [--in-hand N] [--in-hand-only]
//                         [--no-edge-bias]   (the joint pose without issue 14's correction)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/sim/camera_pipeline.hpp"
#include "core/sim/cube_renderer.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/marker_detector.hpp"
#include "core/vision/marker_pose.hpp"
#include "tests/support/in_hand_frames.hpp"

namespace {

using cubexr::vision::CameraIntrinsics;
using cubexr::vision::CubeModel;
using cubexr::vision::MarkerObservation;
using cubexr::vision::PoseEstimate;

struct Errors {
  std::vector<double> position_mm, orientation_deg;
  int found = 0, expected = 0;
  int false_positives = 0;
  void add(const Eigen::Isometry3d& truth, const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
    position_mm.push_back((p - truth.translation()).norm() * 1e3);
    orientation_deg.push_back(
        q.normalized().angularDistance(Eigen::Quaterniond(truth.linear())) * 180.0 /
        std::numbers::pi);
  }
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(idx));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Eigen::Isometry3d random_pose(std::mt19937_64& rng, double z_m, const CameraIntrinsics& cam) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  // Cube centre projected inside the central 60 % of the image.
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const double x = u(rng) * cam.width / cam.fx() * z_m;
  const double y = u(rng) * cam.height / cam.fy() * z_m;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, z_m);
  return t;
}

// A marker's apparent size: the square root of its image area (a face seen obliquely along its
// diagonal keeps long sides but becomes a sliver).
double size_px(const std::array<cv::Point2d, 4>& c) {
  std::vector<cv::Point2f> quad;
  for (const auto& p : c) quad.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  return std::sqrt(cv::contourArea(quad));
}

// Angle between a face's outward normal and its direction to the camera.
double view_angle_rad(const Eigen::Isometry3d& T_C_B, const CubeModel& model,
                      const cubexr::vision::CubeFace& face) {
  const Eigen::Vector3d n_C = T_C_B.linear() * face.normal_B;
  const Eigen::Vector3d to_camera = -(T_C_B * model.face_centre_B(face)).normalized();
  return std::acos(std::clamp(n_C.dot(to_camera), -1.0, 1.0));
}

// Markers counted for the detection rate: at least 20 px and seen within 70° of their normal
// (the cube pose does not use faces seen more obliquely: CubePoseParams::max_view_angle_rad).
constexpr double kMinMarkerPx = 20.0;
constexpr double kMaxViewAngleRad = 70.0 * std::numbers::pi / 180.0;

struct Options {
  int poses = 200;
  uint64_t seed = 1;
  double blur_px = 0.6;
  double noise_grey = 2.0;
  double gamma = 2.2;
  int in_hand_frames = 100;  // per condition
  bool in_hand_only = false;
  bool edge_bias = true;  // --no-edge-bias: the fixed-gamma refinement (before issue 14)
};

struct Bin {
  double z_min, z_max;
};

// One evaluation pass over a list of poses; per-marker methods score each true visible marker
// of at least 20 px seen within 70° of its normal.
struct Methods {
  Errors cube, aruco_ippe, stock, seed_homography;
};

// Stock OpenCV's markers: cv::aruco::detectMarkers with the given parameters, its corners as is.
std::vector<MarkerObservation> stock_markers(const cv::Mat& image,
                                             const cv::Ptr<cv::aruco::Dictionary>& dict,
                                             const cv::Ptr<cv::aruco::DetectorParameters>& params) {
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(image, dict, corners, ids, params);
  std::vector<MarkerObservation> stock;
  for (size_t i = 0; i < ids.size(); ++i) {
    MarkerObservation m;
    m.id = ids[i];
    for (size_t c = 0; c < 4; ++c) m.corners_px[c] = cv::Point2d(corners[i][c]);
    stock.push_back(m);
  }
  return stock;
}

void evaluate(const Options& o, const std::vector<Eigen::Isometry3d>& poses, Methods& out,
              uint64_t seed_offset) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900.0);
  const CubeModel cube = CubeModel::default_model();
  CubeModel seed_cube = cube;
  seed_cube.family = cubexr::vision::parse_marker_family("seed:cubexr256");

  const cubexr::sim::CubeRenderer renderer(cube, cam);
  const cubexr::sim::CubeRenderer seed_renderer(seed_cube, cam);
  cubexr::vision::CubeDetectorParams params;
  params.markers.gamma = o.gamma;
  params.edge_bias.enabled = o.edge_bias;
  cubexr::vision::CubeDetector detector(cube, cam, params);
  auto aruco = cubexr::vision::make_marker_detector(cube.family, params.markers, &cam);
  auto seed = cubexr::vision::make_marker_detector(seed_cube.family, params.markers, &cam);

  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto stock_params = cv::aruco::DetectorParameters::create();
  stock_params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  const double s = cube.marker_size_m;

  cubexr::sim::RenderParams rp;
  rp.gamma = o.gamma;
  rp.blur_px = o.blur_px;
  rp.read_noise = o.noise_grey / 255.0;

  std::vector<MarkerObservation> found;
  for (size_t k = 0; k < poses.size(); ++k) {
    const Eigen::Isometry3d& T_C_B = poses[k];
    rp.seed = o.seed * 1000003 + seed_offset + k;
    const cv::Mat image = renderer.render(T_C_B, rp);
    const auto truth = renderer.visible_markers(T_C_B, rp);

    // Joint cube pose.
    const auto& d = detector.detect(image);
    ++out.cube.expected;
    if (d.pose.ok) {
      ++out.cube.found;
      out.cube.add(T_C_B, d.pose.q_C_B, d.pose.p_C_B);
    }

    const auto score_markers = [&](const std::vector<MarkerObservation>& markers, Errors& e,
                                   const CubeModel& model,
                                   const std::function<bool(const MarkerObservation&,
                                                            Eigen::Quaterniond&,
                                                            Eigen::Vector3d&)>& pose_of) {
      for (const auto& t : truth) {
        if (size_px(t.corners_px) < kMinMarkerPx ||
            view_angle_rad(T_C_B, model, *model.face_for_marker(t.id)) > kMaxViewAngleRad) {
          continue;
        }
        ++e.expected;
        for (const auto& m : markers) {
          if (m.id != t.id) continue;
          ++e.found;
          Eigen::Quaterniond q;
          Eigen::Vector3d p;
          if (pose_of(m, q, p)) e.add(T_C_B * model.T_B_M(*model.face_for_marker(t.id)), q, p);
          break;
        }
      }
      for (const auto& m : markers) {
        bool real = false;
        for (const auto& t : truth) real = real || t.id == m.id;
        if (!real) ++e.false_positives;  // an id that is not in view
      }
    };
    const auto ippe = [&](const MarkerObservation& m, Eigen::Quaterniond& q, Eigen::Vector3d& p) {
      const auto sols = cubexr::vision::marker_pose_ippe(m, s, cam);
      if (sols.empty()) return false;
      q = sols.front().q_C_B;
      p = sols.front().p_C_B;
      return true;
    };
    aruco->detect(image, found);
    score_markers(found, out.aruco_ippe, cube, ippe);

    // Stock OpenCV.
    score_markers(stock_markers(image, dict, stock_params), out.stock, cube, ippe);

    // The seed's marker and method.
    const cv::Mat seed_image = seed_renderer.render(T_C_B, rp);
    seed->detect(seed_image, found);
    score_markers(found, out.seed_homography, seed_cube,
                  [&](const MarkerObservation& m, Eigen::Quaterniond& q, Eigen::Vector3d& p) {
                    const PoseEstimate e = cubexr::vision::marker_pose_homography(m, s, cam);
                    q = e.q_C_B;
                    p = e.p_C_B;
                    return e.ok;
                  });
  }
}

void print_row(const char* label, const Errors& e) {
  std::printf("| %s | %.1f %% | %.3f | %.3f | %.3f | %.3f | %d |\n", label,
              e.expected > 0 ? 100.0 * e.found / e.expected : 0.0,
              percentile(e.position_mm, 0.5), percentile(e.position_mm, 0.95),
              percentile(e.orientation_deg, 0.5), percentile(e.orientation_deg, 0.95),
              e.false_positives);
}

void print_header(const char* title) {
  std::printf("\n%s\n\n", title);
  std::printf("| method | detected (cube: frames; per marker: markers >= 20 px, <= 70°) | pos. median (mm) | pos. p95 (mm) | orient. median (°) | orient. p95 (°) | false pos. |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
}


// The cube's pose from stock OpenCV: detectMarkers (CORNER_REFINE_SUBPIX) and one solvePnP
// (iterative; SQPnP in OpenCV 4.6 often returned a flipped pose here) over the corners of every
// cube marker found (the baseline).
bool stock_cube_pose(const cv::Mat& image, const CubeModel& cube, const CameraIntrinsics& cam,
                     Eigen::Quaterniond& q, Eigen::Vector3d& p) {
  static const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  static const auto params = [] {
    auto d = cv::aruco::DetectorParameters::create();
    d->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    return d;
  }();
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(image, dict, corners, ids, params);
  std::vector<cv::Point3d> p_B;
  std::vector<cv::Point2d> px;
  for (size_t i = 0; i < ids.size(); ++i) {
    const cubexr::vision::CubeFace* face = cube.face_for_marker(ids[i]);
    if (face == nullptr) continue;
    const auto c_B = cube.marker_corners_B(*face);
    for (size_t k = 0; k < 4; ++k) {
      p_B.emplace_back(c_B[k].x(), c_B[k].y(), c_B[k].z());
      px.emplace_back(corners[i][k]);
    }
  }
  if (p_B.size() < 4) return false;
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(p_B, px, cam.camera_matrix, cam.distortion, rvec, tvec, false,
                    cv::SOLVEPNP_ITERATIVE)) {
    return false;
  }
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d R_e;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) R_e(r, k) = R(r, k);
  }
  q = Eigen::Quaterniond(R_e);
  p = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return true;
}

// Issue 14's conditions at 0.5 m (tests/support/in_hand_frames.hpp): two finger bars across the
// cube; linear motion blur of 0-20 px over a 10 ms exposure. Per method: frames with a pose, and
// the errors of those poses; "wrong" counts poses off by more than 20 mm or 5°.
void in_hand(const Options& o) {
  namespace ts = cubexr::test_support;
  using cubexr::vision::CubeDetector;
  using cubexr::vision::CubeDetectorParams;
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900.0);
  const CubeModel cube = CubeModel::default_model();
  const cubexr::sim::CubeRenderer renderer(cube, cam);
  CubeDetectorParams params;
  params.markers.gamma = o.gamma;
  CubeDetector edges(cube, cam, params);
  CubeDetectorParams rois_only = params;
  rois_only.edge_tracking = false;
  CubeDetector rois(cube, cam, rois_only);
  CubeDetector frame_by_frame(cube, cam, params);
  constexpr double kDegree = std::numbers::pi / 180.0;

  for (const bool blur : {false, true}) {
    std::mt19937_64 rng(o.seed * 7727 + (blur ? 1 : 0));
    std::uniform_real_distribution<double> smear(0.0, 20.0);
    Errors e_edges, e_rois, e_fbf, e_stock;
    int wrong[4] = {0, 0, 0, 0};
    const auto score = [&](Errors& e, int& w, bool ok, const Eigen::Isometry3d& truth,
                           const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
      ++e.expected;
      if (!ok) return;
      ++e.found;
      e.add(truth, q, p);
      if (e.position_mm.back() > 20.0 || e.orientation_deg.back() > 5.0) ++w;
    };
    for (int i = 0; i < o.in_hand_frames; ++i) {
      const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam);
      cubexr::sim::RenderParams rp;
      rp.gamma = o.gamma;
      rp.blur_px = o.blur_px;
      rp.read_noise = o.noise_grey / 255.0;
      rp.seed = o.seed * 1000033 + static_cast<uint64_t>(i) + (blur ? 500000 : 0);
      std::optional<cubexr::vision::ExposureMotion> predicted_motion;
      if (blur) {
        const auto motion = ts::motion_with_smear(smear(rng), 0.010, truth, cam, rng);
        ts::apply_motion(rp, motion);
        predicted_motion = motion;  // the fusion's velocities, 10 % off
        predicted_motion->v_C_m_s *= 1.1;
        predicted_motion->w_C_rad_s *= 0.9;
      }
      cv::Mat image = renderer.render(truth, rp);
      if (!blur) ts::draw_finger_bars(image, truth, cam, cube.edge_m, rng);
      const Eigen::Isometry3d predicted = ts::perturbed(truth, 0.010, 3.0 * kDegree, rng);

      const auto& d = edges.detect(image, predicted, std::nullopt, predicted_motion);
      score(e_edges, wrong[0], d.pose.ok, truth, d.pose.q_C_B, d.pose.p_C_B);
      const auto& r = rois.detect(image, predicted);
      score(e_rois, wrong[1], r.pose.ok, truth, r.pose.q_C_B, r.pose.p_C_B);
      const auto& f = frame_by_frame.detect(image);
      score(e_fbf, wrong[2], f.pose.ok, truth, f.pose.q_C_B, f.pose.p_C_B);
      Eigen::Quaterniond q;
      Eigen::Vector3d p;
      const bool stock_ok = stock_cube_pose(image, cube, cam, q, p);
      score(e_stock, wrong[3], stock_ok, truth, q, p);
    }
    std::printf("\n### In the hand, 0.5 m, %d frames: %s\n\n", o.in_hand_frames,
                blur ? "linear motion blur 0-20 px (10 ms exposure)"
                     : "two finger-wide bars (15-20 mm) across the cube");
    std::printf("| method | frames with a pose | pos. median (mm) | pos. p95 (mm) | orient. median (°) | orient. p95 (°) | wrong (> 20 mm or > 5°) |\n");
    std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    const auto row = [](const char* label, const Errors& e, int w) {
      std::printf("| %s | %.1f %% | %.3f | %.3f | %.3f | %.3f | %d |\n", label,
                  e.expected > 0 ? 100.0 * e.found / e.expected : 0.0,
                  percentile(e.position_mm, 0.5), percentile(e.position_mm, 0.95),
                  percentile(e.orientation_deg, 0.5), percentile(e.orientation_deg, 0.95), w);
    };
    row(blur ? "tracking mode, edge fit (prior 10 mm / 3° off, velocities 10 % off)"
             : "tracking mode, edge fit (prior 10 mm / 3° off)",
        e_edges, wrong[0]);
    row("tracking mode, markers in ROIs only (issue 4; before)", e_rois, wrong[1]);
    row("frame by frame (project detector, full frame)", e_fbf, wrong[2]);
    row("stock OpenCV detectMarkers SUBPIX + solvePnP over the cube's markers", e_stock, wrong[3]);
    std::fflush(stdout);
  }
}

// Issue 14: any tone curve. The same random poses at 0.5 m through cameras whose tone curve is
// linear, gamma 2.2 or sRGB, each without and with a webcam's sharpening (unsharp mask 0.8,
// radius 1.5 px, on the encoded image), detected with default settings (the linearisation
// assumes gamma 2.2): the project's detector (edge bias measured on each marker's pattern and
// removed), today's (the same without the edge-bias correction: the fixed-gamma refinement) and
// stock OpenCV (detectMarkers + CORNER_REFINE_SUBPIX, per-marker IPPE and the joint cube pose
// from its corners).
void tone_curve_section(const Options& o, const CameraIntrinsics& cam) {
  const CubeModel cube = CubeModel::default_model();
  const cubexr::sim::CubeRenderer renderer(cube, cam);
  std::mt19937_64 rng(o.seed * 7 + 14);
  const int n_poses = std::max(1, o.poses / 2);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n_poses; ++i) poses.push_back(random_pose(rng, 0.5, cam));

  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto stock_params = cv::aruco::DetectorParameters::create();
  stock_params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;

  std::printf("\n### Any tone curve (issue 14): %d random poses at 0.5 m, default settings "
              "(linearisation gamma 2.2), blur %.1f px, noise %.1f grey levels\n\n",
              n_poses, o.blur_px, o.noise_grey);
  std::printf("| tone curve | sharpening | method | detected (frames) | pos. median (mm) | pos. p95 (mm) "
              "| orient. median (°) | orient. p95 (°) | edge bias (px, median of frames) |\n");
  std::printf("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  const cubexr::sim::ToneCurve curves[] = {cubexr::sim::ToneCurve::linear(),
                                          cubexr::sim::ToneCurve::power(2.2),
                                          cubexr::sim::ToneCurve::srgb()};
  for (const auto& curve : curves) {
    for (const double sharpen : {0.0, 0.8}) {
      cubexr::sim::RenderParams rp;
      rp.blur_px = o.blur_px;
      cubexr::sim::CameraPipelineParams camera;
      camera.tone = curve;
      camera.read_noise = o.noise_grey / 255.0;
      camera.sharpen_amount = sharpen;
      camera.sharpen_radius_px = 1.5;
      rp.camera = camera;

      cubexr::vision::CubeDetector project(cube, cam);
      cubexr::vision::CubeDetectorParams today_params;
      today_params.edge_bias.enabled = false;
      cubexr::vision::CubeDetector today(cube, cam, today_params);
      Errors e_project, e_today, e_stock_joint, e_stock_ippe;
      std::vector<double> bias_px;
      for (size_t k = 0; k < poses.size(); ++k) {
        const Eigen::Isometry3d& T_C_B = poses[k];
        rp.seed = o.seed * 1000003 + 900000 + k;
        const cv::Mat image = renderer.render(T_C_B, rp);
        const auto score = [&](const PoseEstimate& pose, Errors& e) {
          ++e.expected;
          if (!pose.ok) return;
          ++e.found;
          e.add(T_C_B, pose.q_C_B, pose.p_C_B);
        };
        score(project.detect(image).pose, e_project);
        if (project.edge_bias().frame_estimate().valid) {
          bias_px.push_back(project.edge_bias().frame_estimate().bias_px);
        }
        score(today.detect(image).pose, e_today);

        const std::vector<MarkerObservation> stock = stock_markers(image, dict, stock_params);
        score(project.estimator().estimate(stock), e_stock_joint);
        for (const auto& m : stock) {
          const auto* face = cube.face_for_marker(m.id);
          if (face == nullptr) continue;
          const auto sols = cubexr::vision::marker_pose_ippe(m, cube.marker_size_m, cam);
          ++e_stock_ippe.expected;
          if (sols.empty()) continue;
          ++e_stock_ippe.found;
          e_stock_ippe.add(T_C_B * cube.T_B_M(*face), sols.front().q_C_B, sols.front().p_C_B);
        }
      }
      const std::string curve_name = curve.name();
      const char* sharp = sharpen > 0 ? "0.8, 1.5 px" : "none";
      const auto row = [&](const char* method, const Errors& e, double bias) {
        std::printf("| %s | %s | %s | %.1f %% | %.3f | %.3f | %.3f | %.3f | ", curve_name.c_str(),
                    sharp, method, e.expected > 0 ? 100.0 * e.found / e.expected : 0.0,
                    percentile(e.position_mm, 0.5), percentile(e.position_mm, 0.95),
                    percentile(e.orientation_deg, 0.5), percentile(e.orientation_deg, 0.95));
        if (std::isnan(bias)) {
          std::printf("|\n");
        } else {
          std::printf("%+.3f |\n", bias);
        }
      };
      row("**project** (edge bias removed)", e_project, percentile(bias_px, 0.5));
      row("today (fixed gamma 2.2)", e_today, NAN);
      row("stock OpenCV SUBPIX, joint cube pose", e_stock_joint, NAN);
      row("stock OpenCV SUBPIX + IPPE, per marker (markers found)", e_stock_ippe, NAN);
      std::fflush(stdout);
    }
  }
}
}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() { return i + 1 < argc ? std::atof(argv[++i]) : 0.0; };
    if (a == "--poses") o.poses = static_cast<int>(next());
    else if (a == "--seed") o.seed = static_cast<uint64_t>(next());
    else if (a == "--blur") o.blur_px = next();
    else if (a == "--noise") o.noise_grey = next();
    else if (a == "--gamma") o.gamma = next();
    else if (a == "--in-hand") o.in_hand_frames = static_cast<int>(next());
    else if (a == "--in-hand-only") o.in_hand_only = true;
    else if (a == "--no-edge-bias") o.edge_bias = false;
    else {
      std::printf("usage: %s [--poses N] [--seed S] [--blur PX] [--noise GREY] [--gamma G] "
                  "[--in-hand N] [--in-hand-only] [--no-edge-bias]\n",
                  argv[0]);
      return a == "--help" ? 0 : 2;
    }
  }
  std::printf("## Cube pose from rendered frames (1280x720, f = 900 px, blur %.1f px, noise %.1f "
              "grey levels, gamma %.1f, seed %llu)\n",
              o.blur_px, o.noise_grey, o.gamma, static_cast<unsigned long long>(o.seed));
  if (o.in_hand_only) {
    in_hand(o);
    return 0;
  }
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900.0);
  std::mt19937_64 rng(o.seed);

  // At 0.5 m: the target (joint cube pose: median <= 0.3 mm, p95 <= 1 mm and <= 0.3°).
  std::vector<Eigen::Isometry3d> at_half_metre;
  for (int i = 0; i < o.poses; ++i) at_half_metre.push_back(random_pose(rng, 0.5, cam));
  Methods half;
  evaluate(o, at_half_metre, half, 0);
  char title[160];
  std::snprintf(title, sizeof title, "### %d random poses at 0.5 m", o.poses);
  print_header(title);
  print_row("joint cube pose (project)", half.cube);
  print_row("ArUco + IPPE, per marker (project detector)", half.aruco_ippe);
  print_row("stock OpenCV aruco SUBPIX + IPPE, per marker", half.stock);
  print_row("seed marker + homography (eq. 2.6-2.7), per marker", half.seed_homography);

  in_hand(o);
  tone_curve_section(o, cam);

  // Marker-free images: background clutter only (the cube is out of view).
  {
    const CubeModel cube = CubeModel::default_model();
    CubeModel seed_cube = cube;
    seed_cube.family = cubexr::vision::parse_marker_family("seed:cubexr256");
    const cubexr::sim::CubeRenderer renderer(cube, cam);
    cubexr::vision::DetectorParams dp;
    dp.gamma = o.gamma;
    auto aruco = cubexr::vision::make_marker_detector(cube.family, dp, &cam);
    auto seed = cubexr::vision::make_marker_detector(seed_cube.family, dp, &cam);
    cubexr::sim::RenderParams rp;
    rp.gamma = o.gamma;
    rp.blur_px = o.blur_px;
    rp.read_noise = o.noise_grey / 255.0;
    rp.background_clutter = true;
    Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
    away.translation() = Eigen::Vector3d(50.0, 0.0, 1.0);
    int aruco_fp = 0, seed_fp = 0;
    std::vector<MarkerObservation> found;
    const int n = 50;
    for (int i = 0; i < n; ++i) {
      rp.seed = o.seed * 7919 + static_cast<uint64_t>(i);
      const cv::Mat image = renderer.render(away, rp);
      aruco->detect(image, found);
      aruco_fp += static_cast<int>(found.size());
      seed->detect(image, found);
      seed_fp += static_cast<int>(found.size());
    }
    std::printf("\n### %d marker-free cluttered images: %d ArUco and %d seed-marker detections "
                "(false positives)\n", n, aruco_fp, seed_fp);
  }

  // Against distance.
  const Bin bins[] = {{0.3, 0.5}, {0.5, 0.7}, {0.7, 1.0}, {1.0, 1.5}};
  std::uniform_real_distribution<double> z(0.3, 1.5);
  std::vector<Eigen::Isometry3d> spread;
  for (int i = 0; i < o.poses; ++i) spread.push_back(random_pose(rng, z(rng), cam));
  for (const Bin& b : bins) {
    std::vector<Eigen::Isometry3d> in_bin;
    for (const auto& p : spread) {
      if (p.translation().z() >= b.z_min && p.translation().z() < b.z_max + 1e-9) in_bin.push_back(p);
    }
    Methods m;
    evaluate(o, in_bin, m, 500000);
    std::snprintf(title, sizeof title, "### %zu random poses at %.1f-%.1f m", in_bin.size(), b.z_min,
                  b.z_max);
    print_header(title);
    print_row("joint cube pose (project)", m.cube);
    print_row("ArUco + IPPE, per marker (project detector)", m.aruco_ippe);
    print_row("stock OpenCV aruco SUBPIX + IPPE, per marker", m.stock);
    print_row("seed marker + homography (eq. 2.6-2.7), per marker", m.seed_homography);
    std::fflush(stdout);
  }
  return 0;
}
