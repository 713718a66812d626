#include "core/force/fsr_calibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace cubexr::force {

namespace {
bool positive_finite(double x) {
  return x > 0.0 && std::isfinite(x);
}

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}
}  // namespace

FsrCalibration::FsrCalibration(const Params& params) : params_(params) {
  if (!(positive_finite(params.k_ohm) && positive_finite(params.exponent) &&
        positive_finite(params.zero_ohm) && positive_finite(params.max_force_n))) {
    throw std::invalid_argument(
        "FsrCalibration: k_ohm, exponent, zero_ohm and max_force_n must be positive and finite");
  }
}

double FsrCalibration::force_n(double resistance_ohm) const {
  if (!(resistance_ohm >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (resistance_ohm >= params_.zero_ohm) return 0.0;  // also +inf
  if (resistance_ohm == 0.0) return params_.max_force_n;
  return std::min(std::pow(params_.k_ohm / resistance_ohm, 1.0 / params_.exponent),
                  params_.max_force_n);
}

double FsrCalibration::resistance_ohm(double force_n) const {
  if (!(force_n > 0.0)) return std::numeric_limits<double>::infinity();
  return params_.k_ohm * std::pow(force_n, -params_.exponent);
}

FsrFit fit_fsr_calibration(std::span<const FsrCalibrationPoint> points,
                           const FsrFitParams& params) {
  if (!(params.actuation_force_n > 0.0 && params.zero_margin >= 1.0 &&
        positive_finite(params.max_force_n))) {
    throw std::invalid_argument(
        "fit_fsr_calibration: expected actuation_force_n > 0, zero_margin >= 1, max_force_n > 0");
  }
  std::vector<double> loads;
  double lowest_unloaded_ohm = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const FsrCalibrationPoint& p = points[i];
    const std::string name = "point " + std::to_string(i) + " (" + number(p.force_n) + " N)";
    if (!(p.force_n >= 0.0 && std::isfinite(p.force_n))) {
      throw FsrFitError(name + ": expected a finite force >= 0 N");
    }
    if (std::isnan(p.resistance_ohm) || p.resistance_ohm < 0.0) {
      throw FsrFitError(name + ": expected a resistance >= 0 Ohm");
    }
    if (p.force_n == 0.0) {
      lowest_unloaded_ohm = std::min(lowest_unloaded_ohm, p.resistance_ohm);
      continue;
    }
    if (!positive_finite(p.resistance_ohm)) {
      throw FsrFitError(name + ": the loaded sensor reads " +
                        (p.resistance_ohm == 0.0 ? "shorted (0 Ohm)" : "open") +
                        ": expected a finite positive resistance (is the load on this channel?)");
    }
    loads.push_back(p.force_n);
  }
  std::sort(loads.begin(), loads.end());
  const auto distinct =
      static_cast<std::size_t>(std::unique(loads.begin(), loads.end()) - loads.begin());
  if (distinct < 2) {
    throw FsrFitError("FSR fit: " + std::to_string(distinct) +
                      " distinct non-zero load(s): expected at least 2 (e.g. 2 N and 10 N)");
  }

  // Rows [1, -ln F] x = ln R with x = (ln k, n).
  const auto rows = static_cast<Eigen::Index>(loads.size());
  Eigen::MatrixXd a(rows, 2);
  Eigen::VectorXd b(rows);
  Eigen::Index row = 0;
  for (const FsrCalibrationPoint& p : points) {
    if (p.force_n == 0.0) continue;
    a(row, 0) = 1.0;
    a(row, 1) = -std::log(p.force_n);
    b(row) = std::log(p.resistance_ohm);
    ++row;
  }
  const Eigen::Vector2d x = a.colPivHouseholderQr().solve(b);
  if (!(x(1) > 0.0) || !x.allFinite()) {
    throw FsrFitError("FSR fit: the resistance does not fall with the load (exponent " +
                      number(x(1)) + "): expected a positive exponent");
  }
  FsrFit fit;
  fit.params.k_ohm = std::exp(x(0));
  fit.params.exponent = x(1);
  fit.params.max_force_n = params.max_force_n;
  const double r_actuation = fit.params.k_ohm * std::pow(params.actuation_force_n, -x(1));
  if (!(lowest_unloaded_ohm > r_actuation)) {
    throw FsrFitError("FSR fit: the unloaded (0 N) sensor reads " + number(lowest_unloaded_ohm) +
                      " Ohm, expected more than the fit's " + number(r_actuation) + " Ohm at " +
                      number(params.actuation_force_n) + " N (is it preloaded?)");
  }
  double zero_ohm = params.zero_margin * r_actuation;
  if (lowest_unloaded_ohm < zero_ohm) zero_ohm = std::sqrt(r_actuation * lowest_unloaded_ohm);
  fit.params.zero_ohm = zero_ohm;
  fit.residual = std::sqrt((a * x - b).squaredNorm() / static_cast<double>(rows));
  fit.points = loads.size();
  fit.forces = distinct;
  return fit;
}

}  // namespace cubexr::force
