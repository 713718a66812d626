#include "core/fusion/fusion_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace cubexr::fusion {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// The CSVs carry times with %.9g: 1 µs at 100 s, 10 µs beyond 1000 s.
constexpr double kTimeTolerance_s = 1e-5;

// Total rotation angle of a ⊗ b⁻¹ (BROAD's "total" error, 2·acos|e_w|); atan2 keeps it accurate
// for small angles, where acos loses half the digits.
double angle_between_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond e = a.normalized() * b.normalized().conjugate();
  return 2.0 * std::atan2(e.vec().norm(), std::abs(e.w()));
}

bool finite_pose(const PoseCsvRow& row) {
  return std::isfinite(row.t_s) && row.p_W_M.allFinite() && row.q_W_M.coeffs().allFinite() &&
         row.q_W_M.norm() > 0.5;
}

double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

void check_rows(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                const std::vector<ReferenceRow>& reference, const char* what) {
  const std::string name(what);
  if (estimate.size() != reference.size() || valid.size() != estimate.size()) {
    throw std::invalid_argument(name + ": " + std::to_string(estimate.size()) + " estimate rows, " +
                                std::to_string(valid.size()) + " valid flags, " +
                                std::to_string(reference.size()) +
                                " reference rows; expected one each");
  }
  for (size_t i = 0; i < estimate.size(); ++i) {
    if (!(std::abs(estimate[i].t_s - reference[i].t_s) <= kTimeTolerance_s)) {
      throw std::invalid_argument(name + ": row " + std::to_string(i) + ": estimate t_s " +
                                  std::to_string(estimate[i].t_s) + " but reference t_s " +
                                  std::to_string(reference[i].t_s));
    }
    if (i > 0 && !(reference[i].t_s >= reference[i - 1].t_s)) {
      throw std::invalid_argument(name + ": row " + std::to_string(i) + ": t_s not in time order");
    }
  }
}

}  // namespace

std::vector<ReferenceRow> reference_rows(const std::vector<imu::ImuCsvRow>& rows) {
  std::vector<ReferenceRow> out;
  out.reserve(rows.size());
  for (const imu::ImuCsvRow& row : rows) {
    ReferenceRow ref;
    ref.t_s = row.t_s;
    ref.has_ref = row.has_ref && row.has_ref_p;
    if (ref.has_ref) {
      ref.q_W_M = row.ref_q_E_I;
      ref.p_W_M = row.ref_p_E_m;
    }
    ref.scored = row.movement;
    out.push_back(ref);
  }
  return out;
}

FusionErrors fusion_errors(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                           const std::vector<ReferenceRow>& reference,
                           const std::vector<CameraCsvRow>& camera, double gap_s) {
  check_rows(estimate, valid, reference, "fusion_errors");
  if (!(gap_s > 0.0)) throw std::invalid_argument("fusion_errors: gap_s must be > 0");

  FusionErrors errors;
  double sum_rot2 = 0.0;
  double sum_pos2 = 0.0;
  for (size_t i = 0; i < estimate.size(); ++i) {
    const ReferenceRow& ref = reference[i];
    if (!ref.scored || !ref.has_ref) continue;
    if (!valid[i] || !finite_pose(estimate[i])) {
      ++errors.rows_invalid;
      continue;
    }
    const double rot_deg = angle_between_rad(estimate[i].q_W_M, ref.q_W_M) * kRadToDeg;
    const double pos_mm = (estimate[i].p_W_M - ref.p_W_M).norm() * 1e3;
    sum_rot2 += rot_deg * rot_deg;
    sum_pos2 += pos_mm * pos_mm;
    ++errors.rows_scored;
  }
  if (errors.rows_scored > 0) {
    const auto n = static_cast<double>(errors.rows_scored);
    errors.orientation_rmse_deg = std::sqrt(sum_rot2 / n);
    errors.position_rmse_mm = std::sqrt(sum_pos2 / n);
  } else {
    errors.orientation_rmse_deg = kNaN;
    errors.position_rmse_mm = kNaN;
  }

  // Occlusions: gaps between consecutive exposures.
  std::vector<double> exposures;
  exposures.reserve(camera.size());
  for (const CameraCsvRow& frame : camera) {
    if (std::isfinite(frame.t_s)) exposures.push_back(frame.t_s);
  }
  std::sort(exposures.begin(), exposures.end());
  const auto error_at = [&](double t_s, double gap_end_s, std::vector<double>& out) {
    if (!(t_s < gap_end_s)) return;
    const auto it = std::lower_bound(reference.begin(), reference.end(), t_s,
                                     [](const ReferenceRow& row, double t) { return row.t_s < t; });
    if (it == reference.end()) return;
    const auto i = static_cast<size_t>(it - reference.begin());
    if (!(reference[i].t_s < gap_end_s) || !reference[i].has_ref || !valid[i] ||
        !finite_pose(estimate[i])) {
      return;
    }
    out.push_back((estimate[i].p_W_M - reference[i].p_W_M).norm() * 1e3);
  };
  for (size_t k = 0; k + 1 < exposures.size(); ++k) {
    const double last = exposures[k];
    const double next = exposures[k + 1];
    if (next - last < gap_s) continue;
    error_at(last + 0.5, next, errors.after_0_5s_mm);
    error_at(last + 1.0, next, errors.after_1s_mm);
  }
  errors.median_after_0_5s_mm = median(errors.after_0_5s_mm);
  errors.median_after_1s_mm = median(errors.after_1s_mm);
  return errors;
}

OutageErrors outage_errors(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                           const std::vector<ReferenceRow>& reference,
                           const std::vector<CameraCsvRow>& camera, double near_s, double gap_s,
                           double settle_s, double stay_gap_s) {
  check_rows(estimate, valid, reference, "outage_errors");
  if (!(near_s > 0.0) || !(gap_s > 0.0) || !(settle_s >= 0.0) || !(stay_gap_s > 0.0)) {
    throw std::invalid_argument(
        "outage_errors: near_s, gap_s and stay_gap_s must be > 0, settle_s >= 0");
  }
  constexpr double kSettleTolerance_s = 0.1;
  std::vector<double> exposures;
  exposures.reserve(camera.size());
  for (const CameraCsvRow& frame : camera) {
    if (std::isfinite(frame.t_s)) exposures.push_back(frame.t_s);
  }
  std::sort(exposures.begin(), exposures.end());

  OutageErrors errors;
  const auto usable = [&](size_t i) {
    return reference[i].has_ref && valid[i] && finite_pose(estimate[i]);
  };
  const auto position_error_mm = [&](size_t i) {
    return (estimate[i].p_W_M - reference[i].p_W_M).norm() * 1e3;
  };
  double sum_rot2 = 0.0, sum_pos2 = 0.0;
  size_t rows_rot = 0, rows_usable = 0;
  size_t newest = 0;  // exposures[0, newest) are at or before the row's time
  for (size_t i = 0; i < estimate.size(); ++i) {
    while (newest < exposures.size() && exposures[newest] <= reference[i].t_s) ++newest;
    if (!usable(i)) continue;
    const double pos_mm = position_error_mm(i);
    ++rows_usable;
    errors.max_position_error_mm = std::max(errors.max_position_error_mm, pos_mm);
    if (!reference[i].scored) continue;
    const double rot_deg = angle_between_rad(estimate[i].q_W_M, reference[i].q_W_M) * kRadToDeg;
    sum_rot2 += rot_deg * rot_deg;
    ++rows_rot;
    if (newest > 0 && reference[i].t_s - exposures[newest - 1] <= near_s) {
      sum_pos2 += pos_mm * pos_mm;
      ++errors.rows_near_camera;
    }
  }
  errors.orientation_rmse_deg = rows_rot > 0 ? std::sqrt(sum_rot2 / static_cast<double>(rows_rot))
                                             : kNaN;
  errors.position_rmse_near_camera_mm =
      errors.rows_near_camera > 0
          ? std::sqrt(sum_pos2 / static_cast<double>(errors.rows_near_camera))
          : kNaN;
  if (rows_usable == 0) errors.max_position_error_mm = kNaN;

  for (size_t k = 0; k + 1 < exposures.size(); ++k) {
    if (exposures[k + 1] - exposures[k] < gap_s) continue;
    const double t = exposures[k + 1] + settle_s;
    auto it = std::lower_bound(reference.begin(), reference.end(), t,
                               [](const ReferenceRow& row, double time) { return row.t_s < time; });
    // The camera stays: frames no more than stay_gap_s apart up to t (and one after it).
    bool stays = true;
    for (size_t j = k + 1; j + 1 < exposures.size() && exposures[j] < t && stays; ++j) {
      stays = exposures[j + 1] - exposures[j] <= stay_gap_s;
    }
    for (; it != reference.end() && it->t_s <= t + kSettleTolerance_s; ++it) {
      const auto i = static_cast<size_t>(it - reference.begin());
      if (!usable(i)) continue;
      errors.after_return_mm.push_back(position_error_mm(i));
      if (stays) errors.after_sustained_return_mm.push_back(position_error_mm(i));
      break;
    }
  }
  const auto worst = [](const std::vector<double>& v) {
    return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
  };
  errors.median_after_return_mm = median(errors.after_return_mm);
  errors.worst_after_return_mm = worst(errors.after_return_mm);
  errors.median_after_sustained_return_mm = median(errors.after_sustained_return_mm);
  errors.worst_after_sustained_return_mm = worst(errors.after_sustained_return_mm);
  return errors;
}

RestJitter rest_jitter(const std::vector<PoseCsvRow>& estimate, const std::vector<bool>& valid,
                       const std::vector<ReferenceRow>& reference, double window_s,
                       double still_mm) {
  check_rows(estimate, valid, reference, "rest_jitter");
  if (!(window_s > 0.0) || !(still_mm > 0.0)) {
    throw std::invalid_argument("rest_jitter: window_s and still_mm must be > 0");
  }
  const double still_m = still_mm * 1e-3;
  const double still_rad = still_mm / 100.0;

  RestJitter jitter;
  double sum_pos2 = 0.0;
  double sum_rot2 = 0.0;
  size_t samples = 0;

  // Scores rows [begin, end) as one window if it qualifies.
  const auto score_window = [&](size_t begin, size_t end) {
    if (end - begin < 3) return;
    Eigen::Vector3d ref_mean = Eigen::Vector3d::Zero();
    Eigen::Vector3d est_mean = Eigen::Vector3d::Zero();
    Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
    const Eigen::Quaterniond q_first = estimate[begin].q_W_M.normalized();
    for (size_t i = begin; i < end; ++i) {
      if (!reference[i].has_ref || !valid[i] || !finite_pose(estimate[i])) return;
      if (angle_between_rad(reference[i].q_W_M, reference[begin].q_W_M) > still_rad) return;
      ref_mean += reference[i].p_W_M;
      est_mean += estimate[i].p_W_M;
      // Mean orientation of a tight cluster: the normalised sum of sign-aligned quaternions.
      Eigen::Vector4d q = estimate[i].q_W_M.normalized().coeffs();
      if (q.dot(q_first.coeffs()) < 0.0) q = -q;
      q_sum += q;
    }
    const auto n = static_cast<double>(end - begin);
    ref_mean /= n;
    est_mean /= n;
    for (size_t i = begin; i < end; ++i) {
      if ((reference[i].p_W_M - ref_mean).norm() > still_m) return;
    }
    const Eigen::Quaterniond q_mean(Eigen::Vector4d(q_sum.normalized()));
    for (size_t i = begin; i < end; ++i) {
      const double pos_mm = (estimate[i].p_W_M - est_mean).norm() * 1e3;
      const double rot_deg = angle_between_rad(estimate[i].q_W_M, q_mean) * kRadToDeg;
      sum_pos2 += pos_mm * pos_mm;
      sum_rot2 += rot_deg * rot_deg;
    }
    samples += end - begin;
    ++jitter.windows;
  };

  if (!estimate.empty()) {
    const double t0 = reference.front().t_s;
    size_t begin = 0;
    double window_end = t0 + window_s;
    for (size_t i = 0; i <= estimate.size(); ++i) {
      if (i < estimate.size() && reference[i].t_s < window_end) continue;
      score_window(begin, i);
      if (i == estimate.size()) break;
      // Skip empty windows (gaps in the rows) straight to the one holding row i.
      window_end +=
          window_s * std::max(1.0, std::floor((reference[i].t_s - window_end) / window_s) + 1.0);
      begin = i;
    }
  }
  if (samples > 0) {
    jitter.position_rms_mm = std::sqrt(sum_pos2 / static_cast<double>(samples));
    jitter.orientation_rms_deg = std::sqrt(sum_rot2 / static_cast<double>(samples));
  } else {
    jitter.position_rms_mm = kNaN;
    jitter.orientation_rms_deg = kNaN;
  }
  return jitter;
}

}  // namespace cubexr::fusion
