#include "core/fusion/eskf.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "core/imu/strapdown.hpp"

namespace cubexr::fusion {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using I = EskfIndex;

Matrix3d skew(const Vector3d& v) {
  Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Quaterniond quaternion_exp(const Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-9) {
    // Second-order series: keeps tiny steps exact to double precision.
    return Quaterniond(1.0 - angle * angle / 8.0, 0.5 * rotation_vector.x(),
                       0.5 * rotation_vector.y(), 0.5 * rotation_vector.z())
        .normalized();
  }
  const double half = 0.5 * angle;
  const Vector3d axis_sin = rotation_vector * (std::sin(half) / angle);
  return Quaterniond(std::cos(half), axis_sin.x(), axis_sin.y(), axis_sin.z());
}

Vector3d quaternion_log(const Quaterniond& q_in) {
  // The shorter of the two rotations q and −q represent.
  const Quaterniond q = q_in.w() < 0.0 ? Quaterniond(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z())
                                       : q_in;
  const Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-9) return 2.0 * v / q.w();
  return v * (2.0 * std::atan2(s, q.w()) / s);
}

Eigen::Matrix<double, 3, 6> cross_axis_jacobian(const Vector3d& u) {
  Eigen::Matrix<double, 3, 6> D = Eigen::Matrix<double, 3, 6>::Zero();
  D(0, 0) = u.y();
  D(0, 1) = u.z();
  D(1, 2) = u.x();
  D(1, 3) = u.z();
  D(2, 4) = u.x();
  D(2, 5) = u.y();
  return D;
}

Vector3d corrected_rate(const EskfState& x, const Vector3d& gyr_rad_s) {
  const Vector3d u = gyr_rad_s - x.gyro_bias_rad_s;
  return (Vector3d::Ones() + x.gyro_scale).cwiseProduct(u) +
         cross_axis_jacobian(u) * x.gyro_cross_axis;
}

Vector3d corrected_acceleration(const EskfState& x, const Vector3d& acc_m_s2) {
  const Vector3d u = acc_m_s2 - x.acc_bias_m_s2;
  return (Vector3d::Ones() + x.acc_scale).cwiseProduct(u) + cross_axis_jacobian(u) * x.acc_cross_axis;
}

void propagate_nominal(EskfState& x, const ImuInterval& in, double dt_s) {
  const Vector3d w = corrected_rate(x, in.gyr_rad_s);
  const Vector3d a = corrected_acceleration(x, in.acc_m_s2);
  const Quaterniond q_half = x.q_W_I * quaternion_exp(0.5 * dt_s * w);
  const Vector3d a_W = q_half * a + imu::gravity_W_m_s2();
  x.p_W_I += x.v_W_I * dt_s + 0.5 * dt_s * dt_s * a_W;
  x.v_W_I += a_W * dt_s;
  x.q_W_I = (x.q_W_I * quaternion_exp(dt_s * w)).normalized();
}

void propagate_covariance(EskfCovariance& P, const EskfState& x, const ImuInterval& in,
                          double dt_s, const EskfNoise& noise, bool lever_arm_estimated,
                          bool time_offset_estimated) {
  const Vector3d w_unscaled = in.gyr_rad_s - x.gyro_bias_rad_s;
  const Vector3d a_unscaled = in.acc_m_s2 - x.acc_bias_m_s2;
  const Vector3d w = corrected_rate(x, in.gyr_rad_s);
  const Vector3d a = corrected_acceleration(x, in.acc_m_s2);
  const Matrix3d R = (x.q_W_I * quaternion_exp(0.5 * dt_s * w)).toRotationMatrix();
  const double dt2 = dt_s * dt_s;

  // A = Φ − I, non-zero blocks only (rows p, v, θ).
  const Matrix3d A_vth = -R * skew(a) * dt_s;
  const Matrix3d A_vba = -R * dt_s;
  const Matrix3d A_pth = 0.5 * dt_s * A_vth;
  const Matrix3d A_pba = 0.5 * dt_s * A_vba;
  // Exact for the attitude error: Exp(−ω dt).
  const Matrix3d A_thth = quaternion_exp(-dt_s * w).toRotationMatrix() - Matrix3d::Identity();
  const double A_thbg = -dt_s;  // × I
  const Matrix3d A_vsa = R * a_unscaled.asDiagonal() * dt_s;
  const Matrix3d A_psa = 0.5 * dt_s * A_vsa;
  const Matrix3d A_thsg = Matrix3d(w_unscaled.asDiagonal()) * dt_s;
  const Eigen::Matrix<double, 3, 6> A_vma = R * cross_axis_jacobian(a_unscaled) * dt_s;
  const Eigen::Matrix<double, 3, 6> A_pma = 0.5 * dt_s * A_vma;
  const Eigen::Matrix<double, 3, 6> A_thmg = cross_axis_jacobian(w_unscaled) * dt_s;

  // M = A P (9 × 40): rows p, v, θ.
  Eigen::Matrix<double, 9, kEskfDim> M;
  M.middleRows<3>(0) = dt_s * P.middleRows<3>(I::kV) + A_pth * P.middleRows<3>(I::kTheta) +
                       A_pba * P.middleRows<3>(I::kBa) + A_psa * P.middleRows<3>(I::kAccScale) +
                       A_pma * P.middleRows<6>(I::kAccCrossAxis);
  M.middleRows<3>(3) = A_vth * P.middleRows<3>(I::kTheta) + A_vba * P.middleRows<3>(I::kBa) +
                       A_vsa * P.middleRows<3>(I::kAccScale) +
                       A_vma * P.middleRows<6>(I::kAccCrossAxis);
  M.middleRows<3>(6) = A_thth * P.middleRows<3>(I::kTheta) + A_thbg * P.middleRows<3>(I::kBg) +
                       A_thsg * P.middleRows<3>(I::kGyroScale) +
                       A_thmg * P.middleRows<6>(I::kGyroCrossAxis);

  // N = M Aᵀ (9 × 9): columns p, v, θ.
  Eigen::Matrix<double, 9, 9> N;
  N.middleCols<3>(0) = dt_s * M.middleCols<3>(I::kV) +
                       M.middleCols<3>(I::kTheta) * A_pth.transpose() +
                       M.middleCols<3>(I::kBa) * A_pba.transpose() +
                       M.middleCols<3>(I::kAccScale) * A_psa.transpose() +
                       M.middleCols<6>(I::kAccCrossAxis) * A_pma.transpose();
  N.middleCols<3>(3) = M.middleCols<3>(I::kTheta) * A_vth.transpose() +
                       M.middleCols<3>(I::kBa) * A_vba.transpose() +
                       M.middleCols<3>(I::kAccScale) * A_vsa.transpose() +
                       M.middleCols<6>(I::kAccCrossAxis) * A_vma.transpose();
  N.middleCols<3>(6) = M.middleCols<3>(I::kTheta) * A_thth.transpose() +
                       A_thbg * M.middleCols<3>(I::kBg) +
                       M.middleCols<3>(I::kGyroScale) * A_thsg.transpose() +
                       M.middleCols<6>(I::kGyroCrossAxis) * A_thmg.transpose();

  P.topRows<9>() += M;
  P.leftCols<9>() += M.transpose();
  P.topLeftCorner<9, 9>() += N;

  // Q: isotropic densities, so R σ² Rᵀ = σ² I.
  const double q_v = noise.acc_noise_m_s2_sqrt_hz * noise.acc_noise_m_s2_sqrt_hz * dt_s;
  const double q_th = noise.gyro_noise_rad_s_sqrt_hz * noise.gyro_noise_rad_s_sqrt_hz * dt_s;
  const double q_bg =
      noise.gyro_bias_walk_rad_s2_sqrt_hz * noise.gyro_bias_walk_rad_s2_sqrt_hz * dt_s;
  const double q_ba = noise.acc_bias_walk_m_s3_sqrt_hz * noise.acc_bias_walk_m_s3_sqrt_hz * dt_s;
  for (int k = 0; k < 3; ++k) {
    P(I::kP + k, I::kP + k) += q_v * dt2 / 3.0;  // integrated white acceleration
    P(I::kV + k, I::kV + k) += q_v;
    P(I::kTheta + k, I::kTheta + k) += q_th;
    P(I::kBg + k, I::kBg + k) += q_bg;
    P(I::kBa + k, I::kBa + k) += q_ba;
    if (lever_arm_estimated) {
      P(I::kLever + k, I::kLever + k) +=
          noise.lever_arm_walk_m_sqrt_s * noise.lever_arm_walk_m_sqrt_s * dt_s;
    }
  }
  if (time_offset_estimated) {
    P(I::kTd, I::kTd) += noise.time_offset_walk_sqrt_s * noise.time_offset_walk_sqrt_s * dt_s;
  }
}

void inject_error(EskfState& x, EskfCovariance& P, const Eigen::Matrix<double, kEskfDim, 1>& dx) {
  const Vector3d d_theta = dx.segment<3>(I::kTheta);
  x.p_W_I += dx.segment<3>(I::kP);
  x.v_W_I += dx.segment<3>(I::kV);
  x.q_W_I = (x.q_W_I * quaternion_exp(d_theta)).normalized();
  x.gyro_bias_rad_s += dx.segment<3>(I::kBg);
  x.acc_bias_m_s2 += dx.segment<3>(I::kBa);
  x.p_I_M += dx.segment<3>(I::kLever);
  x.time_offset_s += dx(I::kTd);
  x.q_I_M = (x.q_I_M * quaternion_exp(dx.segment<3>(I::kRot))).normalized();
  x.acc_scale += dx.segment<3>(I::kAccScale);
  x.gyro_scale += dx.segment<3>(I::kGyroScale);
  x.acc_cross_axis += dx.segment<6>(I::kAccCrossAxis);
  x.gyro_cross_axis += dx.segment<6>(I::kGyroCrossAxis);
  // Reset Jacobian (Solà eq. 287): the error is now expressed about the corrected attitude.
  const Matrix3d G = Matrix3d::Identity() - 0.5 * skew(d_theta);
  P.middleRows<3>(I::kTheta) = (G * P.middleRows<3>(I::kTheta)).eval();
  P.middleCols<3>(I::kTheta) = (P.middleCols<3>(I::kTheta) * G.transpose()).eval();
}

template <int D>
UpdateOutcome apply_update(EskfState& x, EskfCovariance& P, const Eigen::Matrix<double, D, 1>& r,
                           const Eigen::Matrix<double, D, kEskfDim>& H,
                           const Eigen::Matrix<double, D, D>& Rm, double gate_chi2,
                           double joseph_ratio) {
  UpdateOutcome out;
  const Eigen::Matrix<double, kEskfDim, D> PHt = P * H.transpose();
  const Eigen::Matrix<double, D, D> HPHt = H * PHt;
  const Eigen::Matrix<double, D, D> S = HPHt + Rm;
  const Eigen::LDLT<Eigen::Matrix<double, D, D>> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  out.mahalanobis_sq = r.dot(ldlt.solve(r));
  if (!std::isfinite(out.mahalanobis_sq)) return out;
  if (gate_chi2 > 0.0 && out.mahalanobis_sq > gate_chi2) return out;
  // K = P Hᵀ S⁻¹ (S symmetric).
  const Eigen::Matrix<double, kEskfDim, D> K = ldlt.solve(PHt.transpose()).transpose();
  const Eigen::Matrix<double, kEskfDim, 1> dx = K * r;
  if (!dx.allFinite()) return out;
  if (HPHt.diagonal().maxCoeff() > joseph_ratio * Rm.diagonal().minCoeff()) {
    // Joseph form (header): only for a prior far wider than the measurement.
    const EskfCovariance A = EskfCovariance::Identity() - K * H;
    P = (A * P * A.transpose()).eval();
    P.noalias() += K * Rm * K.transpose();
  } else {
    // P − K S Kᵀ = P − K (P Hᵀ)ᵀ: the optimal-gain form, 40·40·D multiply-adds instead of the
    // Joseph form's 2·40³ (a third of the filter's cost at 30 Hz).
    P.noalias() -= K * PHt.transpose();
  }
  P = 0.5 * (P + P.transpose()).eval();  // symmetrised against round-off
  inject_error(x, P, dx);
  out.applied = true;
  return out;
}

template UpdateOutcome apply_update<3>(EskfState&, EskfCovariance&, const Eigen::Matrix<double, 3, 1>&,
                                       const Eigen::Matrix<double, 3, kEskfDim>&,
                                       const Eigen::Matrix<double, 3, 3>&, double, double);
template UpdateOutcome apply_update<6>(EskfState&, EskfCovariance&, const Eigen::Matrix<double, 6, 1>&,
                                       const Eigen::Matrix<double, 6, kEskfDim>&,
                                       const Eigen::Matrix<double, 6, 6>&, double, double);

PoseResidual pose_residual(const EskfState& x, const PoseMeasurement& z,
                           const Vector3d& w_I_rad_s) {
  const Matrix3d R = x.q_W_I.toRotationMatrix();
  const Quaterniond q_W_M_hat = x.q_W_I * x.q_I_M;
  const Vector3d p_W_M_hat = x.p_W_I + R * x.p_I_M;
  PoseResidual out;
  out.r.head<3>() = quaternion_log(z.q_W_M * q_W_M_hat.inverse());
  out.r.tail<3>() = z.p_W_M - p_W_M_hat;
  out.H.block<3, 3>(0, I::kTheta) = R;
  out.H.block<3, 1>(0, I::kTd) = R * w_I_rad_s;
  out.H.block<3, 3>(0, I::kRot) = q_W_M_hat.toRotationMatrix();
  out.H.block<3, 3>(3, I::kP) = Matrix3d::Identity();
  out.H.block<3, 3>(3, I::kTheta) = -R * skew(x.p_I_M);
  out.H.block<3, 3>(3, I::kLever) = R;
  out.H.block<3, 1>(3, I::kTd) = x.v_W_I + R * w_I_rad_s.cross(x.p_I_M);
  return out;
}

UpdateOutcome update_pose(EskfState& x, EskfCovariance& P, const PoseMeasurement& z,
                          const Vector3d& w_I_rad_s, double gate_chi2) {
  const PoseResidual res = pose_residual(x, z, w_I_rad_s);
  return apply_update<6>(x, P, res.r, res.H, z.covariance, gate_chi2);
}

}  // namespace cubexr::fusion
