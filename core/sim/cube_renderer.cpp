// The synthetic camera's renderer (cube_renderer.hpp): a ray tracer, so the geometry is exact.
//
// Every output pixel is integrated over supersample^2 sub-pixel samples (an n-rooks grid, see
// render(); OpenCV's pixel convention: pixel (i, j) covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]).
// Each sample's distorted position is mapped to its undistorted ray (through a ray map of the
// pixel corners, precomputed once per renderer and interpolated bilinearly inside the pixel: the
// distortion is smooth enough that this is exact to ~1e-3 px), intersected with the cube's front
// faces, and shaded with the face texture (bilinear, 48 texels per marker cell, so the 50 % level
// of a printed edge lies exactly on the edge). Only the cube's projected bounding box is traced:
// the other pixels see only the background. Then occluders, optical blur, and the camera's
// pipeline (camera_pipeline.hpp).
#include "core/sim/cube_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/sim/capsule.hpp"
#include "core/sim/rng.hpp"
#include "core/vision/marker_image.hpp"

namespace cubexr::sim {
namespace {

// Texture resolution: texels per marker cell. Enough that the bilinear ramp at a printed edge
// (one texel) stays far below a pixel at the closest benchmark distance.
constexpr int kTexelsPerCell = 48;
// Points per cube edge projected to bound the cube's image (edges curve under distortion).
constexpr int kEdgeSamples = 16;
// Margin around the projected cube, pixels (sub-pixel samples reach half a pixel out).
constexpr int kBoxMarginPx = 2;
// Samples per marker side for the hand's coverage of a marker (visible_markers).
constexpr int kCoverageGrid = 20;

// One face of the cube at one sub-pose, in the camera frame, ready for ray intersection.
struct FaceSetup {
  Eigen::Vector3d n, u, v;  // outward normal, marker right, marker up (camera frame)
  double n_dot_c = 0, u_dot_c = 0, v_dot_c = 0;  // the same axes dotted with the face centre
  double shade = 1;                              // ambient + diffuse * max(0, n . l)
  const cv::Mat* texture = nullptr;
};

// One capsule of the hand at one sub-pose, in the camera frame.
struct CapsuleSetup {
  Capsule capsule;
  // The rays (x/z, y/z) that can meet it: the projection of its bounding box (all in front of
  // the camera), a cheap first test. Empty (min > max) when it reaches behind the camera: then
  // every ray is tested.
  double rx_min = 1, rx_max = -1, ry_min = 1, ry_max = -1;
  bool bounded = false;
};

// The skin's texture: a sum of plane waves fixed in B, cos(k_B . p_B + phase); per sub-pose the
// wave vectors and phases in C, so that k_C . p_C + phase_C is the same value.
constexpr int kSkinWaves = 3;
struct SkinWave {
  Eigen::Vector3d k;
  double phase = 0;
};

// The front faces of the cube (at most three) and the hand at one pose.
struct PoseSetup {
  std::vector<FaceSetup> faces;
  std::vector<CapsuleSetup> capsules;
  std::array<SkinWave, kSkinWaves> skin_waves{};
};

// A band of image rows read out at one time (rolling shutter; the whole image without) and the
// sub-poses of its exposure.
struct Band {
  int row_begin = 0, row_end = 0;
  std::vector<Eigen::Isometry3d> poses;
  std::vector<PoseSetup> setups;
};

// Face-local coordinates -> texture coordinates (texel centres at integers).
struct TextureMap {
  double texel_m = 0;      // texel side, metres
  double marker_half = 0;  // half the marker side, metres
  double margin = 0;       // texels from the texture's edge to the marker's
};

void check_params(const RenderParams& p) {
  if (p.supersample < 1) {
    throw std::invalid_argument("render: supersample " + std::to_string(p.supersample) +
                                ": expected >= 1");
  }
  if (!p.camera && !(p.gamma > 0)) throw std::invalid_argument("render: gamma must be > 0");
  if (p.motion_samples < 1) throw std::invalid_argument("render: motion_samples must be >= 1");
  if (p.blur_px < 0 || p.read_noise < 0 || p.shot_noise < 0 || p.exposure_s < 0) {
    throw std::invalid_argument("render: blur_px, read_noise, shot_noise and exposure_s must be >= 0");
  }
  if (!(p.readout_s >= 0)) throw std::invalid_argument("render: readout_s must be >= 0");
  if (p.readout_bands < 1) throw std::invalid_argument("render: readout_bands must be >= 1");
  for (const Capsule& c : p.hand.capsules_B) {
    if (!(c.radius_m > 0) || !c.a.allFinite() || !c.b.allFinite()) {
      throw std::invalid_argument("render: hand capsules need finite ends and a radius > 0");
    }
  }
}

// The cube at time t (s) from T_C_B's, turning about its own centre at w_C and moving at v_C.
Eigen::Isometry3d pose_at(const Eigen::Isometry3d& T_C_B, const RenderParams& p, double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double angle = p.w_C_rad_s.norm() * t;
  const Eigen::Matrix3d dR =
      angle > 0 ? Eigen::AngleAxisd(angle, p.w_C_rad_s.normalized()).toRotationMatrix()
                : Eigen::Matrix3d::Identity();
  T.linear() = dR * T_C_B.linear();
  T.translation() = T_C_B.translation() + p.v_C_m_s * t;
  return T;
}

bool is_moving(const RenderParams& p) { return p.w_C_rad_s.norm() > 0 || p.v_C_m_s.norm() > 0; }

// Readout time of image row y relative to the middle row (rolling shutter; 0 without).
double row_time(const RenderParams& p, double y, int height) {
  return p.readout_s > 0 ? p.readout_s * ((y + 0.5) / height - 0.5) : 0.0;
}

// The sub-poses of an exposure centred `t_mid` after T_C_B's time (one without motion).
std::vector<Eigen::Isometry3d> sub_poses(const Eigen::Isometry3d& T_C_B, const RenderParams& p,
                                         double exposure_s, double t_mid) {
  const bool moving = is_moving(p);
  const int count = moving && exposure_s > 0 ? p.motion_samples : 1;
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double t = count > 1 ? exposure_s * ((k + 0.5) / count - 0.5) : 0.0;
    poses.push_back(moving ? pose_at(T_C_B, p, t_mid + t) : T_C_B);
  }
  return poses;
}

// The image's row bands: one (the global shutter) unless the readout takes time and the cube moves.
std::vector<Band> make_bands(const Eigen::Isometry3d& T_C_B, const RenderParams& p,
                             double exposure_s, int height) {
  const int count = p.readout_s > 0 && is_moving(p) ? std::min(p.readout_bands, height) : 1;
  std::vector<Band> bands(static_cast<size_t>(count));
  for (int b = 0; b < count; ++b) {
    Band& band = bands[static_cast<size_t>(b)];
    band.row_begin = static_cast<int>(static_cast<int64_t>(height) * b / count);
    band.row_end = static_cast<int>(static_cast<int64_t>(height) * (b + 1) / count);
    const double centre_row = 0.5 * (band.row_begin + band.row_end) - 0.5;
    band.poses = sub_poses(T_C_B, p, exposure_s, row_time(p, centre_row, height));
  }
  return bands;
}

std::array<SkinWave, kSkinWaves> skin_waves_B(uint64_t seed) {
  std::array<SkinWave, kSkinWaves> waves{};
  Rng rng(mix_seed(seed, 0x5c1u));
  for (SkinWave& w : waves) {
    // Wavelengths of 1.5-6 mm (creases and pores are finer than a pixel at 0.5 m; these are the
    // blotches and folds a camera resolves), random directions.
    const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    w.k = dir * (2 * std::numbers::pi / rng.uniform(0.0015, 0.006));
    w.phase = rng.uniform(0, 2 * std::numbers::pi);
  }
  return waves;
}

PoseSetup setup_pose(const vision::CubeModel& model, const std::vector<cv::Mat>& textures,
                     const Eigen::Isometry3d& T_C_B, const RenderParams& p,
                     const std::array<SkinWave, kSkinWaves>& waves_B) {
  PoseSetup setup;
  for (const Capsule& c : p.hand.capsules_B) {
    CapsuleSetup cs;
    cs.capsule = {T_C_B * c.a, T_C_B * c.b, c.radius_m};
    const Eigen::Vector3d r = Eigen::Vector3d::Constant(c.radius_m);
    const Eigen::Vector3d lo = cs.capsule.a.cwiseMin(cs.capsule.b) - r;
    const Eigen::Vector3d hi = cs.capsule.a.cwiseMax(cs.capsule.b) + r;
    cs.bounded = lo.z() > 1e-6;
    if (cs.bounded) {
      // x / z over the box is extreme at its corners.
      cs.rx_min = std::min({lo.x() / lo.z(), lo.x() / hi.z(), hi.x() / lo.z(), hi.x() / hi.z()});
      cs.rx_max = std::max({lo.x() / lo.z(), lo.x() / hi.z(), hi.x() / lo.z(), hi.x() / hi.z()});
      cs.ry_min = std::min({lo.y() / lo.z(), lo.y() / hi.z(), hi.y() / lo.z(), hi.y() / hi.z()});
      cs.ry_max = std::max({lo.y() / lo.z(), lo.y() / hi.z(), hi.y() / lo.z(), hi.y() / hi.z()});
    }
    setup.capsules.push_back(cs);
  }
  for (size_t i = 0; i < waves_B.size(); ++i) {
    // k_B . p_B with p_B = R_C_B^T (p_C - t): k_C = R_C_B k_B, phase_C = phase - k_C . t.
    setup.skin_waves[i].k = T_C_B.linear() * waves_B[i].k;
    setup.skin_waves[i].phase = waves_B[i].phase - setup.skin_waves[i].k.dot(T_C_B.translation());
  }
  const Eigen::Matrix3d R = T_C_B.linear();
  for (size_t i = 0; i < model.faces.size(); ++i) {
    const vision::CubeFace& face = model.faces[i];
    FaceSetup f;
    f.n = R * face.normal_B;
    const Eigen::Vector3d c = T_C_B * model.face_centre_B(face);
    f.n_dot_c = f.n.dot(c);
    if (f.n_dot_c >= 0) continue;  // back face: n . (camera - centre) <= 0
    f.u = R * face.u_B;
    f.v = R * face.v_B;
    f.u_dot_c = f.u.dot(c);
    f.v_dot_c = f.v.dot(c);
    f.shade = p.ambient + p.diffuse * std::max(0.0, f.n.dot(p.light_dir_C.normalized()));
    f.texture = &textures[i];
    setup.faces.push_back(f);
  }
  return setup;
}

float bilinear(const cv::Mat& texture, double x, double y) {
  const int max_x = texture.cols - 1, max_y = texture.rows - 1;
  x = std::clamp(x, 0.0, static_cast<double>(max_x));
  y = std::clamp(y, 0.0, static_cast<double>(max_y));
  const int x0 = std::min(static_cast<int>(x), max_x - 1);
  const int y0 = std::min(static_cast<int>(y), max_y - 1);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = texture.ptr<float>(y0) + x0;
  const float* r1 = texture.ptr<float>(y0 + 1) + x0;
  const double top = r0[0] + fx * (r0[1] - r0[0]);
  const double bottom = r1[0] + fx * (r1[1] - r1[0]);
  return static_cast<float>(top + fy * (bottom - top));
}

// Radiance along the ray (rx, ry, 1) at one sub-pose, or `background` when it misses the cube.
double trace(const PoseSetup& pose, const TextureMap& map, double half_edge, double rx, double ry,
             double background, const RenderParams& p) {
  double nearest = std::numeric_limits<double>::infinity();
  double radiance = background;
  for (const FaceSetup& f : pose.faces) {
    const double dn = f.n.x() * rx + f.n.y() * ry + f.n.z();
    if (dn >= 0) continue;  // the ray leaves through this plane
    const double s = f.n_dot_c / dn;  // ray parameter (depth z) of the plane hit
    if (s <= 0 || s >= nearest) continue;
    const double a = s * (f.u.x() * rx + f.u.y() * ry + f.u.z()) - f.u_dot_c;
    if (std::abs(a) > half_edge) continue;
    const double b = s * (f.v.x() * rx + f.v.y() * ry + f.v.z()) - f.v_dot_c;
    if (std::abs(b) > half_edge) continue;
    nearest = s;
    // Texel (i, j) covers [i, i + 1]: its centre is at i + 0.5; row 0 is the marker's top (+v).
    const double tx = map.margin + (a + map.marker_half) / map.texel_m - 0.5;
    const double ty = map.margin + (map.marker_half - b) / map.texel_m - 0.5;
    const double white = bilinear(*f.texture, tx, ty);
    radiance = (p.black_albedo + (p.white_albedo - p.black_albedo) * white) * f.shade;
  }
  if (pose.capsules.empty()) return radiance;
  // The hand: the nearest capsule in front of whatever the ray hit (the depth test).
  const Eigen::Vector3d d(rx, ry, 1.0);
  const Capsule* hit = nullptr;
  Eigen::Vector3d normal;
  for (const CapsuleSetup& c : pose.capsules) {
    if (c.bounded && (rx < c.rx_min || rx > c.rx_max || ry < c.ry_min || ry > c.ry_max)) continue;
    double s = 0;
    Eigen::Vector3d n;
    if (intersect_capsule(c.capsule, Eigen::Vector3d::Zero(), d, s, n) && s < nearest) {
      nearest = s;
      normal = n;
      hit = &c.capsule;
    }
  }
  if (hit == nullptr) return radiance;
  const Eigen::Vector3d point = nearest * d;
  double texture = 0;
  for (const SkinWave& w : pose.skin_waves) texture += std::cos(w.k.dot(point) + w.phase);
  const double albedo =
      p.hand.skin_albedo * std::max(0.0, 1.0 + p.hand.skin_texture * texture / std::sqrt(0.5 * kSkinWaves));
  return albedo * (p.ambient + p.diffuse * std::max(0.0, normal.dot(p.light_dir_C.normalized())));
}

cv::Mat make_background(const vision::CameraIntrinsics& in, const RenderParams& p) {
  cv::Mat background(in.height, in.width, CV_32F, cv::Scalar(p.background_linear));
  if (!p.background_clutter) return background;
  Rng rng(mix_seed(p.seed, 0xc1u));
  const int shapes = 60;
  const auto uniform_int = [&](int lo, int hi) {
    return lo + static_cast<int>(rng.uniform01() * (hi - lo + 1));
  };
  for (int i = 0; i < shapes; ++i) {
    const cv::Point centre(uniform_int(0, in.width - 1), uniform_int(0, in.height - 1));
    const int a = uniform_int(5, std::max(6, in.width / 8));
    const int b = uniform_int(5, std::max(6, in.height / 8));
    const cv::Scalar level(rng.uniform(0.03, 0.9));
    if (rng.uniform01() < 0.5) {
      cv::rectangle(background, centre - cv::Point(a, b), centre + cv::Point(a, b), level,
                    cv::FILLED);
    } else {
      cv::ellipse(background, centre, cv::Size(a, b), rng.uniform(0, 180), 0, 360, level,
                  cv::FILLED, cv::LINE_AA);
    }
  }
  return background;
}

// Points along the edges of the box [lo, hi] (in B) at pose T, appended to `points`; false when
// one is behind the camera.
bool box_edge_points(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     const Eigen::Isometry3d& T, std::vector<cv::Point3d>& points) {
  for (int axis = 0; axis < 3; ++axis) {
    for (int corner = 0; corner < 4; ++corner) {
      Eigen::Vector3d a, b;
      const int i1 = (axis + 1) % 3, i2 = (axis + 2) % 3;
      a[axis] = lo[axis];
      b[axis] = hi[axis];
      a[i1] = b[i1] = (corner & 1) ? hi[i1] : lo[i1];
      a[i2] = b[i2] = (corner & 2) ? hi[i2] : lo[i2];
      for (int k = 0; k <= kEdgeSamples; ++k) {
        const Eigen::Vector3d q = T * (a + (b - a) * (static_cast<double>(k) / kEdgeSamples));
        if (q.z() <= 1e-6) return false;
        points.emplace_back(q.x(), q.y(), q.z());
      }
    }
  }
  return true;
}

// Pixel rectangle containing the image of the cube and the hand at every sub-pose; the whole
// image when a point is behind the camera (the projection is then not bounded by the projected
// points).
cv::Rect scene_box(const vision::CubeModel& model, const vision::CameraIntrinsics& in,
                   const std::vector<Band>& bands, const RenderParams& p) {
  const cv::Rect image(0, 0, in.width, in.height);
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * model.edge_m);
  std::vector<cv::Point3d> points;
  for (const Band& band : bands) {
    for (const Eigen::Isometry3d& T : band.poses) {
      if (!box_edge_points(-half, half, T, points)) return image;
      for (const Capsule& c : p.hand.capsules_B) {
        const Eigen::Vector3d r = Eigen::Vector3d::Constant(c.radius_m);
        if (!box_edge_points(c.a.cwiseMin(c.b) - r, c.a.cwiseMax(c.b) + r, T, points)) return image;
      }
    }
  }
  std::vector<cv::Point2d> px;
  vision::project_points(in, points, px);
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const cv::Point2d& q : px) {
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  const auto clamp_to = [](double v, int lo, int hi) {
    return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
  };
  const int left = clamp_to(std::floor(x0) - kBoxMarginPx, 0, in.width);
  const int top = clamp_to(std::floor(y0) - kBoxMarginPx, 0, in.height);
  const int right = clamp_to(std::ceil(x1) + kBoxMarginPx + 1, 0, in.width);
  const int bottom = clamp_to(std::ceil(y1) + kBoxMarginPx + 1, 0, in.height);
  return cv::Rect(left, top, std::max(0, right - left), std::max(0, bottom - top));
}

void draw_occluders(cv::Mat& linear, const RenderParams& p) {
  const int n = std::max(4, p.supersample);
  for (const RenderParams::Occluder& o : p.occluders) {
    if (!(o.radius_px > 0)) continue;
    const cv::Rect box =
        cv::Rect(static_cast<int>(std::floor(o.centre_px.x - o.radius_px)) - 1,
                 static_cast<int>(std::floor(o.centre_px.y - o.radius_px)) - 1,
                 static_cast<int>(std::ceil(2 * o.radius_px)) + 3,
                 static_cast<int>(std::ceil(2 * o.radius_px)) + 3) &
        cv::Rect(0, 0, linear.cols, linear.rows);
    const double r2 = o.radius_px * o.radius_px;
    for (int y = box.y; y < box.y + box.height; ++y) {
      float* row = linear.ptr<float>(y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        int inside = 0;  // area coverage of the disc, by sub-pixel samples
        for (int sy = 0; sy < n; ++sy) {
          const double dy = y - 0.5 + (sy + 0.5) / n - o.centre_px.y;
          for (int sx = 0; sx < n; ++sx) {
            const double dx = x - 0.5 + (sx + 0.5) / n - o.centre_px.x;
            if (dx * dx + dy * dy <= r2) ++inside;
          }
        }
        const double cover = static_cast<double>(inside) / (n * n);
        row[x] = static_cast<float>((1 - cover) * row[x] + cover * o.linear);
      }
    }
  }
}

// Distance from a point to a convex quadrilateral (0 inside).
double distance_to_quad(const std::array<cv::Point2d, 4>& quad, cv::Point2d q) {
  bool inside = true;
  double best = std::numeric_limits<double>::infinity();
  double orientation = 0;
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d a = quad[i], b = quad[(i + 1) % 4];
    const cv::Point2d ab = b - a, aq = q - a;
    const double cross = ab.x * aq.y - ab.y * aq.x;
    if (i == 0) orientation = cross;
    if (cross * orientation < 0) inside = false;
    const double t = std::clamp(aq.dot(ab) / std::max(ab.dot(ab), 1e-12), 0.0, 1.0);
    best = std::min(best, cv::norm(q - (a + t * ab)));
  }
  return inside ? 0.0 : best;
}

}  // namespace

CubeRenderer::CubeRenderer(vision::CubeModel model, vision::CameraIntrinsics intrinsics)
    : model_(std::move(model)), intrinsics_(std::move(intrinsics)) {
  if (intrinsics_.width <= 0 || intrinsics_.height <= 0) {
    throw std::invalid_argument("CubeRenderer: image size must be positive");
  }
  if (!(model_.edge_m > 0) || !(model_.marker_size_m > 0) || model_.marker_size_m > model_.edge_m) {
    throw std::invalid_argument("CubeRenderer: expected 0 < marker size <= cube edge");
  }
  // Textures hold the fraction of white (1 white, 0 black), linear: RenderParams' albedos are
  // applied at render time. The marker is centred, the rest of the face white.
  const int cells = model_.family.cells();
  const int marker_texels = cells * kTexelsPerCell;
  const double texel_m = model_.marker_size_m / marker_texels;
  const int margin =
      static_cast<int>(std::ceil(0.5 * (model_.edge_m - model_.marker_size_m) / texel_m)) + 2;
  for (const vision::CubeFace& face : model_.faces) {
    cv::Mat texture(marker_texels + 2 * margin, marker_texels + 2 * margin, CV_32F,
                    cv::Scalar(1.0));
    cv::Mat marker;
    vision::marker_image(model_.family, face.marker_id, kTexelsPerCell)
        .convertTo(marker, CV_32F, 1.0 / 255.0);
    marker.copyTo(texture(cv::Rect(margin, margin, marker_texels, marker_texels)));
    face_textures_.push_back(texture);
  }
  if (intrinsics_.has_distortion()) {
    std::vector<cv::Point2d> corners;
    corners.reserve(static_cast<size_t>(intrinsics_.width + 1) *
                    static_cast<size_t>(intrinsics_.height + 1));
    for (int j = 0; j <= intrinsics_.height; ++j) {
      for (int i = 0; i <= intrinsics_.width; ++i) corners.emplace_back(i - 0.5, j - 0.5);
    }
    std::vector<cv::Point2d> undistorted;
    vision::undistort_pixels(intrinsics_, corners, undistorted);
    corner_rays_.create(intrinsics_.height + 1, intrinsics_.width + 1, CV_64FC2);
    size_t k = 0;
    for (int j = 0; j <= intrinsics_.height; ++j) {
      auto* row = corner_rays_.ptr<cv::Vec2d>(j);
      for (int i = 0; i <= intrinsics_.width; ++i, ++k) {
        row[i] = cv::Vec2d((undistorted[k].x - intrinsics_.cx()) / intrinsics_.fx(),
                           (undistorted[k].y - intrinsics_.cy()) / intrinsics_.fy());
      }
    }
  }
}

CameraPipelineParams CubeRenderer::pipeline_params(const RenderParams& params) {
  CameraPipelineParams camera;
  if (params.camera) {
    camera = *params.camera;
  } else {
    camera.tone = ToneCurve::power(params.gamma);
    camera.read_noise = params.read_noise;
    camera.shot_noise = params.shot_noise;
  }
  camera.exposure_s = params.exposure_s;
  if (!params.camera) camera.exposure_s = 0.0;  // the plain camera's brightness is exposure's
  return camera;
}

cv::Mat CubeRenderer::render(const Eigen::Isometry3d& T_C_B, const RenderParams& params) const {
  check_params(params);
  const CameraPipeline pipeline(pipeline_params(params));
  cv::Mat radiance = render_radiance(T_C_B, params, params.exposure_s);
  if (!pipeline.params().auto_exposure) {
    return pipeline.process(radiance, pipeline.exposure_for(0.0), params.seed);
  }
  // A converged auto exposure meters this frame (after lens shading: CameraPipeline::process);
  // a scene too bright at the exposure limit is rendered again at the shorter exposure, so its
  // motion blur is that exposure's.
  const ExposureSetting chosen = pipeline.meter(radiance);
  if (chosen.exposure_s < params.exposure_s) {
    radiance = render_radiance(T_C_B, params, chosen.exposure_s);
  }
  return pipeline.process(radiance, chosen, params.seed);
}

cv::Mat CubeRenderer::render_radiance(const Eigen::Isometry3d& T_C_B, const RenderParams& params,
                                      double exposure_s) const {
  check_params(params);
  if (!(exposure_s >= 0)) throw std::invalid_argument("render: exposure_s must be >= 0");
  if (!T_C_B.matrix().allFinite()) throw std::invalid_argument("render: T_C_B is not finite");
  std::vector<Band> bands = make_bands(T_C_B, params, exposure_s, intrinsics_.height);
  const std::array<SkinWave, kSkinWaves> waves_B = skin_waves_B(params.hand.texture_seed);
  for (Band& band : bands) {
    for (const Eigen::Isometry3d& T : band.poses) {
      band.setups.push_back(setup_pose(model_, face_textures_, T, params, waves_B));
    }
  }
  const cv::Mat background = make_background(intrinsics_, params);
  cv::Mat linear = background.clone();

  const int cells = model_.family.cells();
  TextureMap map;
  map.texel_m = model_.marker_size_m / (cells * kTexelsPerCell);
  map.marker_half = 0.5 * model_.marker_size_m;
  map.margin = 0.5 * (face_textures_.front().cols - cells * kTexelsPerCell);
  const double half_edge = 0.5 * model_.edge_m;

  const cv::Rect box = scene_box(model_, intrinsics_, bands, params);
  const int n = params.supersample;
  std::vector<const Band*> band_of_row(static_cast<size_t>(intrinsics_.height));
  for (const Band& band : bands) {
    for (int y = band.row_begin; y < band.row_end; ++y) band_of_row[static_cast<size_t>(y)] = &band;
  }
  const double fx = intrinsics_.fx(), fy = intrinsics_.fy(), cx = intrinsics_.cx(),
               cy = intrinsics_.cy();
  const bool distorted = !corner_rays_.empty();
  cv::parallel_for_(cv::Range(box.y, box.y + box.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* out = linear.ptr<float>(y);
      const float* bg = background.ptr<float>(y);
      const std::vector<PoseSetup>& setups = band_of_row[static_cast<size_t>(y)]->setups;
      const size_t poses = setups.size();
      const bool interleaved = params.interleave_motion_samples && poses > 1;
      const double weight =
          1.0 / (static_cast<double>(n) * n * static_cast<double>(interleaved ? 1 : poses));
      for (int x = box.x; x < box.x + box.width; ++x) {
        double sum = 0;
        // Interleaved: sample k of the pixel sees sub-pose (k + offset) mod poses, the offset
        // varying from pixel to pixel so that no pattern lines up.
        size_t pose_index = static_cast<size_t>(x * 7 + y * 13) % poses;
        cv::Vec2d ray_tl, ray_tr, ray_bl, ray_br;  // the pixel's corner rays
        if (distorted) {
          ray_tl = corner_rays_.at<cv::Vec2d>(y, x);
          ray_tr = corner_rays_.at<cv::Vec2d>(y, x + 1);
          ray_bl = corner_rays_.at<cv::Vec2d>(y + 1, x);
          ray_br = corner_rays_.at<cv::Vec2d>(y + 1, x + 1);
        }
        for (int sy = 0; sy < n; ++sy) {
          for (int sx = 0; sx < n; ++sx) {
            // Offsets from the pixel's top-left corner: an n x n grid whose samples are shifted
            // within their cells so that all n^2 columns and rows differ ("n-rooks"): the
            // coverage of a near-horizontal or near-vertical edge moves in steps of 1/n^2,
            // not 1/n.
            const double ox = (sx + (sy + 0.5) / n) / n;
            const double oy = (sy + (sx + 0.5) / n) / n;
            double rx = 0, ry = 0;
            if (distorted) {
              const cv::Vec2d r = (1 - oy) * ((1 - ox) * ray_tl + ox * ray_tr) +
                                  oy * ((1 - ox) * ray_bl + ox * ray_br);
              rx = r[0];
              ry = r[1];
            } else {
              rx = (x - 0.5 + ox - cx) / fx;
              ry = (y - 0.5 + oy - cy) / fy;
            }
            if (interleaved) {
              sum += trace(setups[pose_index], map, half_edge, rx, ry, bg[x], params);
              pose_index = pose_index + 1 == poses ? 0 : pose_index + 1;
            } else {
              for (const PoseSetup& setup : setups) {
                sum += trace(setup, map, half_edge, rx, ry, bg[x], params);
              }
            }
          }
        }
        out[x] = static_cast<float>(sum * weight);
      }
    }
  });

  draw_occluders(linear, params);
  if (params.blur_px > 0) {
    cv::GaussianBlur(linear, linear, cv::Size(0, 0), params.blur_px, params.blur_px,
                     cv::BORDER_REPLICATE);
  }
  return linear;
}

std::vector<CubeRenderer::VisibleMarker> CubeRenderer::visible_markers(
    const Eigen::Isometry3d& T_C_B, const RenderParams& params) const {
  std::vector<VisibleMarker> visible;
  if (!T_C_B.matrix().allFinite()) return visible;
  std::vector<Capsule> hand_C;
  for (const Capsule& c : params.hand.capsules_B) hand_C.push_back({T_C_B * c.a, T_C_B * c.b, c.radius_m});
  // Whether the hand is between the camera and the point q_C.
  const auto hidden = [&](const Eigen::Vector3d& q_C) {
    const Eigen::Vector3d d = q_C / q_C.z();  // ray parameter = depth
    for (const Capsule& c : hand_C) {
      double s = 0;
      Eigen::Vector3d n;
      if (intersect_capsule(c, Eigen::Vector3d::Zero(), d, s, n) && s < q_C.z() * (1 - 1e-9)) {
        return true;
      }
    }
    return false;
  };
  const bool rolling = params.readout_s > 0 && is_moving(params);
  for (const vision::CubeFace& face : model_.faces) {
    const Eigen::Vector3d n_C = T_C_B.linear() * face.normal_B;
    const Eigen::Vector3d c_C = T_C_B * model_.face_centre_B(face);
    if (n_C.dot(c_C) >= 0) continue;  // facing away
    const std::array<Eigen::Vector3d, 4> corners_B = model_.marker_corners_B(face);
    VisibleMarker marker;
    marker.id = face.marker_id;
    bool keep = true;
    for (size_t i = 0; i < 4; ++i) {
      // With a rolling shutter a corner is where the cube was when its row was read: a few fixed
      // point steps (row -> time -> pose -> row) converge, the row moving far less than the cube.
      Eigen::Isometry3d T = T_C_B;
      for (int step = 0; step < (rolling ? 4 : 1); ++step) {
        const Eigen::Vector3d q = T * corners_B[i];
        if (q.z() <= 1e-6) {
          keep = false;
          break;
        }
        std::vector<cv::Point2d> px;
        vision::project_points(intrinsics_, {cv::Point3d(q.x(), q.y(), q.z())}, px);
        marker.corners_px[i] = px[0];
        if (rolling) T = pose_at(T_C_B, params, row_time(params, px[0].y, intrinsics_.height));
      }
      if (!keep) break;
      const cv::Point2d& px = marker.corners_px[i];
      if (px.x < 0 || px.y < 0 || px.x > intrinsics_.width - 1 || px.y > intrinsics_.height - 1) {
        keep = false;
      }
      if (!hand_C.empty()) marker.corner_covered[i] = hidden(T_C_B * corners_B[i]);
    }
    if (!keep) continue;
    for (const RenderParams::Occluder& o : params.occluders) {
      if (o.radius_px > 0 && distance_to_quad(marker.corners_px, o.centre_px) < o.radius_px) {
        keep = false;
      }
    }
    if (!keep) continue;
    if (!hand_C.empty()) {
      // The covered fraction of the marker's area: the centres of a grid of cells on it.
      const Eigen::Vector3d origin = corners_B[3];  // bottom-left
      const Eigen::Vector3d right = corners_B[2] - corners_B[3], up = corners_B[0] - corners_B[3];
      int covered = 0;
      for (int j = 0; j < kCoverageGrid; ++j) {
        for (int i = 0; i < kCoverageGrid; ++i) {
          const Eigen::Vector3d q_B =
              origin + right * ((i + 0.5) / kCoverageGrid) + up * ((j + 0.5) / kCoverageGrid);
          if (hidden(T_C_B * q_B)) ++covered;
        }
      }
      marker.covered_fraction = static_cast<double>(covered) / (kCoverageGrid * kCoverageGrid);
      if (covered == kCoverageGrid * kCoverageGrid) continue;  // all behind the hand
    }
    visible.push_back(marker);
  }
  return visible;
}

}  // namespace cubexr::sim
