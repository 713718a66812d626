// Conditions of a cube held in a moving hand (issue 14), for the tracking-mode tests and
// bench_vision_accuracy / bench_vision_speed: two finger-wide bars drawn across the rendered cube
// (a gripping hand, the condition a user measured on an independent renderer), linear motion
// blur of a given smear, and a prediction that is off by a given distance and angle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/edge_tracker.hpp"

namespace cubexr::test_support {

struct FingerBarParams {
  double width_min_m = 0.015, width_max_m = 0.020;  // at the cube's distance
  double grey = 150.0;       // skin in 8-bit grey (~0.33 linear under gamma 2.2)
  double grey_spread = 25.0; // ± per bar (one finger lit differently from the other)
  double texture_grey = 3.0; // std of the skin's texture
  int bars = 2;
};

// Bars across the cube's image at seeded random angles and offsets (within half the cube's
// image radius of its centre), filled polygons with anti-aliased edges and a little texture.
inline void draw_finger_bars(cv::Mat& image, const Eigen::Isometry3d& T_C_B,
                             const vision::CameraIntrinsics& cam, double cube_edge_m,
                             std::mt19937_64& rng, const FingerBarParams& p = {}) {
  const Eigen::Vector3d c = T_C_B.translation();
  const cv::Point2d centre(cam.fx() * c.x() / c.z() + cam.cx(), cam.fy() * c.y() / c.z() + cam.cy());
  const double radius_px = cam.fx() * 0.87 * cube_edge_m / c.z();
  std::uniform_real_distribution<double> angle(0.0, std::numbers::pi), offset(-0.5, 0.5),
      width(p.width_min_m, p.width_max_m), shade(-p.grey_spread, p.grey_spread);
  cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat skin(image.size(), CV_8UC1, cv::Scalar(0));
  for (int b = 0; b < p.bars; ++b) {
    const double a = angle(rng);
    const cv::Point2d dir(std::cos(a), std::sin(a)), perp(-std::sin(a), std::cos(a));
    const cv::Point2d mid = centre + offset(rng) * radius_px * perp;
    const double half_w = 0.5 * cam.fx() * width(rng) / c.z();
    const double half_l = 3.0 * radius_px;
    const cv::Point2d q[4] = {mid - half_l * dir - half_w * perp, mid + half_l * dir - half_w * perp,
                              mid + half_l * dir + half_w * perp, mid - half_l * dir + half_w * perp};
    std::vector<cv::Point> poly;
    constexpr int kShift = 4;  // sub-pixel vertices
    for (const cv::Point2d& v : q) {
      poly.emplace_back(static_cast<int>(std::lround(v.x * (1 << kShift))),
                        static_cast<int>(std::lround(v.y * (1 << kShift))));
    }
    const std::vector<std::vector<cv::Point>> polys{poly};
    const double g = std::clamp(p.grey + shade(rng), 0.0, 255.0);
    cv::fillPoly(skin, polys, cv::Scalar(g), cv::LINE_AA, kShift);
    cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_AA, kShift);
  }
  cv::Mat texture(image.size(), CV_32F);
  cv::randn(texture, 0.0, p.texture_grey);
  // Blend by the anti-aliased coverage: image = skin + texture where covered.
  for (int y = 0; y < image.rows; ++y) {
    uchar* out = image.ptr<uchar>(y);
    const uchar* m = mask.ptr<uchar>(y);
    const uchar* s = skin.ptr<uchar>(y);
    const float* t = texture.ptr<float>(y);
    for (int x = 0; x < image.cols; ++x) {
      if (m[x] == 0) continue;
      const double alpha = m[x] / 255.0;
      const double skin_grey = alpha > 0 ? s[x] / alpha + t[x] : 0.0;
      out[x] = cv::saturate_cast<uchar>((1 - alpha) * out[x] + alpha * skin_grey);
    }
  }
}

// A random linear motion (and a slower turn) whose smear at the cube's centre is `smear_px`
// over `exposure_s`, in a random direction parallel to the image plane.
inline vision::ExposureMotion motion_with_smear(double smear_px, double exposure_s,
                                                const Eigen::Isometry3d& T_C_B,
                                                const vision::CameraIntrinsics& cam,
                                                std::mt19937_64& rng,
                                                double max_turn_rad_s = 1.0) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::normal_distribution<double> n(0.0, 1.0);
  const double a = angle(rng);
  const double speed = smear_px * T_C_B.translation().z() / (cam.fx() * exposure_s);
  vision::ExposureMotion m;
  m.exposure_s = exposure_s;
  m.v_C_m_s = speed * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  m.w_C_rad_s = std::uniform_real_distribution<double>(0.0, max_turn_rad_s)(rng) * axis;
  return m;
}

inline void apply_motion(sim::RenderParams& rp, const vision::ExposureMotion& m) {
  rp.exposure_s = m.exposure_s;
  rp.v_C_m_s = m.v_C_m_s;
  rp.w_C_rad_s = m.w_C_rad_s;
}

// `truth` moved by `distance_m` in a random direction and turned by `angle_rad` about a random
// axis: a fusion prediction's error.
inline Eigen::Isometry3d perturbed(const Eigen::Isometry3d& truth, double distance_m,
                                   double angle_rad, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  Eigen::Isometry3d p = truth;
  p.translation() += distance_m * d;
  p.linear() = Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix() * truth.linear();
  return p;
}

}  // namespace cubexr::test_support
