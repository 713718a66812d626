#include "core/imu/mag_calibration.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "core/util/units.hpp"

namespace cubexr::imu {

namespace {

using util::kStandardGravity;

// Data centred and scaled to unit rms radius, so the quadric's monomials (x^2 ... 1) are of
// similar size and the normal equations stay well conditioned.
struct Normalisation {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double scale = 1.0;
};

Normalisation normalisation_of(const std::vector<Eigen::Vector3d>& raw) {
  Normalisation norm;
  for (const Eigen::Vector3d& x : raw) norm.mean += x;
  norm.mean /= static_cast<double>(raw.size());
  double sq = 0.0;
  for (const Eigen::Vector3d& x : raw) sq += (x - norm.mean).squaredNorm();
  norm.scale = std::sqrt(sq / static_cast<double>(raw.size()));
  if (!(norm.scale > 0.0)) throw std::runtime_error("magnetometer data has no spread");
  return norm;
}

// Row of the design matrix for a x^2 + b y^2 + c z^2 + 2f yz + 2g xz + 2h xy + 2p x + 2q y +
// 2r z + d.
Eigen::Matrix<double, 1, 10> quadric_row(const Eigen::Vector3d& v) {
  Eigen::Matrix<double, 1, 10> row;
  row << v.x() * v.x(), v.y() * v.y(), v.z() * v.z(), 2 * v.y() * v.z(), 2 * v.x() * v.z(),
      2 * v.x() * v.y(), 2 * v.x(), 2 * v.y(), 2 * v.z(), 1.0;
  return row;
}

// Centre and the matrix Q (of (x - c)^T Q (x - c) = 1) of the quadric, in raw coordinates.
struct Ellipsoid {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d shape = Eigen::Matrix3d::Identity();  // SPD
};

Ellipsoid ellipsoid_from_quadric(const Eigen::Matrix<double, 10, 1>& v, const Normalisation& n) {
  Eigen::Matrix3d m;
  m << v(0), v(5), v(4), v(5), v(1), v(3), v(4), v(3), v(2);
  const Eigen::Vector3d half_linear(v(6), v(7), v(8));
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(m);
  if (!lu.isInvertible()) throw std::runtime_error("magnetometer fit: degenerate quadric");
  const Eigen::Vector3d centre_n = -lu.solve(half_linear);
  const double k = centre_n.dot(m * centre_n) - v(9);
  Eigen::Matrix3d shape_n = m / k;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(shape_n);
  if (!(eig.eigenvalues().minCoeff() > 0.0)) {
    throw std::runtime_error(
        "magnetometer fit: the data do not describe an ellipsoid (cover more orientations)");
  }
  Ellipsoid e;
  e.centre = n.mean + n.scale * centre_n;
  e.shape = shape_n / (n.scale * n.scale);
  return e;
}

Eigen::Matrix3d spd_sqrt(const Eigen::Matrix3d& spd) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(spd);
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
         eig.eigenvectors().transpose();
}

// The raw directions about the fitted centre, not the calibrated ones: a soft iron fitted to a
// sliver of the sphere stretches that sliver over every direction.
double coverage_about(const std::vector<Eigen::Vector3d>& raw, const Eigen::Vector3d& centre) {
  SphereCoverage coverage;
  for (const Eigen::Vector3d& x : raw) coverage.add(x - centre);
  return coverage.coverage();
}

// unit_matrix maps the raw ellipsoid onto the unit sphere; choose the overall scale.
void finish(MagCalibration& cal, const Eigen::Matrix3d& unit_matrix,
            const std::vector<Eigen::Vector3d>& raw, const MagFitParams& params) {
  double scale = params.reference_field_uT;
  if (!(scale > 0.0)) scale = std::cbrt(1.0 / unit_matrix.determinant());  // det = 1
  cal.soft_iron = scale * unit_matrix;
  const FieldNormStats stats = field_norm_stats(raw, cal.hard_iron_uT, cal.soft_iron);
  cal.field_norm_uT = stats.mean_uT;
  cal.residual_uT = stats.std_uT;
  cal.samples = raw.size();
  cal.coverage = coverage_about(raw, cal.hard_iron_uT);
}

void require_samples(const std::vector<Eigen::Vector3d>& raw, std::size_t minimum) {
  if (raw.size() < minimum) {
    throw std::invalid_argument("magnetometer fit: need at least " + std::to_string(minimum) +
                                " samples, got " + std::to_string(raw.size()));
  }
}

}  // namespace

const char* to_string(MagFitMethod method) {
  switch (method) {
    case MagFitMethod::kMerayo:
      return "merayo";
    case MagFitMethod::kMinMax:
      return "minmax";
    case MagFitMethod::kEllipsoid:
      return "ellipsoid";
  }
  return "?";
}

FieldNormStats field_norm_stats(const std::vector<Eigen::Vector3d>& raw_uT,
                                const Eigen::Vector3d& hard_iron_uT,
                                const Eigen::Matrix3d& soft_iron) {
  FieldNormStats stats;
  if (raw_uT.empty()) return stats;
  double sum = 0.0;
  double sq = 0.0;
  for (const Eigen::Vector3d& x : raw_uT) {
    const double norm = (soft_iron * (x - hard_iron_uT)).norm();
    sum += norm;
    sq += norm * norm;
  }
  const double n = static_cast<double>(raw_uT.size());
  stats.mean_uT = sum / n;
  stats.std_uT = std::sqrt(std::max(0.0, sq / n - stats.mean_uT * stats.mean_uT));
  return stats;
}

MagCalibration fit_mag_merayo(const std::vector<Eigen::Vector3d>& raw_uT,
                              const MagFitParams& params) {
  require_samples(raw_uT, 10);
  const Normalisation norm = normalisation_of(raw_uT);
  // Linear least squares with the constant fixed (d = -1): [x^2 .. 2z] u = 1.
  Eigen::Matrix<double, 9, 9> normal = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> rhs = Eigen::Matrix<double, 9, 1>::Zero();
  for (const Eigen::Vector3d& x : raw_uT) {
    const Eigen::Matrix<double, 1, 9> row = quadric_row((x - norm.mean) / norm.scale).head<9>();
    normal.selfadjointView<Eigen::Lower>().rankUpdate(row.transpose());
    rhs += row.transpose();
  }
  const Eigen::Matrix<double, 9, 1> u = normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
  Eigen::Matrix<double, 10, 1> v;
  v << u, -1.0;
  const Ellipsoid e = ellipsoid_from_quadric(v, norm);
  MagCalibration cal;
  cal.method = MagFitMethod::kMerayo;
  cal.hard_iron_uT = e.centre;
  // shape = U^T U with U upper triangular: the triangular map of Merayo's non-orthogonal basis.
  const Eigen::LLT<Eigen::Matrix3d> llt(e.shape);
  finish(cal, llt.matrixU().toDenseMatrix(), raw_uT, params);
  return cal;
}

MagCalibration fit_mag_min_max(const std::vector<Eigen::Vector3d>& raw_uT,
                               const MagFitParams& params) {
  require_samples(raw_uT, 2);
  Eigen::Vector3d lo = raw_uT.front();
  Eigen::Vector3d hi = raw_uT.front();
  for (const Eigen::Vector3d& x : raw_uT) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const Eigen::Vector3d half_range = 0.5 * (hi - lo);
  if (!(half_range.minCoeff() > 0.0)) {
    throw std::runtime_error("magnetometer min/max: an axis has no range (rotate the cube)");
  }
  MagCalibration cal;
  cal.method = MagFitMethod::kMinMax;
  cal.hard_iron_uT = 0.5 * (hi + lo);
  const double mean_half_range = half_range.mean();
  // The seed's per-axis scale: mean half-range / half-range of the axis; expressed here as the
  // unit-sphere map diag(1 / half_range) so finish() applies the same scale rule to all fits.
  Eigen::Matrix3d unit = half_range.cwiseInverse().asDiagonal();
  MagFitParams p = params;
  if (!(p.reference_field_uT > 0.0)) p.reference_field_uT = mean_half_range;
  finish(cal, unit, raw_uT, p);
  return cal;
}

MagCalibration fit_mag_ellipsoid(const std::vector<Eigen::Vector3d>& raw_uT,
                                 const MagFitParams& params) {
  require_samples(raw_uT, 10);
  const Normalisation norm = normalisation_of(raw_uT);
  Eigen::Matrix<double, 10, 10> scatter = Eigen::Matrix<double, 10, 10>::Zero();
  for (const Eigen::Vector3d& x : raw_uT) {
    const Eigen::Matrix<double, 1, 10> row = quadric_row((x - norm.mean) / norm.scale);
    scatter.selfadjointView<Eigen::Lower>().rankUpdate(row.transpose());
  }
  scatter = scatter.selfadjointView<Eigen::Lower>();
  // Li & Griffiths: maximise v1^T C1 v1 = 4J - I^2 (k = 4) subject to the algebraic residual;
  // reduce to the 6 quadratic coefficients: (S11 - S12 S22^-1 S21) v1 = lambda C1 v1.
  const Eigen::Matrix<double, 6, 6> s11 = scatter.topLeftCorner<6, 6>();
  const Eigen::Matrix<double, 6, 4> s12 = scatter.topRightCorner<6, 4>();
  const Eigen::Matrix<double, 4, 4> s22 = scatter.bottomRightCorner<4, 4>();
  const Eigen::FullPivLU<Eigen::Matrix<double, 4, 4>> s22_lu(s22);
  if (!s22_lu.isInvertible()) throw std::runtime_error("magnetometer fit: degenerate data");
  const Eigen::Matrix<double, 4, 6> s22_inv_s21 = s22_lu.solve(s12.transpose());
  const Eigen::Matrix<double, 6, 6> reduced = s11 - s12 * s22_inv_s21;
  // Constraint for the monomials [x^2 y^2 z^2 2yz 2xz 2xy]: with k = 4, the quadratic form
  // (a+b+c)... in Li & Griffiths' scaling (their cross terms are 2f, 2g, 2h like ours).
  constexpr double k = 4.0;
  Eigen::Matrix<double, 6, 6> c1 = Eigen::Matrix<double, 6, 6>::Zero();
  c1.topLeftCorner<3, 3>().setConstant(k / 2.0 - 1.0);
  c1.topLeftCorner<3, 3>().diagonal().setConstant(-1.0);
  c1.bottomRightCorner<3, 3>().diagonal().setConstant(-k);
  const Eigen::Matrix<double, 6, 6> system = c1.inverse() * reduced;
  const Eigen::EigenSolver<Eigen::Matrix<double, 6, 6>> eig(system);
  // The solution is the eigenvector that satisfies the ellipsoid constraint (v^T C1 v > 0);
  // its eigenvalue, v^T S v / v^T C1 v >= 0, is the algebraic residual (0 for exact data, where
  // rounding can make it slightly negative), so the smallest such eigenvalue wins.
  int best = -1;
  double best_value = INFINITY;
  for (int i = 0; i < 6; ++i) {
    const std::complex<double> value = eig.eigenvalues()(i);
    if (std::abs(value.imag()) > 1e-9 * (std::abs(value.real()) + 1.0)) continue;
    const Eigen::Matrix<double, 6, 1> v = eig.eigenvectors().col(i).real();
    const double constraint = v.dot(c1 * v);
    if (constraint > 0.0 && value.real() < best_value) {
      best_value = value.real();
      best = i;
    }
  }
  if (best < 0) {
    throw std::runtime_error("magnetometer fit: no ellipsoid solution (cover more orientations)");
  }
  const Eigen::Matrix<double, 6, 1> v1 = eig.eigenvectors().col(best).real();
  Eigen::Matrix<double, 10, 1> v;
  v << v1, -s22_inv_s21 * v1;
  const Ellipsoid e = ellipsoid_from_quadric(v, norm);
  MagCalibration cal;
  cal.method = MagFitMethod::kEllipsoid;
  cal.hard_iron_uT = e.centre;
  finish(cal, spd_sqrt(e.shape), raw_uT, params);
  return cal;
}

MagCalibration fit_mag(MagFitMethod method, const std::vector<Eigen::Vector3d>& raw_uT,
                       const MagFitParams& params) {
  switch (method) {
    case MagFitMethod::kMerayo:
      return fit_mag_merayo(raw_uT, params);
    case MagFitMethod::kMinMax:
      return fit_mag_min_max(raw_uT, params);
    case MagFitMethod::kEllipsoid:
      break;
  }
  return fit_mag_ellipsoid(raw_uT, params);
}

MagFitAssessment assess_mag_fit(const std::vector<Eigen::Vector3d>& raw_uT,
                                const MagCalibration& calibration) {
  MagFitAssessment assessment;
  if (raw_uT.empty()) return assessment;
  const double n = static_cast<double>(raw_uT.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : raw_uT) {
    assessment.radius_uT += (x - calibration.hard_iron_uT).norm() / n;
    mean += x / n;
  }
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& x : raw_uT) covariance += (x - mean) * (x - mean).transpose() / n;
  const double smallest =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvalues().minCoeff();
  if (assessment.radius_uT > 0.0) {
    assessment.spread_ratio = std::sqrt(std::max(0.0, smallest)) / assessment.radius_uT;
  }
  assessment.coverage = coverage_about(raw_uT, calibration.hard_iron_uT);
  return assessment;
}

void SphereCoverage::add(const Eigen::Vector3d& direction) {
  const double norm = direction.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return;
  const Eigen::Vector3d u = direction / norm;
  const int band =
      std::clamp(static_cast<int>(std::floor((u.z() + 1.0) * 0.5 * kBands)), 0, kBands - 1);
  const double azimuth = std::atan2(u.y(), u.x()) + std::numbers::pi;  // 0 .. 2 pi
  const int sector = std::clamp(
      static_cast<int>(std::floor(azimuth / (2.0 * std::numbers::pi) * kSectors)), 0, kSectors - 1);
  bool& hit = hit_[static_cast<std::size_t>(band * kSectors + sector)];
  if (!hit) {
    hit = true;
    ++hit_count_;
  }
}

double SphereCoverage::coverage() const {
  return static_cast<double>(hit_count_) / static_cast<double>(bin_count());
}

void SphereCoverage::reset() {
  hit_.fill(false);
  hit_count_ = 0;
}

double orientation_coverage(const std::vector<Eigen::Vector3d>& directions) {
  SphereCoverage coverage;
  for (const Eigen::Vector3d& d : directions) coverage.add(d);
  return coverage.coverage();
}

MagAlignment estimate_mag_alignment(const std::vector<Eigen::Vector3d>& acc_m_s2,
                                    const std::vector<Eigen::Vector3d>& mag_calibrated_uT,
                                    const MagAlignmentParams& params) {
  if (acc_m_s2.size() != mag_calibrated_uT.size()) {
    throw std::invalid_argument(
        "estimate_mag_alignment: accelerometer and magnetometer sizes differ");
  }
  std::vector<Eigen::Vector3d> up;
  std::vector<Eigen::Vector3d> field;
  for (std::size_t i = 0; i < acc_m_s2.size(); ++i) {
    const double acc_norm = acc_m_s2[i].norm();
    const double mag_norm = mag_calibrated_uT[i].norm();
    if (!std::isfinite(acc_norm) || !std::isfinite(mag_norm) || !(mag_norm > 0.0) ||
        std::abs(acc_norm - kStandardGravity) > params.acc_norm_tolerance_m_s2) {
      continue;
    }
    up.push_back(acc_m_s2[i] / acc_norm);
    field.push_back(mag_calibrated_uT[i] / mag_norm);
  }
  if (up.size() < 20) {
    throw std::invalid_argument("estimate_mag_alignment: fewer than 20 samples near rest");
  }
  const double n = static_cast<double>(up.size());
  auto spread = [&](const Eigen::Matrix3d& r, double& mean_dot) {
    double sum = 0.0;
    double sq = 0.0;
    for (std::size_t i = 0; i < up.size(); ++i) {
      const double d = up[i].dot(r * field[i]);
      sum += d;
      sq += d * d;
    }
    mean_dot = sum / n;
    return std::sqrt(std::max(0.0, sq / n - mean_dot * mean_dot));
  };

  MagAlignment result;
  result.samples = up.size();
  double mean_dot = 0.0;
  const double spread_before = spread(Eigen::Matrix3d::Identity(), mean_dot);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  double c = mean_dot;
  for (int iteration = 0; iteration < params.max_iterations; ++iteration) {
    // Residual e_i = up_i . (R f_i) - c; left perturbation R <- exp([d]x) R gives
    // d e_i / d d = (R f_i) x up_i, d e_i / d c = -1.
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    for (std::size_t i = 0; i < up.size(); ++i) {
      const Eigen::Vector3d rf = r * field[i];
      Eigen::Vector4d j;
      j << rf.cross(up[i]), -1.0;
      const double e = up[i].dot(rf) - c;
      normal += j * j.transpose();
      rhs -= j * e;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(normal);
    if (eig.eigenvalues()(0) < 1e-9 * eig.eigenvalues()(3)) {
      throw std::runtime_error(
          "estimate_mag_alignment: the orientations do not constrain all three axes");
    }
    const Eigen::Vector4d step = normal.ldlt().solve(rhs);
    const Eigen::Vector3d delta = step.head<3>();
    const double angle = delta.norm();
    if (angle > 0.0) r = Eigen::AngleAxisd(angle, delta / angle).toRotationMatrix() * r;
    c += step(3);
    if (angle < 1e-12) break;
  }
  // Re-orthonormalise (accumulated products drift by rounding only).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  r = svd.matrixU() * svd.matrixV().transpose();
  const double spread_after = spread(r, mean_dot);
  result.R_I_M = r;
  result.dip_rad = std::asin(std::clamp(-mean_dot, -1.0, 1.0));
  // Spread of the dot product -> of the angle: d(angle) = d(cos) / sin(angle).
  const double sin_angle = std::max(std::sqrt(1.0 - mean_dot * mean_dot), 1e-6);
  result.residual_rad = spread_after / sin_angle;
  result.residual_before_rad = spread_before / sin_angle;
  return result;
}

PolarDecomposition polar_decomposition(const Eigen::Matrix3d& a) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(svd.singularValues()(2) > 1e-12 * svd.singularValues()(0))) {
    throw std::runtime_error("polar_decomposition: singular matrix");
  }
  Eigen::Matrix3d u = svd.matrixU();
  Eigen::Matrix3d v = svd.matrixV();
  Eigen::Vector3d s = svd.singularValues();
  if ((u * v.transpose()).determinant() < 0.0) {
    // A reflection is not a rotation: flip the smallest singular direction (det(A) < 0).
    u.col(2) = -u.col(2);
    s(2) = -s(2);
  }
  PolarDecomposition result;
  result.rotation = u * v.transpose();
  result.spd = v * s.asDiagonal() * v.transpose();
  return result;
}

}  // namespace cubexr::imu
