#include "core/imu/cubexr_filter.hpp"

#include <json/json.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace cubexr::imu {
namespace {

constexpr double kPi = std::numbers::pi;

double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

// Rotation exp(w dt) as a unit quaternion (exact for a constant rate over the step).
Eigen::Quaterniond quat_exp(const Eigen::Vector3d& w_dt) {
  const double angle = w_dt.norm();
  if (angle < 1e-9) {
    return Eigen::Quaterniond(1.0, 0.5 * w_dt.x(), 0.5 * w_dt.y(), 0.5 * w_dt.z()).normalized();
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * w_dt.x(), s * w_dt.y(), s * w_dt.z());
}

// Smallest rotation taking the unit vector `a` onto +z; its axis (a x z) is horizontal. For a
// pointing straight down the axis is x (any horizontal axis is as small).
Eigen::Quaterniond to_vertical(const Eigen::Vector3d& a) {
  // q = (1 + a_z, a_y, -a_x, 0) normalised: half-angle form of rotation a -> z.
  const double w = 1.0 + a.z();
  if (w < 1e-9) return Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0);
  return Eigen::Quaterniond(w, a.y(), -a.x(), 0.0).normalized();
}

}  // namespace

double CubexrFilter::Gain::operator()(double dt_s) {
  if (dt_s != dt) {
    dt = dt_s;
    k = tau > 0 ? 1.0 - std::exp(-dt_s / tau) : 1.0;
  }
  return k;
}

// Bilinear transform of H(s) = wc^2 / (s^2 + sqrt(2) wc s + wc^2), wc = sqrt(2)/tau, with the
// cut-off pre-warped (K = tan(wc dt / 2)).
void CubexrFilter::Butterworth2::set_dt(double dt_s) {
  if (dt_s == dt) return;
  dt = dt_s;
  const double wc = std::sqrt(2.0) / tau;
  const double k = std::tan(std::min(0.5 * wc * dt_s, 1.5));  // keep below Nyquist
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  b0 = k * k * norm;
  b1 = 2.0 * b0;
  b2 = b0;
  a1 = 2.0 * (k * k - 1.0) * norm;
  a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
}

void CubexrFilter::Butterworth2::init(const Eigen::Vector3d& x) {
  // y = x for constant input: s1 = (1 - b0) x, s2 = (b2 - a2) x.
  s1 = (1.0 - b0) * x;
  s2 = (b2 - a2) * x;
}

Eigen::Vector3d CubexrFilter::Butterworth2::step(const Eigen::Vector3d& x) {
  const Eigen::Vector3d y = b0 * x + s1;
  s1 = b1 * x - a1 * y + s2;
  s2 = b2 * x - a2 * y;
  return y;
}

CubexrFilter::CubexrFilter(const Params& params, bool use_magnetometer)
    : params_(params), use_mag_(use_magnetometer) {
  acc_lp_.tau = params_.tau_acc_s;
  k_mag_.tau = params_.tau_mag_s;
  k_rest_.tau = params_.rest_tau_s;
  k_bias_rest_.tau = params_.tau_bias_rest_s;
  k_mag_ref_.tau = params_.tau_mag_ref_s;
}

void CubexrFilter::reset() {
  const Params p = params_;
  const bool m = use_mag_;
  *this = CubexrFilter(p, m);
}

Eigen::Quaterniond CubexrFilter::q_E_I() const {
  const Eigen::Quaterniond q_E_Ep(Eigen::AngleAxisd(delta_rad_, Eigen::Vector3d::UnitZ()));
  return (q_E_Ep * q_inc_ * q_gyr_).normalized();
}

UpdateResult CubexrFilter::update_imu(const Eigen::Vector3d& gyr_rad_s,
                                      const Eigen::Vector3d& acc_m_s2, double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0 || dt_s > 1.0) return UpdateResult::kBadTimeStep;
  if (!gyr_rad_s.allFinite() || !acc_m_s2.allFinite()) return UpdateResult::kNonFinite;
  const double acc_norm = acc_m_s2.norm();

  if (!initialised_) {
    // Nothing to anchor the inclination to until the accelerometer reads something.
    if (acc_norm < 1e-3) return UpdateResult::kIgnored;
    initialised_ = true;
    q_gyr_.setIdentity();
    q_inc_ = to_vertical(acc_m_s2 / acc_norm);
    acc_mean_G_ = acc_lp_G_ = acc_m_s2;
    acc_samples_ = 1;
    acc_time_s_ = 0;
    rest_gyr_lp_ = gyr_rad_s;
    rest_acc_lp_ = acc_m_s2;
    return UpdateResult::kApplied;
  }
  mag_dt_s_ += dt_s;

  // --- Rest detection (deviation from a 0.5 s mean, and a small mean rate).
  const double kr = k_rest_(dt_s);
  rest_gyr_lp_ += kr * (gyr_rad_s - rest_gyr_lp_);
  rest_acc_lp_ += kr * (acc_m_s2 - rest_acc_lp_);
  const double th_g = params_.rest_gyr_th_rad_s;
  const bool still =
      (gyr_rad_s - rest_gyr_lp_).squaredNorm() < th_g * th_g &&
      (rest_gyr_lp_ - bias_).squaredNorm() < th_g * th_g &&
      (acc_m_s2 - rest_acc_lp_).squaredNorm() < params_.rest_acc_th_m_s2 * params_.rest_acc_th_m_s2;
  rest_time_s_ = still ? rest_time_s_ + dt_s : 0.0;
  const bool rest = is_rest();
  if (rest) {
    // At rest the mean reading is the bias (the paper's rest bias estimation).
    bias_ += k_bias_rest_(dt_s) * (rest_gyr_lp_ - bias_);
  }

  last_rate2_ = (gyr_rad_s - bias_).squaredNorm();

  // --- Strapdown integration, exact for a constant rate over dt:
  // q_gyr <- q_gyr * exp((w - b) dt).
  q_gyr_ = (q_gyr_ * quat_exp((gyr_rad_s - bias_) * dt_s)).normalized();

  // --- Accelerometer low pass in the almost-inertial frame G. The first tau_acc_s seconds are
  // a running mean (settles the start-up inclination quickly), which then initialises the
  // Butterworth.
  const Eigen::Vector3d acc_G = q_gyr_ * acc_m_s2;
  const bool startup = acc_time_s_ < params_.tau_acc_s;
  if (startup) {
    acc_time_s_ += dt_s;
    acc_samples_ += 1;
    acc_mean_G_ += (acc_G - acc_mean_G_) / acc_samples_;
    acc_lp_G_ = acc_mean_G_;
    if (acc_time_s_ >= params_.tau_acc_s) {
      acc_lp_.set_dt(dt_s);
      acc_lp_.init(acc_mean_G_);
    }
  } else {
    acc_lp_.set_dt(dt_s);
    acc_lp_G_ = acc_lp_.step(acc_G);
  }

  // --- Inclination correction: rotate q_inc about a horizontal axis so the filtered specific
  // force points up. Applied in full: the low pass is the smoothing.
  const Eigen::Vector3d a_Ep = q_inc_ * acc_lp_G_;
  const double a_norm = a_Ep.norm();
  if (a_norm > 1e-3) {
    const Eigen::Quaterniond corr = to_vertical(a_Ep / a_norm);
    q_inc_ = (corr * q_inc_).normalized();
    // Bias in motion: a residual body-frame bias e makes the correction turn at -R e
    // (R = q_E'_I), so e ~ -R^T theta/dt; a first-order update with tau_bias_motion_s
    // (dt cancels). Not at rest, where the mean gyro is the better measurement, and not
    // during the start-up running mean.
    const double max_rate = params_.bias_motion_max_rate_rad_s;
    if (!rest && params_.tau_bias_motion_s > 0 && !startup && last_rate2_ < max_rate * max_rate) {
      // Rotation vector of corr (w >= 0 by construction); per-sample corrections are tiny,
      // so 2 vec(q) is exact to third order.
      const Eigen::Vector3d theta_Ep = 2.0 * corr.vec();
      const Eigen::Vector3d theta_I = (q_inc_ * q_gyr_).conjugate() * theta_Ep;
      bias_ -= theta_I / params_.tau_bias_motion_s;
    }
  }
  const double bmax = params_.gyro_bias_max_rad_s;
  bias_ = bias_.cwiseMax(-bmax).cwiseMin(bmax);
  return UpdateResult::kApplied;
}

UpdateResult CubexrFilter::update_mag(const Eigen::Vector3d& mag_uT) {
  if (!mag_uT.allFinite()) return UpdateResult::kNonFinite;
  if (!use_mag_ || !initialised_) return UpdateResult::kIgnored;
  const double norm = mag_uT.norm();
  if (norm < 1.0 || norm > params_.mag_max_uT) return UpdateResult::kIgnored;  // zero/saturated
  const double dt = mag_dt_s_;
  if (!(dt > 0.0)) return UpdateResult::kIgnored;  // no IMU time since the last one
  mag_dt_s_ = 0.0;

  // Field in E' (tilt removed, heading not yet): its dip and horizontal direction.
  const Eigen::Vector3d m = q_inc_ * (q_gyr_ * mag_uT);
  const double dip = std::asin(std::clamp(m.z() / norm, -1.0, 1.0));
  const double horiz = std::hypot(m.x(), m.y());

  // --- Disturbance detection against the reference norm and dip.
  if (!mag_have_ref_) {
    mag_have_ref_ = true;
    mag_ref_norm_ = mag_cand_norm_ = norm;
    mag_ref_dip_ = mag_cand_dip_ = dip;
    mag_cand_s_ = 0;
  }
  const auto close = [&](double n_ref, double d_ref) {
    return std::abs(norm - n_ref) < params_.mag_norm_th * n_ref &&
           std::abs(dip - d_ref) < params_.mag_dip_th_rad;
  };
  if (close(mag_ref_norm_, mag_ref_dip_)) {
    mag_undisturbed_s_ += dt;
    const double kref = k_mag_ref_(dt);
    mag_ref_norm_ += kref * (norm - mag_ref_norm_);
    mag_ref_dip_ += kref * (dip - mag_ref_dip_);
    mag_cand_norm_ = mag_ref_norm_;
    mag_cand_dip_ = mag_ref_dip_;
    mag_cand_s_ = 0;
  } else {
    mag_undisturbed_s_ = 0;
    // A new steady field (moved to another place) becomes the reference once it has held long
    // enough; a magnet moving with the sensor does not hold still in norm and dip.
    if (close(mag_cand_norm_, mag_cand_dip_)) {
      mag_cand_s_ += dt;
      const double kc = k_mag_ref_(dt);
      mag_cand_norm_ += kc * (norm - mag_cand_norm_);
      mag_cand_dip_ += kc * (dip - mag_cand_dip_);
    } else {
      mag_cand_norm_ = norm;
      mag_cand_dip_ = dip;
      mag_cand_s_ = 0;
    }
    const double needed = mag_samples_ == 0 ? params_.mag_new_first_time_s : params_.mag_new_time_s;
    if (mag_cand_s_ >= needed) {
      mag_ref_norm_ = mag_cand_norm_;
      mag_ref_dip_ = mag_cand_dip_;
      mag_undisturbed_s_ = params_.mag_min_undisturbed_time_s;
    }
  }
  mag_trusted_ = mag_undisturbed_s_ >= params_.mag_min_undisturbed_time_s ||
                 (mag_samples_ == 0 && mag_undisturbed_s_ > 0);
  if (!mag_trusted_ || horiz < 1e-3 * norm) return UpdateResult::kApplied;

  // --- Heading correction: turn delta so the horizontal field points north
  // (+y); first-order, with a running mean over the first samples.
  const double target = wrap_pi(0.5 * kPi - std::atan2(m.y(), m.x()));
  mag_samples_ += 1;
  const double km = std::max(k_mag_(dt), 1.0 / mag_samples_);
  const double d_delta = km * wrap_pi(target - delta_rad_);
  delta_rad_ = wrap_pi(delta_rad_ + d_delta);
  // Bias in motion, vertical part: a residual bias e turns the heading at -(R e)_z, so the
  // heading correction observes the component the accelerometer cannot (as in update_imu).
  const double max_rate = params_.bias_motion_max_rate_rad_s;
  if (!is_rest() && params_.tau_bias_motion_s > 0 && km <= k_mag_.k &&
      last_rate2_ < max_rate * max_rate) {
    const Eigen::Vector3d theta_I =
        (q_inc_ * q_gyr_).conjugate() * Eigen::Vector3d(0.0, 0.0, d_delta);
    bias_ -= theta_I / params_.tau_bias_motion_s;
    const double bmax = params_.gyro_bias_max_rad_s;
    bias_ = bias_.cwiseMax(-bmax).cwiseMin(bmax);
  }
  return UpdateResult::kApplied;
}

CubexrFilter::Params CubexrFilter::params_from_json(const Json::Value& object) {
  if (!object.isObject()) {
    throw std::invalid_argument("cubexr params: expected a JSON object");
  }
  Params p;
  const std::pair<const char*, double Params::*> fields[] = {
      {"tau_acc_s", &Params::tau_acc_s},
      {"tau_mag_s", &Params::tau_mag_s},
      {"tau_bias_motion_s", &Params::tau_bias_motion_s},
      {"bias_motion_max_rate_rad_s", &Params::bias_motion_max_rate_rad_s},
      {"tau_bias_rest_s", &Params::tau_bias_rest_s},
      {"gyro_bias_max_rad_s", &Params::gyro_bias_max_rad_s},
      {"rest_tau_s", &Params::rest_tau_s},
      {"rest_gyr_th_rad_s", &Params::rest_gyr_th_rad_s},
      {"rest_acc_th_m_s2", &Params::rest_acc_th_m_s2},
      {"rest_min_time_s", &Params::rest_min_time_s},
      {"mag_norm_th", &Params::mag_norm_th},
      {"mag_dip_th_rad", &Params::mag_dip_th_rad},
      {"mag_min_undisturbed_time_s", &Params::mag_min_undisturbed_time_s},
      {"tau_mag_ref_s", &Params::tau_mag_ref_s},
      {"mag_new_time_s", &Params::mag_new_time_s},
      {"mag_new_first_time_s", &Params::mag_new_first_time_s},
      {"mag_max_uT", &Params::mag_max_uT},
  };
  for (const std::string& key : object.getMemberNames()) {
    bool found = false;
    for (const auto& [name, member] : fields) {
      if (key != name) continue;
      found = true;
      const Json::Value& v = object[key];
      if (!v.isNumeric() || v.isBool() || !std::isfinite(v.asDouble()) || v.asDouble() < 0) {
        throw std::invalid_argument("cubexr params: '" + key +
                                    "' must be a finite non-negative number");
      }
      p.*member = v.asDouble();
    }
    if (!found) throw std::invalid_argument("cubexr params: unknown key '" + key + "'");
  }
  return p;
}

}  // namespace cubexr::imu
