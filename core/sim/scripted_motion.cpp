#include "core/sim/scripted_motion.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "core/sim/so3.hpp"

namespace cubexr::sim {
namespace {

// A script spanning more knots than this is a typo (a time in ms, say), not a motion.
constexpr double kMaxKnots = 2e7;

// The cumulative cubic B-spline basis B~_1..3 at u in [0, 1) and its first and second
// derivatives with respect to u.
struct CumulativeBasis {
  std::array<double, 3> b, db, ddb;
  explicit CumulativeBasis(double u) {
    const double u2 = u * u;
    const double u3 = u2 * u;
    b = {(5.0 + 3.0 * u - 3.0 * u2 + u3) / 6.0, (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) / 6.0,
         u3 / 6.0};
    db = {(3.0 - 6.0 * u + 3.0 * u2) / 6.0, (3.0 + 6.0 * u - 6.0 * u2) / 6.0, 0.5 * u2};
    ddb = {u - 1.0, 1.0 - 2.0 * u, u};
  }
};

}  // namespace

ScriptedMotion::ScriptedMotion(std::vector<TimedPose> poses, const Params& params)
    : poses_(std::move(poses)), params_(params) {
  if (poses_.empty()) throw std::invalid_argument("ScriptedMotion: no poses");
  if (!(params_.knot_spacing_s > 0.0) || !std::isfinite(params_.knot_spacing_s)) {
    throw std::invalid_argument("ScriptedMotion: knot_spacing_s must be > 0");
  }
  for (size_t k = 0; k < poses_.size(); ++k) {
    TimedPose& pose = poses_[k];
    if (!std::isfinite(pose.t_s) || !pose.p_W_B.allFinite() || !pose.q_W_B.coeffs().allFinite() ||
        pose.q_W_B.norm() < 1e-9) {
      throw std::invalid_argument("ScriptedMotion: pose " + std::to_string(k) +
                                  " is not finite or has a zero quaternion");
    }
    if (k > 0 && !(pose.t_s > poses_[k - 1].t_s)) {
      throw std::invalid_argument("ScriptedMotion: pose times must increase strictly (pose " +
                                  std::to_string(k) + ")");
    }
    pose.q_W_B.normalize();
  }

  const double dt = params_.knot_spacing_s;
  t0_s_ = poses_.front().t_s;
  const double span_knots = (poses_.back().t_s - t0_s_) / dt;
  if (span_knots > kMaxKnots) {
    throw std::invalid_argument("ScriptedMotion: the poses span " + std::to_string(span_knots) +
                                " knots (more than 2e7): raise knot_spacing_s");
  }
  // Control points from t_first up to the first knot at or after t_last (then the path holds).
  const size_t count = static_cast<size_t>(std::ceil(span_knots)) + 1;
  ctrl_p_.reserve(count);
  ctrl_q_.reserve(count);
  ctrl_d_.reserve(count);
  // Each key segment's rotation in its start frame, so that a sample of a held pose (a zero
  // rotation) reproduces the key bit for bit: q_k * exp(0) = q_k, p_k + f * 0 = p_k.
  std::vector<Eigen::Vector3d> seg_rot(poses_.size(), Eigen::Vector3d::Zero());
  for (size_t k = 0; k + 1 < poses_.size(); ++k) {
    seg_rot[k] = log_so3(poses_[k].q_W_B.conjugate() * poses_[k + 1].q_W_B);
  }
  size_t seg = 0;
  for (size_t j = 0; j < count; ++j) {
    const double t = t0_s_ + static_cast<double>(j) * dt;
    while (seg + 1 < poses_.size() && t >= poses_[seg + 1].t_s) ++seg;
    const TimedPose& a = poses_[seg];
    if (seg + 1 == poses_.size()) {
      ctrl_p_.push_back(a.p_W_B);
      ctrl_q_.push_back(a.q_W_B);
    } else {
      const TimedPose& b = poses_[seg + 1];
      const double f = (t - a.t_s) / (b.t_s - a.t_s);
      ctrl_p_.push_back(a.p_W_B + f * (b.p_W_B - a.p_W_B));
      ctrl_q_.push_back(a.q_W_B * exp_so3(f * seg_rot[seg]));
    }
    ctrl_d_.push_back(j == 0 ? Eigen::Vector3d::Zero()
                             : log_so3(ctrl_q_[j - 1].conjugate() * ctrl_q_[j]));
  }
}

size_t ScriptedMotion::clamp_index(long long j) const {
  if (j <= 0) return 0;
  const size_t last = ctrl_p_.size() - 1;
  return static_cast<size_t>(j) > last ? last : static_cast<size_t>(j);
}

MotionState ScriptedMotion::at(double t_s) const {
  MotionState s;
  s.t_s = t_s;
  const double dt = params_.knot_spacing_s;
  const double x = (t_s - t0_s_) / dt;
  const long long last = static_cast<long long>(ctrl_p_.size()) - 1;
  // Segment i uses control points i-1 .. i+2; outside [-1, last] they are all one end pose.
  if (!(x >= -1.0)) {
    s.p_W_B = ctrl_p_.front();
    s.q_W_B = ctrl_q_.front();
    return s;  // at rest
  }
  if (x >= static_cast<double>(last + 1)) {
    s.p_W_B = ctrl_p_.back();
    s.q_W_B = ctrl_q_.back();
    return s;
  }
  const double fi = std::floor(x);
  const long long i = static_cast<long long>(fi);
  const CumulativeBasis basis(x - fi);
  const double inv_dt = 1.0 / dt;

  const size_t base = clamp_index(i - 1);
  Eigen::Vector3d p = ctrl_p_[base];
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = ctrl_q_[base];
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const size_t from = clamp_index(i - 1 + k);
    const size_t to = clamp_index(i + k);
    if (from == to) continue;  // clamped: no step, the path holds its end pose
    const double b = basis.b[static_cast<size_t>(k)];
    const double db = basis.db[static_cast<size_t>(k)] * inv_dt;
    const double ddb = basis.ddb[static_cast<size_t>(k)] * inv_dt * inv_dt;
    const Eigen::Vector3d dp = ctrl_p_[to] - ctrl_p_[from];
    p += b * dp;
    v += db * dp;
    a += ddb * dp;
    const Eigen::Vector3d& d = ctrl_d_[to];
    const Eigen::Quaterniond step = exp_so3(b * d);
    const Eigen::Quaterniond step_inv = step.conjugate();
    q = q * step;
    w = step_inv * w + db * d;
    alpha = step_inv * alpha + ddb * d + db * w.cross(d);
  }
  s.p_W_B = p;
  s.v_W = v;
  s.a_W = a;
  s.q_W_B = q.normalized();
  s.w_B = w;
  s.alpha_B = alpha;
  return s;
}

namespace {

constexpr std::array<std::string_view, 8> kPoseColumns = {"t_s", "x_m", "y_m", "z_m",
                                                          "qw",  "qx",  "qy",  "qz"};
constexpr std::string_view kGripColumn = "grip_n";

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

std::string quoted(std::string_view s) {
  std::string q = "'";
  q += s;
  q += '\'';
  return q;
}

std::string header_text(bool with_grip) {
  std::string h;
  // Appended piece by piece (GCC 12 warns falsely about "literal" + std::string here).
  for (std::string_view c : kPoseColumns) {
    if (!h.empty()) h += ',';
    h += c;
  }
  if (with_grip) {
    h += ',';
    h += kGripColumn;
  }
  return h;
}

}  // namespace

MotionScript parse_motion_script(std::istream& in, const std::string& name) {
  const auto fail = [&](int line, std::string_view column, const std::string& expected,
                        std::string_view got) {
    throw std::invalid_argument(name + ":" + std::to_string(line) + ": " + std::string(column) +
                                ": expected " + expected + ", got '" + std::string(got) + "'");
  };
  MotionScript script;
  bool have_header = false;
  bool with_grip = false;
  size_t columns = 0;
  int line_no = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = trim(line);
    if (text.empty() || text.front() == '#') continue;
    const std::vector<std::string_view> fields = split(text);
    if (!have_header) {
      with_grip = fields.size() == kPoseColumns.size() + 1;
      const std::string expected_header =
          header_text(false) + " (optionally followed by ," + std::string(kGripColumn) + ")";
      if (fields.size() != kPoseColumns.size() && !with_grip)
        fail(line_no, "header", expected_header, text);
      for (size_t c = 0; c < fields.size(); ++c) {
        const std::string_view want = c < kPoseColumns.size() ? kPoseColumns[c] : kGripColumn;
        if (fields[c] != want) {
          fail(line_no, "header column " + std::to_string(c + 1), quoted(want), fields[c]);
        }
      }
      have_header = true;
      columns = fields.size();
      continue;
    }
    if (fields.size() != columns) {
      fail(line_no, "row",
           std::to_string(columns) + " comma-separated fields (" + header_text(with_grip) + ")",
           text);
    }
    std::array<double, 9> value{};
    for (size_t c = 0; c < columns; ++c) {
      const std::string_view col = c < kPoseColumns.size() ? kPoseColumns[c] : kGripColumn;
      const std::string_view f = fields[c];
      double x = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), x);
      if (f.empty() || ec != std::errc() || end != f.data() + f.size() || !std::isfinite(x)) {
        fail(line_no, col, "a finite number", f);
      }
      if (c == 8 && x < 0.0) fail(line_no, col, "a force >= 0 N", f);
      value[c] = x;
    }
    if (!script.poses.empty() && !(value[0] > script.poses.back().t_s)) {
      std::ostringstream want;
      want << "a time after the previous row's " << script.poses.back().t_s
           << " s (times increase strictly)";
      fail(line_no, kPoseColumns[0], want.str(), fields[0]);
    }
    const Eigen::Quaterniond q(value[4], value[5], value[6], value[7]);
    if (q.norm() < 1e-9) {
      fail(line_no, "qw,qx,qy,qz", "a non-zero quaternion",
           std::string(fields[4]) + "," + std::string(fields[5]) + "," + std::string(fields[6]) +
               "," + std::string(fields[7]));
    }
    script.poses.push_back(
        {value[0], Eigen::Vector3d(value[1], value[2], value[3]), q.normalized()});
    if (with_grip) script.grip.push_back({value[0], value[8]});
  }
  if (!have_header)
    fail(std::max(line_no, 1), "header", header_text(false) + "[," + std::string(kGripColumn) + "]",
         "end of file");
  if (script.poses.size() < 2) {
    fail(line_no, "rows", "at least 2 rows of poses", std::to_string(script.poses.size()));
  }
  return script;
}

MotionScript read_motion_script(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the motion script");
  return parse_motion_script(in, path);
}

}  // namespace cubexr::sim
