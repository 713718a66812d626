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
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>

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

// One face of the cube at one sub-pose, in the camera frame, ready for ray intersection.
struct FaceSetup {
  Eigen::Vector3d n, u, v;  // outward normal, marker right, marker up (camera frame)
  double n_dot_c = 0, u_dot_c = 0, v_dot_c = 0;  // the same axes dotted with the face centre
  double shade = 1;                              // ambient + diffuse * max(0, n . l)
  const cv::Mat* texture = nullptr;
};

// The front faces of the cube at one pose (at most three).
struct PoseSetup {
  std::vector<FaceSetup> faces;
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
}

// The sub-poses of the exposure (one without motion): T_C_B at mid-exposure, the cube turning
// about its own centre at w_C and moving at v_C.
std::vector<Eigen::Isometry3d> sub_poses(const Eigen::Isometry3d& T_C_B, const RenderParams& p,
                                         double exposure_s) {
  const bool moving = exposure_s > 0 && (p.w_C_rad_s.norm() > 0 || p.v_C_m_s.norm() > 0);
  const int count = moving ? p.motion_samples : 1;
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double t = moving ? exposure_s * ((k + 0.5) / count - 0.5) : 0.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double angle = p.w_C_rad_s.norm() * t;
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, p.w_C_rad_s.normalized()).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
    T.linear() = dR * T_C_B.linear();
    T.translation() = T_C_B.translation() + p.v_C_m_s * t;
    poses.push_back(T);
  }
  return poses;
}

PoseSetup setup_pose(const vision::CubeModel& model, const std::vector<cv::Mat>& textures,
                     const Eigen::Isometry3d& T_C_B, const RenderParams& p) {
  PoseSetup setup;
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
  return radiance;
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

// Pixel rectangle containing the cube's image at every sub-pose; the whole image when a corner
// is behind the camera (the projection is then not bounded by the projected points).
cv::Rect cube_box(const vision::CubeModel& model, const vision::CameraIntrinsics& in,
                  const std::vector<Eigen::Isometry3d>& poses) {
  const cv::Rect image(0, 0, in.width, in.height);
  const double h = 0.5 * model.edge_m;
  std::vector<cv::Point3d> points;
  for (const Eigen::Isometry3d& T : poses) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int corner = 0; corner < 4; ++corner) {
        Eigen::Vector3d a, b;
        const double s1 = (corner & 1) ? h : -h, s2 = (corner & 2) ? h : -h;
        a[axis] = -h;
        b[axis] = h;
        a[(axis + 1) % 3] = b[(axis + 1) % 3] = s1;
        a[(axis + 2) % 3] = b[(axis + 2) % 3] = s2;
        for (int k = 0; k <= kEdgeSamples; ++k) {
          const Eigen::Vector3d q = T * (a + (b - a) * (static_cast<double>(k) / kEdgeSamples));
          if (q.z() <= 1e-6) return image;
          points.emplace_back(q.x(), q.y(), q.z());
        }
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
  const std::vector<Eigen::Isometry3d> poses = sub_poses(T_C_B, params, exposure_s);
  std::vector<PoseSetup> setups;
  for (const Eigen::Isometry3d& T : poses) {
    setups.push_back(setup_pose(model_, face_textures_, T, params));
  }
  const cv::Mat background = make_background(intrinsics_, params);
  cv::Mat linear = background.clone();

  const int cells = model_.family.cells();
  TextureMap map;
  map.texel_m = model_.marker_size_m / (cells * kTexelsPerCell);
  map.marker_half = 0.5 * model_.marker_size_m;
  map.margin = 0.5 * (face_textures_.front().cols - cells * kTexelsPerCell);
  const double half_edge = 0.5 * model_.edge_m;

  const cv::Rect box = cube_box(model_, intrinsics_, poses);
  const int n = params.supersample;
  const double weight = 1.0 / (static_cast<double>(n) * n * static_cast<double>(setups.size()));
  const double fx = intrinsics_.fx(), fy = intrinsics_.fy(), cx = intrinsics_.cx(),
               cy = intrinsics_.cy();
  const bool distorted = !corner_rays_.empty();
  cv::parallel_for_(cv::Range(box.y, box.y + box.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* out = linear.ptr<float>(y);
      const float* bg = background.ptr<float>(y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        double sum = 0;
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
            for (const PoseSetup& setup : setups) {
              sum += trace(setup, map, half_edge, rx, ry, bg[x], params);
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
  for (const vision::CubeFace& face : model_.faces) {
    const Eigen::Vector3d n_C = T_C_B.linear() * face.normal_B;
    const Eigen::Vector3d c_C = T_C_B * model_.face_centre_B(face);
    if (n_C.dot(c_C) >= 0) continue;  // facing away
    std::vector<cv::Point3d> corners_C;
    bool in_front = true;
    for (const Eigen::Vector3d& corner_B : model_.marker_corners_B(face)) {
      const Eigen::Vector3d q = T_C_B * corner_B;
      if (q.z() <= 1e-6) in_front = false;
      corners_C.emplace_back(q.x(), q.y(), q.z());
    }
    if (!in_front) continue;
    std::vector<cv::Point2d> px;
    vision::project_points(intrinsics_, corners_C, px);
    VisibleMarker marker;
    marker.id = face.marker_id;
    bool keep = true;
    for (size_t i = 0; i < 4; ++i) {
      marker.corners_px[i] = px[i];
      if (px[i].x < 0 || px[i].y < 0 || px[i].x > intrinsics_.width - 1 ||
          px[i].y > intrinsics_.height - 1) {
        keep = false;
      }
    }
    for (const RenderParams::Occluder& o : params.occluders) {
      if (o.radius_px > 0 && distance_to_quad(marker.corners_px, o.centre_px) < o.radius_px) {
        keep = false;
      }
    }
    if (keep) visible.push_back(marker);
  }
  return visible;
}

}  // namespace cubexr::sim
