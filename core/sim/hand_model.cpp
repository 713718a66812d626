// The gripping hand (hand_model.hpp). Lengths are an adult hand's: phalanges ~45/25/20 mm, the
// palm ~80 mm wide and ~25 mm thick.
#include "core/sim/hand_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/sim/rng.hpp"

namespace cubexr::sim {
namespace {

// A pad's flattening: at full squeeze its contact widens by this fraction of its radius...
constexpr double kPadSpread = 0.12;
// ...and its axis comes from kLiftOff radii off the face (a light touch) to kLiftOff - kPress.
constexpr double kLiftOff = 1.15;
constexpr double kPress = 0.35;
// Fingers side by side: centre spacing, in finger widths, relaxed and at full squeeze.
constexpr double kSpacing = 1.05;
constexpr double kSpread = 0.2;
// Heights above the cube's bottom edge (G's -z face), metres: joints and tips on a face.
constexpr double kKnuckleBelow = 0.030;  // knuckles and the thumb's base below the bottom edge
constexpr double kFirstJoint = 0.012;
constexpr double kSecondJoint = 0.036;
constexpr double kFingerTip = 0.050;
constexpr double kThumbTip = 0.038;
constexpr double kTipSlide = 0.006;  // the tips slide further up at full squeeze
// The palm: capsules along Gx under the bottom face, at a gap that a firm squeeze closes.
constexpr double kPalmRadius = 0.014;
constexpr double kPalmGapRelaxed = 0.014;
constexpr double kPalmGapSqueezed = 0.002;
constexpr double kPalmRowsY[] = {-0.025, 0.0, 0.025};

void require_hand(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("HandModel: " + what);
}

// The signed unit axis nearest to v among those not in `taken` (a bit per axis).
Eigen::Vector3d snap_to_axis(const Eigen::Vector3d& v, int taken, int& axis) {
  axis = -1;
  for (int i = 0; i < 3; ++i) {
    if ((taken >> i) & 1) continue;
    if (axis < 0 || std::abs(v[i]) > std::abs(v[axis])) axis = i;
  }
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  out[axis] = v[axis] >= 0 ? 1.0 : -1.0;
  return out;
}

}  // namespace

std::string to_string(HandModel::ThumbSide side) {
  switch (side) {
    case HandModel::ThumbSide::kRight: return "right";
    case HandModel::ThumbSide::kLeft: return "left";
    case HandModel::ThumbSide::kTowardsCamera: return "towards-camera";
    case HandModel::ThumbSide::kAwayFromCamera: return "away-from-camera";
  }
  return "?";
}

HandModel::Params HandModel::variant(uint64_t seed) {
  Rng rng(mix_seed(seed, 0x4a4d));
  Params p;
  p.finger_width_m = rng.uniform(0.015, 0.020);
  p.thumb_width_m = p.finger_width_m * rng.uniform(1.15, 1.3);
  p.fingers = 2 + std::min(2, static_cast<int>(rng.uniform01() * 3));
  p.skin_albedo = rng.uniform(0.15, 0.5);
  // Most holds pinch the cube between its side faces as the user looks at it; one in five has the
  // fingers (or the thumb) over the face towards the camera.
  const double side = rng.uniform01();
  p.thumb_side = side < 0.4   ? ThumbSide::kRight
                 : side < 0.8 ? ThumbSide::kLeft
                 : side < 0.9 ? ThumbSide::kTowardsCamera
                              : ThumbSide::kAwayFromCamera;
  p.seed = mix_seed(seed, 0x4a4e);
  return p;
}

Eigen::Matrix3d HandModel::grip_frame_B(const Eigen::Matrix3d& R_C_B, ThumbSide side) {
  const Eigen::Vector3d up_C(0, -1, 0);
  Eigen::Vector3d thumb_C = Eigen::Vector3d::UnitX();
  switch (side) {
    case ThumbSide::kRight: break;
    case ThumbSide::kLeft: thumb_C = -Eigen::Vector3d::UnitX(); break;
    case ThumbSide::kTowardsCamera: thumb_C = -Eigen::Vector3d::UnitZ(); break;
    case ThumbSide::kAwayFromCamera: thumb_C = Eigen::Vector3d::UnitZ(); break;
  }
  // Up first (the palm under the cube matters most), then the thumb among the other two axes.
  int up_axis = -1, thumb_axis = -1;
  const Eigen::Vector3d z_B = snap_to_axis(R_C_B.transpose() * up_C, 0, up_axis);
  const Eigen::Vector3d x_B = snap_to_axis(R_C_B.transpose() * thumb_C, 1 << up_axis, thumb_axis);
  Eigen::Matrix3d R_B_G;
  R_B_G.col(0) = x_B;
  R_B_G.col(1) = z_B.cross(x_B);
  R_B_G.col(2) = z_B;
  return R_B_G;
}

HandModel::HandModel(const Params& params, double edge_m, const Eigen::Matrix3d& R_B_G)
    : params_(params), half_edge_m_(0.5 * edge_m), R_B_G_(R_B_G) {
  require_hand(edge_m > 0, "edge_m must be > 0");
  require_hand(params.finger_width_m >= 0.005 && params.finger_width_m <= 0.04,
          "finger_width_m must be in 0.005..0.04");
  require_hand(params.thumb_width_m >= 0.005 && params.thumb_width_m <= 0.04,
          "thumb_width_m must be in 0.005..0.04");
  require_hand(params.fingers >= 1 && params.fingers <= 4, "fingers must be in 1..4");
  require_hand(params.jitter_m >= 0 && params.jitter_m <= 0.01, "jitter_m must be in 0..0.01");
  require_hand(params.force_half_n > 0, "force_half_n must be > 0");
  require_hand(params.skin_albedo >= 0 && params.skin_albedo <= 1, "skin_albedo must be in 0..1");
  require_hand(params.skin_texture >= 0 && params.skin_texture < 1, "skin_texture must be in [0, 1)");
  require_hand((R_B_G.transpose() * R_B_G - Eigen::Matrix3d::Identity()).norm() < 1e-9 &&
              R_B_G.determinant() > 0,
          "R_B_G must be a rotation");
  Rng rng(mix_seed(params.seed, 0x4a4f));
  for (int k = 0; k <= params.fingers; ++k) {
    // Along the face (y, z) at full jitter, off it (x) a third: a pad rests on the face.
    const double x = rng.normal() * params.jitter_m / 3, y = rng.normal() * params.jitter_m,
                 z = rng.normal() * params.jitter_m;
    finger_jitter_G_.emplace_back(x, y, z);
  }
}

double HandModel::squeeze(double grip_force_n) const {
  const double f = std::max(0.0, grip_force_n);
  return f / (f + params_.force_half_n);
}

HandShape HandModel::shape(double grip_force_n) const {
  const double s = squeeze(grip_force_n);
  const double h = half_edge_m_;
  const double bottom = -h;  // G's bottom face, z
  HandShape out;
  out.skin_albedo = params_.skin_albedo;
  out.skin_texture = params_.skin_texture;
  out.texture_seed = params_.seed;
  const auto add = [&](const Eigen::Vector3d& a_G, const Eigen::Vector3d& b_G, double r) {
    out.capsules_B.push_back({R_B_G_ * a_G, R_B_G_ * b_G, r});
  };
  const double slide = kTipSlide * s;

  // Fingers up the -Gx face.
  const double r_f = 0.5 * params_.finger_width_m * (1 + kPadSpread * s);
  const double x_f = -h - r_f * (kLiftOff - kPress * s);
  const double spacing = params_.finger_width_m * (kSpacing + kSpread * s);
  const int n = params_.fingers;
  for (int k = 0; k < n; ++k) {
    const double from_middle = k - 0.5 * (n - 1);
    const Eigen::Vector3d& j = finger_jitter_G_[static_cast<size_t>(k)];
    const double y = from_middle * spacing + j.y();
    // The middle fingers are the longest.
    const double tip = kFingerTip + 0.004 * (1 - std::min(1.0, std::abs(from_middle) / 1.5));
    const Eigen::Vector3d knuckle(x_f - 0.010 + j.x(), y, bottom - kKnuckleBelow);
    const Eigen::Vector3d first(x_f + j.x(), y, bottom + kFirstJoint + j.z());
    const Eigen::Vector3d second(x_f + j.x(), y, bottom + kSecondJoint + j.z() + 0.5 * slide);
    const Eigen::Vector3d end(x_f + j.x(), y, bottom + tip + j.z() + slide);
    add(knuckle, first, r_f);
    add(first, second, r_f);
    add(second, end, 0.92 * r_f);  // the distal phalanx tapers
  }

  // The thumb up the +Gx face.
  const Eigen::Vector3d& jt = finger_jitter_G_.back();
  const double r_t = 0.5 * params_.thumb_width_m * (1 + kPadSpread * s);
  const double x_t = h + r_t * (kLiftOff - kPress * s) + jt.x();
  const Eigen::Vector3d base(x_t + 0.012, jt.y(), bottom - kKnuckleBelow);
  const Eigen::Vector3d joint(x_t, jt.y(), bottom + kFirstJoint + jt.z());
  const Eigen::Vector3d thumb_tip(x_t, jt.y(), bottom + kThumbTip + jt.z() + slide);
  add(base, joint, r_t);
  add(joint, thumb_tip, 0.95 * r_t);

  // The palm under the cube, from the fingers' knuckles to the thumb's base.
  const double z_p = bottom - (kPalmGapRelaxed + (kPalmGapSqueezed - kPalmGapRelaxed) * s) -
                     kPalmRadius;
  for (double y : kPalmRowsY) {
    add(Eigen::Vector3d(x_f - 0.004, y, z_p), Eigen::Vector3d(x_t + 0.006, y, z_p), kPalmRadius);
  }
  return out;
}

}  // namespace cubexr::sim
