// The error-state Kalman filter of the main fusion mode: the nominal state, its IMU propagation
// and the camera-pose update (Solà, "Quaternion kinematics for the error-state Kalman filter",
// 2017, §5–§7 — the formulation followed; the seed's future work asks for a Kalman filter).
//
// Nominal state x: p_W_I, v_W_I, q_W_I, gyro bias b_g, accelerometer bias b_a (both in I), the
// extrinsics of the measured body M in I — the lever arm l_I = p_I_M and the rotation q_I_M (the
// body's axes are nominally known, but a mount or a reference is never aligned to better than a
// degree or two, and a degree of misalignment turns 2 rad of rotation in an occlusion into 2° of
// tilt, i.e. 17 cm of gravity leak after 1 s) — and the IMU–camera time offset t_d (IMU time of a
// camera exposure = camera time + t_d), the scale factors of both sensors and their cross-axis
// sensitivities (the off-diagonal entries of each triad's matrix, 6 per sensor). Error state δx
// (40): [δp, δv, δθ (local: q = q̂ ⊗ Exp(δθ)), δb_g, δb_a, δl, δt_d, δφ (q_I_M = q̂_I_M ⊗ Exp(δφ)),
//        δs_a, δs_g, δm_a, δm_g].
//
// Propagation over an interval dt with mean readings ω_m, a_m (the mean of the interval's two
// samples: midpoint integration, so a 500°/s turn at 285 Hz is not shifted by half a sample):
//   ω = (1 + s_g)∘(ω_m − b_g) + N(m_g)(ω_m − b_g),  a = (1 + s_a)∘(a_m − b_a) + N(m_a)(a_m − b_a),
//   R_½ = R ⊗ Exp(ω dt/2)  (N(m): the off-diagonal matrix of m = (xy, xz, yx, yz, zx, zy))
//   q ← q ⊗ Exp(ω dt);  a_W = R_½ a + g_W;  p ← p + v dt + ½ a_W dt²;  v ← v + a_W dt
// (the discrete form of seed eq. 2.23–2.25). Error dynamics:
//   δṗ = δv,  δv̇ = −R[a]× δθ − R δb_a + R diag(a_m − b_a) δs_a + R D(a_m − b_a) δm_a − R n_a,
//   δθ̇ = −[ω]× δθ − δb_g + diag(ω_m − b_g) δs_g + D(ω_m − b_g) δm_g − n_g
//   (D(u) m = N(m) u; scale and cross-axis ≪ 1: their factors ≈ 1 on the biases),
//   δḃ_g = n_bg,  δḃ_a = n_ba,  δl̇ = n_l,  δṫ_d = n_td.
// Φ = I + A is sparse (only the p, v, θ rows differ from I), so Φ P Φᵀ = P + AP + (AP)ᵀ + A P Aᵀ
// is formed from 3×3 and 3×6 blocks: ~7 k multiply-adds instead of 128 k for the two dense
// products.
//
// Camera update, the pose of M: q̂_W_M = q_W_I ⊗ q_I_M, p̂_W_M = p_W_I + R l. Residual
// r = [Log(q_meas ⊗ q̂_W_M⁻¹) (in W), p_meas − p̂_W_M]; Jacobian blocks
//   rotation: ∂/∂δθ = R,          ∂/∂δt_d = R ω,  ∂/∂δφ = R R_I_M
//   position: ∂/∂δp = I, ∂/∂δθ = −R[l]×, ∂/∂δl = R, ∂/∂δt_d = v + R(ω × l)
// Mahalanobis gate d² = rᵀ S⁻¹ r against χ²(6); optimal-gain covariance update; injection and
// the reset Jacobian G = diag(…, I − ½[δθ]×, …).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

namespace cubexr::fusion {

inline constexpr int kEskfDim = 40;
using EskfCovariance = Eigen::Matrix<double, kEskfDim, kEskfDim>;

struct EskfIndex {
  static constexpr int kP = 0, kV = 3, kTheta = 6, kBg = 9, kBa = 12, kLever = 15, kTd = 18,
                       kRot = 19, kAccScale = 22, kGyroScale = 25,
                       kAccCrossAxis = 28, kGyroCrossAxis = 34;
};

struct EskfState {
  int64_t t_ns = 0;  // IMU time this state holds at
  Eigen::Vector3d p_W_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W_I = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_bias_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_I_M = Eigen::Vector3d::Zero();  // lever arm
  Eigen::Quaterniond q_I_M = Eigen::Quaterniond::Identity();
  // Scale-factor errors, per axis: a = (1 + s_a) ∘ (a_m − b_a), ω = (1 + s_g) ∘ (ω_m − b_g).
  // A 1 % accelerometer scale error is 0.1 m/s² of gravity that moves between axes as the body
  // turns — a bias no constant-bias model can hold (5 cm after 1 s).
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero();
  // Cross-axis sensitivities, the off-diagonal entries (xy, xz, yx, yz, zx, zy) of each triad's
  // matrix (MPU-9250: ±2 %). 1 % of gravity read on the wrong axis moves between axes as the body
  // turns like the scale error above; 1 % of a 2 rad turn is 1° of tilt. Both showed in BROAD's
  // occlusions (position RMSE 10.0 -> 9.0 mm with these states).
  Eigen::Matrix<double, 6, 1> acc_cross_axis = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> gyro_cross_axis = Eigen::Matrix<double, 6, 1>::Zero();
  double time_offset_s = 0.0;
};

// The mean readings over one propagation interval (see the header comment).
struct ImuInterval {
  int64_t t0_ns = 0, t1_ns = 0;
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();
  // A knock's excess acceleration in this interval, as the velocity increment it makes (m/s):
  // the filter widens its velocity uncertainty by as much (eskf_fusion.hpp).
  double knock_dv_m_s = 0.0;
};

struct EskfNoise {
  // Continuous-time densities. The MPU-9250 data sheet gives 0.01 °/s/√Hz and 300 µg/√Hz; the
  // defaults are ~5× that, the usual margin for vibration, scale and misalignment errors that
  // the model leaves out (and what BROAD's hand-held trials need to stay consistent).
  double gyro_noise_rad_s_sqrt_hz = 1.0e-3;
  double acc_noise_m_s2_sqrt_hz = 1.5e-2;
  // Bias random walks: in-run instability of a consumer MEMS IMU over minutes.
  double gyro_bias_walk_rad_s2_sqrt_hz = 2.0e-5;
  double acc_bias_walk_m_s3_sqrt_hz = 2.0e-4;
  double lever_arm_walk_m_sqrt_s = 0.0;   // rigid mount
  double time_offset_walk_sqrt_s = 1.0e-5;  // s/√s: slow drift of the exposure timing
};

// D(u): N(m) u = D(u) m for the off-diagonal matrix N(m) of m = (xy, xz, yx, yz, zx, zy).
Eigen::Matrix<double, 3, 6> cross_axis_jacobian(const Eigen::Vector3d& u);

// The readings corrected by the state's biases, scale factors and cross-axis sensitivities.
Eigen::Vector3d corrected_rate(const EskfState& x, const Eigen::Vector3d& gyr_rad_s);
Eigen::Vector3d corrected_acceleration(const EskfState& x, const Eigen::Vector3d& acc_m_s2);

// Propagates the nominal state over `dt_s` with the interval's mean readings (t_ns is the
// caller's: it knows the exact end time).
void propagate_nominal(EskfState& x, const ImuInterval& in, double dt_s);
// Φ P Φᵀ + Q over `dt_s`, linearised at the state *before* the step (x as it was).
void propagate_covariance(EskfCovariance& P, const EskfState& x, const ImuInterval& in,
                          double dt_s, const EskfNoise& noise, bool lever_arm_estimated,
                          bool time_offset_estimated);

struct PoseMeasurement {
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

struct UpdateOutcome {
  bool applied = false;
  double mahalanobis_sq = 0.0;
};

// The camera-pose residual and its Jacobian at the state (before any update).
struct PoseResidual {
  Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, kEskfDim> H = Eigen::Matrix<double, 6, kEskfDim>::Zero();
};
PoseResidual pose_residual(const EskfState& x, const PoseMeasurement& z,
                           const Eigen::Vector3d& w_I_rad_s);

// The camera-pose update at the state's time. `w_I_rad_s`: the bias-corrected angular rate
// there (for the time-offset column). Gated when d² > gate_chi2 (state untouched).
UpdateOutcome update_pose(EskfState& x, EskfCovariance& P, const PoseMeasurement& z,
                          const Eigen::Vector3d& w_I_rad_s, double gate_chi2);

// A generic linear(ised) update with a measurement of dimension D: residual r, Jacobian H
// (D×kEskfDim), noise Rm. Used by the camera update and the rest pseudo-measurements. Gated when
// d² > gate_chi2 (≤ 0: no gate). The covariance update is the optimal-gain form P − K S Kᵀ,
// except when the prior is more than `joseph_ratio` times wider than the measurement (the
// largest diagonal entry of H P Hᵀ over the smallest of Rm: a camera returning after a long
// outage, metres of prior against a fraction of a millimetre): there the difference of two
// nearly equal numbers loses the small posterior and can turn it negative, and the Joseph form
// (I − KH) P (I − KH)ᵀ + K Rm Kᵀ, a sum of positive terms, is used instead.
template <int D>
UpdateOutcome apply_update(EskfState& x, EskfCovariance& P, const Eigen::Matrix<double, D, 1>& r,
                           const Eigen::Matrix<double, D, kEskfDim>& H,
                           const Eigen::Matrix<double, D, D>& Rm, double gate_chi2,
                           double joseph_ratio = std::numeric_limits<double>::infinity());

// Adds δx to the nominal state and applies the reset Jacobian to P.
void inject_error(EskfState& x, EskfCovariance& P, const Eigen::Matrix<double, kEskfDim, 1>& dx);

// Exp/Log of SO(3) on quaternions (rotation vector in rad).
Eigen::Quaterniond quaternion_exp(const Eigen::Vector3d& rotation_vector);
Eigen::Vector3d quaternion_log(const Eigen::Quaterniond& q);
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

}  // namespace cubexr::fusion
