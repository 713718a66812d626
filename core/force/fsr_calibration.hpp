// Per-sensor FSR calibration: the power law R = k F^-n of an FSR 400-series sensor above its
// actuation force, inverted for the force,
//
//   F = (k / R)^(1/n),
//
// with a zero-force threshold (a resistance above which the sensor is released, F = 0), and the
// fit of k and n to known weights: ln R = ln k - n ln F is linear in (ln k, n), so a least-squares
// line in log-log gives both. Fitting in log-log weighs every point by its relative error, which
// is how the FSR varies (the data sheet quotes its repeatability and part-to-part spread in %).
//
// Defaults: the FSR-406 force-resistance curve (Interlink FSR 400 Series data sheet, as tabulated
// in Adafruit's FSR guide: 0.2 N -> 30 kOhm, 1 N -> 6 kOhm, 10 N -> 1 kOhm) fitted this way:
// k = 6.89 kOhm, n = 0.863. Parts differ by about +-6 % (data sheet, one batch), which shifts every
// force by ~ 7 %: hence the per-channel fit.
#pragma once

#include <cstddef>
#include <span>
#include <stdexcept>

namespace cubexr::force {

struct FsrCalibrationParams {
  double k_ohm = 6892.0;     // R at 1 N
  double exponent = 0.8631;  // n
  // Above this resistance the force is 0. 83 kOhm = 3x R at the 0.2 N actuation force
  // (27.6 kOhm with the defaults): the power law below actuation is not the sensor's (it jumps
  // to > 10 MOhm when released), so a reading this high is a sensor letting go.
  double zero_ohm = 83e3;
  // A shorted divider (R = 0) reads this, not +inf. 100 N is the FSR 400 series' top of range.
  double max_force_n = 100.0;
};

class FsrCalibration {
 public:
  using Params = FsrCalibrationParams;

  // Throws std::invalid_argument unless k_ohm, exponent, zero_ohm and max_force_n are positive
  // and finite.
  explicit FsrCalibration(const Params& params = Params{});

  // The force for a resistance: 0 at or above zero_ohm (and for +inf, open), the power law below,
  // clamped to max_force_n (so R = 0 gives max_force_n). NaN for a NaN or negative resistance.
  double force_n(double resistance_ohm) const;
  // The power law forward, R = k F^-n (F <= 0: +inf).
  double resistance_ohm(double force_n) const;

  const Params& params() const { return params_; }

 private:
  Params params_;
};

// A bad calibration data set (too few forces, a loaded sensor reading open, ...).
class FsrFitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FsrCalibrationPoint {
  double force_n = 0;         // the known load; 0 = unloaded
  double resistance_ohm = 0;  // measured (+inf: read open)
};

struct FsrFitParams {
  double actuation_force_n = 0.2;  // FSR 400 series data sheet
  // zero_ohm = zero_margin * R_fit(actuation_force_n), see FsrCalibration::Params::zero_ohm;
  // lowered to the geometric mean of that and the lowest unloaded (0 N) reading when the
  // unloaded sensor reads below it, so a sensor that never fully opens still reads 0 N unloaded.
  double zero_margin = 3.0;
  double max_force_n = 100.0;
};

struct FsrFit {
  FsrCalibration::Params params;
  // RMS of the ln R residuals of the loaded points: ~ the relative resistance error (0.05 = 5 %);
  // the relative force error is about residual / n.
  double residual = 0;
  std::size_t points = 0;  // loaded points used
  std::size_t forces = 0;  // distinct loads among them
};

// Least squares of ln R = ln k - n ln F over the points with force_n > 0; 0 N points only set the
// zero threshold. Throws FsrFitError (naming the point) for a non-finite or negative force, a
// loaded point whose resistance is not finite and positive, fewer than 2 distinct loads, or a
// fit whose exponent is not positive (resistance not falling with force).
FsrFit fit_fsr_calibration(std::span<const FsrCalibrationPoint> points,
                           const FsrFitParams& params = FsrFitParams{});

}  // namespace cubexr::force
