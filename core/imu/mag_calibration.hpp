// Magnetometer calibration (seed §2.2.1.2, eq. 2.10-2.14, Fig. 2.8).
//
// Model (eq. 2.10): m_corr = R_m K_s (m_raw - m_h): hard iron m_h (µT), soft iron K_s, and the
// rotation R_m from the magnetometer axes to the IMU axes. Here the ellipsoid fits return
// `soft_iron` = K_s (calibrated m = soft_iron (raw - hard_iron)); R_m cannot come from the
// magnetometer alone (any rotation of a sphere is the same sphere) and is estimated from the
// constancy of the dip angle between gravity and the field (estimate_mag_alignment).
//
// Three fits of the same raw data:
//  - Merayo et al. linear least squares (the seed's method): the general quadric
//    x^T M x + n^T x = 1 in linear least squares, centre -M^-1 n / 2, and the calibration matrix
//    as the upper-triangular factor of M (Cholesky): Merayo's non-orthogonal sensor basis
//    (eq. 2.11) mapped onto an orthogonal one, with the sensitivities of eq. 2.12 on its diagonal.
//  - The simple min/max method: centre = mid-range per axis, per-axis scale = mean half-range /
//    half-range of the axis (an orthogonal rescaling only).
//  - A constrained ellipsoid fit (Li & Griffiths 2004): the quadric under the constraint
//    4J - I^2 = 1 that makes it an ellipsoid even for poorly spread data, then K_s = the SPD
//    square root of the normalised quadric matrix (Eigen only).
// The absolute scale of K_s is not observable from the field alone: without a reference field
// the fits keep det(K_s) = 1 (the volume of the raw ellipsoid) and report the resulting norm.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

namespace cubexr::imu {

enum class MagFitMethod { kMerayo, kMinMax, kEllipsoid };
const char* to_string(MagFitMethod method);

struct MagCalibration {
  MagFitMethod method = MagFitMethod::kEllipsoid;
  Eigen::Vector3d hard_iron_uT = Eigen::Vector3d::Zero();
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();  // m = soft_iron (raw - hard_iron)
  double field_norm_uT = 0.0;  // mean |m| of the calibrated data
  double residual_uT = 0.0;    // std of |m| of the calibrated data
  double coverage = 0.0;  // fraction of the sphere bins raw - hard_iron visits (SphereCoverage)
  std::size_t samples = 0;

  Eigen::Vector3d apply(const Eigen::Vector3d& raw_uT) const {
    return soft_iron * (raw_uT - hard_iron_uT);
  }
};

struct MagFitParams {
  // Known local field (µT, e.g. from a geomagnetic model); 0: keep det(soft_iron) = 1.
  double reference_field_uT = 0.0;
};

// Each throws std::invalid_argument for fewer than 10 samples (min/max: 2) and std::runtime_error
// when the data do not describe an ellipsoid (too little orientation coverage).
MagCalibration fit_mag_merayo(const std::vector<Eigen::Vector3d>& raw_uT,
                              const MagFitParams& params = {});
MagCalibration fit_mag_min_max(const std::vector<Eigen::Vector3d>& raw_uT,
                               const MagFitParams& params = {});
MagCalibration fit_mag_ellipsoid(const std::vector<Eigen::Vector3d>& raw_uT,
                                 const MagFitParams& params = {});
MagCalibration fit_mag(MagFitMethod method, const std::vector<Eigen::Vector3d>& raw_uT,
                       const MagFitParams& params = {});

// Mean and std of |soft_iron (raw - hard_iron)|: the residual of a calibration on any data
// (identity and zero give the raw spread, the "before" figure).
struct FieldNormStats {
  double mean_uT = 0.0;
  double std_uT = 0.0;
};
FieldNormStats field_norm_stats(const std::vector<Eigen::Vector3d>& raw_uT,
                                const Eigen::Vector3d& hard_iron_uT = Eigen::Vector3d::Zero(),
                                const Eigen::Matrix3d& soft_iron = Eigen::Matrix3d::Identity());

// Orientation coverage: the unit sphere cut into equal-area bins (bands of equal height in z,
// each cut into equal azimuth sectors: Archimedes' hat-box theorem makes them equal in area).
// Add directions (any length, not zero); coverage() is the fraction of bins hit. For a progress
// bar while calibrating, add raw - (a running centre estimate).
class SphereCoverage {
 public:
  static constexpr int kBands = 6;
  static constexpr int kSectors = 12;  // 72 bins of ~570 deg^2, ~24 deg across
  void add(const Eigen::Vector3d& direction);
  double coverage() const;
  int bins_hit() const { return hit_count_; }
  static constexpr int bin_count() { return kBands * kSectors; }
  void reset();

 private:
  std::array<bool, kBands * kSectors> hit_{};
  int hit_count_ = 0;
};
double orientation_coverage(const std::vector<Eigen::Vector3d>& directions);

// Whether a fit describes the Earth's field, judged on the raw readings (so neither the fit's
// scale rule nor a --field-uT can hide a bad recording). A nearly still recording fits a tiny
// ellipsoid to its noise, which every calibrated direction then "covers": its raw readings sit
// at a few µT from the fitted centre instead of the field's 22-67 µT, and span a sliver of the
// sphere.
struct MagFitAssessment {
  double radius_uT = 0.0;  // mean |raw - hard_iron|: the field strength as the sensor reads it
  // sqrt of the smallest eigenvalue of the raw readings' covariance / radius: 0.58 for a sphere
  // covered evenly, 0.29 along the axis of a hemisphere, ~0 for a turn about one axis.
  double spread_ratio = 0.0;
  double coverage = 0.0;  // SphereCoverage of raw - hard_iron (raw directions about the centre)
};
struct MagPlausibility {
  // The geomagnetic field is 22-67 µT at the surface; a little room for an uncalibrated scale.
  double min_field_uT = 15.0;
  double max_field_uT = 80.0;
  double min_spread_ratio = 0.15;
  double min_coverage = 0.3;
};
MagFitAssessment assess_mag_fit(const std::vector<Eigen::Vector3d>& raw_uT,
                                const MagCalibration& calibration);

// The magnetometer-to-IMU rotation R_m of eq. 2.10 (m_I = R_m m_mag) from simultaneous
// accelerometer readings and calibrated magnetometer readings: at rest (or slowly moving) the
// angle between gravity and the field is the local dip, whatever the orientation, so R_m is the
// rotation minimising the variance of a_hat . (R_m m_hat). Gauss-Newton on SO(3) from identity
// (the misalignment of a mounted chip is a few degrees after the firmware's axis permutation).
struct MagAlignmentParams {
  // Only samples with | |a| - g | below this: the specific force is then mostly gravity.
  double acc_norm_tolerance_m_s2 = 0.5;
  int max_iterations = 30;
};
struct MagAlignment {
  Eigen::Matrix3d R_I_M = Eigen::Matrix3d::Identity();  // m_I = R_I_M m_mag
  double dip_rad = 0.0;       // field inclination below the horizon (positive: pointing down)
  double residual_rad = 0.0;  // rms spread of the gravity-field angle after alignment
  double residual_before_rad = 0.0;  // the same with R = identity
  std::size_t samples = 0;
};
// Throws std::invalid_argument on size mismatch or fewer than 20 usable samples, and
// std::runtime_error when the orientations do not constrain all three axes.
MagAlignment estimate_mag_alignment(const std::vector<Eigen::Vector3d>& acc_m_s2,
                                    const std::vector<Eigen::Vector3d>& mag_calibrated_uT,
                                    const MagAlignmentParams& params = {});

// A = R P with R a rotation and P symmetric positive definite (for storing a Merayo
// triangular matrix as soft iron + alignment). Throws std::runtime_error if A is singular.
struct PolarDecomposition {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d spd = Eigen::Matrix3d::Identity();
};
PolarDecomposition polar_decomposition(const Eigen::Matrix3d& a);

}  // namespace cubexr::imu
