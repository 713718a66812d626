// tools/calibration's ImuCalibrationRun fed with simulated samples: a rest gives the gyroscope
// bias, six faces the accelerometer, a turning cube in a distorted field the magnetometer; the
// progress rises to done (or the time runs out) and finish() reports the figures and the plot.
#include "tools/calibration/imu_calibration_run.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/sim/imu_error_model.hpp"

namespace cubexr::tools::calibration {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = std::numbers::pi / 180.0;

protocol::ImuSample sample_at(double t_s, const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc) {
  protocol::ImuSample s;
  // An arbitrary host clock origin: the run times from its first sample.
  s.host_time_ns = 5'000'000'000 + static_cast<int64_t>(std::llround(t_s * 1e9));
  for (int i = 0; i < 3; ++i) {
    s.gyr_rad_s[i] = gyr(i);
    s.acc_m_s2[i] = acc(i);
  }
  return s;
}

bool contains(const std::vector<std::string>& lines, const std::string& text) {
  for (const std::string& line : lines) {
    if (line.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(ImuCalibrationRun, GyroRestReachesItsGoalWithTheTrueBias) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 21);
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kGyro;
  params.rest_goal_s = 5.0;
  ImuCalibrationRun run(params);
  EXPECT_DOUBLE_EQ(run.time_limit_s(), 4.0 * 5.0 + 10.0);
  const double rate_hz = 500.0;
  Eigen::Vector3d bias_sum = Eigen::Vector3d::Zero();
  double fraction_before = 0.0;
  bool monotone = true;
  int i = 0;
  for (; i < static_cast<int>(30 * rate_hz); ++i) {
    const double t = i / rate_hz;
    const auto o = model.apply_imu(t, Eigen::Vector3d(0, 0, kG), Eigen::Vector3d::Zero());
    bias_sum += model.gyro_bias_rad_s();
    const Progress& p = run.add(sample_at(t, o.gyr_rad_s, o.acc_m_s2));
    // At rest throughout: the rest time only grows.
    if (p.fraction < fraction_before) monotone = false;
    fraction_before = p.fraction;
    if (p.done) break;
  }
  const Progress& p = run.progress();
  ASSERT_TRUE(p.done);
  EXPECT_FALSE(p.time_up);
  EXPECT_TRUE(monotone);
  EXPECT_DOUBLE_EQ(p.fraction, 1.0);
  EXPECT_EQ(p.advice, "at rest");
  EXPECT_GE(p.elapsed_s, params.rest_goal_s);
  EXPECT_EQ(run.sample_count(), static_cast<std::size_t>(i + 1));

  imu::ImuCalibration cal;
  const Result result = run.finish(cal);
  ASSERT_TRUE(result.ok) << result.error;
  ASSERT_TRUE(cal.has_gyro);
  const Eigen::Vector3d truth = bias_sum / static_cast<double>(i + 1);
  EXPECT_LT((cal.gyro_bias_rad_s - truth).cwiseAbs().maxCoeff(), 0.02 * kDeg);
  ASSERT_GE(result.lines.size(), 7u);  // rest, before, after, |w|, three Allan lines
  EXPECT_EQ(result.lines[0].rfind("gyro: rest ", 0), 0u) << result.lines[0];
  EXPECT_TRUE(contains(result.lines, "(none)"));
  EXPECT_TRUE(contains(result.lines, "x: ARW "));
  ASSERT_FALSE(result.plot.empty());
  EXPECT_EQ(result.plot.type(), CV_8UC3);
}

TEST(ImuCalibrationRun, GyroWithoutRestRunsOutOfTimeAndSaysWhy) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 22);
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kGyro;
  params.rest_goal_s = 2.0;  // limit 18 s
  ImuCalibrationRun run(params);
  const double rate_hz = 200.0;
  for (int i = 0; i < static_cast<int>(25 * rate_hz) && !run.progress().time_up; ++i) {
    const double t = i / rate_hz;
    // Turning all the time.
    const Eigen::Vector3d w(1.0 * std::sin(0.7 * t), 0.8, 0.5 * std::cos(1.3 * t));
    const auto o = model.apply_imu(t, Eigen::Vector3d(0.5, 0.3, kG), w);
    const Progress& p = run.add(sample_at(t, o.gyr_rad_s, o.acc_m_s2));
    EXPECT_FALSE(p.done);
    EXPECT_EQ(p.advice, "keep the cube still");
  }
  EXPECT_TRUE(run.progress().time_up);
  EXPECT_GE(run.progress().elapsed_s, 18.0);
  imu::ImuCalibration cal;
  const Result result = run.finish(cal);
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.error, "no rest period found (keep the cube still)");
  EXPECT_TRUE(result.lines.empty());
  EXPECT_FALSE(cal.has_gyro);
}

// The accelerometer sequence of the command-line test: turn to each face, hold it 4 s.
void six_faces(sim::ImuErrorModel& model, double rate_hz,
               const std::function<void(double, const sim::ImuErrorModel::ImuOutput&)>& feed) {
  const Eigen::Vector3d ups[6] = {{0, 0, 1},  {0, 0, -1}, {1, 0, 0},
                                  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}};
  int i = 0;
  for (const Eigen::Vector3d& up : ups) {
    for (int k = 0; k < 100; ++k, ++i) {  // turning
      feed(i / rate_hz, model.apply_imu(i / rate_hz, kG * up + Eigen::Vector3d(0.8, 0.5, 0),
                                        Eigen::Vector3d(1.0, 0.7, -0.4)));
    }
    for (int k = 0; k < 400; ++k, ++i) {  // at rest
      feed(i / rate_hz, model.apply_imu(i / rate_hz, kG * up, Eigen::Vector3d::Zero()));
    }
  }
}

TEST(ImuCalibrationRun, AccelSixFacesCountUpToDone) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 23);
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kAccel;
  ImuCalibrationRun run(params);
  EXPECT_DOUBLE_EQ(run.time_limit_s(), 180.0);
  int events = 0;
  double fraction_before = 0.0;
  bool monotone = true;
  six_faces(model, 100.0, [&](double t, const sim::ImuErrorModel::ImuOutput& o) {
    if (run.progress().done) return;
    const Progress& p = run.add(sample_at(t, o.gyr_rad_s, o.acc_m_s2));
    if (!p.event.empty()) {
      ++events;
      EXPECT_EQ(p.event, "position " + std::to_string(events) + " recorded");
    }
    if (p.fraction < fraction_before) monotone = false;
    fraction_before = p.fraction;
  });
  const Progress& p = run.progress();
  ASSERT_TRUE(p.done) << p.advice;
  EXPECT_TRUE(monotone);
  EXPECT_EQ(events, 6);
  EXPECT_EQ(p.advice.rfind("6/6 faces up", 0), 0u) << p.advice;

  imu::ImuCalibration cal;
  cal.has_gyro = true;  // another section: kept
  const Result result = run.finish(cal);
  ASSERT_TRUE(result.ok) << result.error;
  EXPECT_TRUE(cal.has_gyro);
  ASSERT_TRUE(cal.has_accel);
  EXPECT_LT((cal.accel_bias_m_s2 - model.acc_bias_m_s2()).cwiseAbs().maxCoeff(), 0.003 * kG);
  EXPECT_EQ(result.lines.at(0), "accel: 6 rest positions (6/6 faces)");
  EXPECT_TRUE(result.plot.empty());  // the accelerometer has no plot
}

TEST(ImuCalibrationRun, RecordedRowsGiveTheSameFitAsTheLiveSamples) {
  sim::ImuErrorModel model(sim::ImuErrorModel::Params{}, 24);
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kAccel;
  ImuCalibrationRun live(params);
  ImuCalibrationRun offline(params);
  six_faces(model, 100.0, [&](double t, const sim::ImuErrorModel::ImuOutput& o) {
    live.add(sample_at(t, o.gyr_rad_s, o.acc_m_s2));
    imu::ImuCsvRow row;
    row.t_s = t;
    row.gyr_rad_s = o.gyr_rad_s;
    row.acc_m_s2 = o.acc_m_s2;
    offline.add_recorded(row);
  });
  imu::ImuCalibration a, b;
  const Result ra = live.finish(a);
  const Result rb = offline.finish(b);
  ASSERT_TRUE(ra.ok && rb.ok);
  EXPECT_EQ(ra.lines, rb.lines);
  EXPECT_LT((a.accel_bias_m_s2 - b.accel_bias_m_s2).norm(), 1e-6);
}

TEST(ImuCalibrationRun, MagCoverageRisesToDoneInADistortedField) {
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kMag;
  params.time_limit_s = 200.0;
  ImuCalibrationRun run(params);
  const Eigen::Vector3d field_W(20.0, 0.0, -40.0);  // uT
  const Eigen::Vector3d hard_iron(15.0, -8.0, 22.0);
  Eigen::Matrix3d soft;
  soft << 1.06, 0.02, 0.0, 0.02, 0.95, 0.01, 0.0, 0.01, 1.0;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.15);
  const double rate_hz = 100.0;
  double first_fraction = -1.0;
  int i = 0;
  for (; i < static_cast<int>(params.time_limit_s * rate_hz); ++i) {
    const double t = i / rate_hz;
    // Three incommensurate turns: the field sweeps the whole sphere of body directions.
    const Eigen::Matrix3d R_W_B = (Eigen::AngleAxisd(0.9 * t, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(0.37 * t, Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(0.23 * t, Eigen::Vector3d::UnitY()))
                                      .toRotationMatrix();
    const Eigen::Vector3d mag = soft * (R_W_B.transpose() * field_W) + hard_iron +
                                Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    protocol::ImuSample s =
        sample_at(t, Eigen::Vector3d(0, 0.37, 0.9), R_W_B.transpose() * Eigen::Vector3d(0, 0, kG));
    for (int k = 0; k < 3; ++k) s.mag_uT[k] = mag(k);
    s.mag_valid = true;
    const Progress& p = run.add(s);
    if (first_fraction < 0.0) first_fraction = p.fraction;
    if (p.done) break;
  }
  const Progress& p = run.progress();
  ASSERT_TRUE(p.done) << p.advice;
  EXPECT_FALSE(p.time_up);
  EXPECT_LT(first_fraction, 0.1);
  EXPECT_DOUBLE_EQ(p.fraction, 1.0);
  EXPECT_GE(p.elapsed_s, params.mag_min_s);
  EXPECT_NE(p.advice.find("(turn the cube every way)"), std::string::npos) << p.advice;

  imu::ImuCalibration cal;
  const Result result = run.finish(cal);
  ASSERT_TRUE(result.ok) << result.error;
  ASSERT_TRUE(cal.has_mag);
  EXPECT_LT((cal.mag_hard_iron_uT - hard_iron).norm(), 1.0);
  EXPECT_LT(cal.mag_residual_uT, 0.5);
  EXPECT_EQ(result.lines.at(0).rfind("mag (ellipsoid): ", 0), 0u) << result.lines.at(0);
  // No accelerometer calibration yet: the alignment is left out, and said so.
  EXPECT_TRUE(contains(result.lines, "calibrate the accelerometer first"));
  ASSERT_FALSE(result.plot.empty());
  EXPECT_EQ(result.plot.type(), CV_8UC3);
  EXPECT_GT(result.plot.cols, result.plot.rows);  // three panels side by side
}

TEST(ImuCalibrationRun, MagWithTooFewReadingsFails) {
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kMag;
  ImuCalibrationRun run(params);
  imu::ImuCalibration cal;
  EXPECT_EQ(run.finish(cal).error, "no samples received");
  for (int i = 0; i < 20; ++i) {
    protocol::ImuSample s = sample_at(0.01 * i, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, kG));
    s.mag_uT[0] = 20.0;
    s.mag_valid = (i % 2) == 0;
    run.add(s);
  }
  const Result result = run.finish(cal);
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.error, "too few magnetometer samples (10)");
  EXPECT_FALSE(cal.has_mag);
}

// Readings of a field seen from a cube turned by R_W_B(t), with sensor noise.
std::vector<protocol::ImuSample> mag_samples(const std::function<Eigen::Matrix3d(double)>& R_W_B,
                                             double seconds, double noise_uT) {
  const Eigen::Vector3d field_W(0.0, 16.0, -41.7);  // 44.7 uT, as in BROAD trial 02
  const Eigen::Vector3d hard_iron(15.0, -8.0, 22.0);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, noise_uT);
  std::vector<protocol::ImuSample> samples;
  for (int i = 0; i < static_cast<int>(seconds * 100.0); ++i) {
    const double t = i / 100.0;
    const Eigen::Matrix3d R = R_W_B(t);
    const Eigen::Vector3d mag =
        R.transpose() * field_W + hard_iron + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    protocol::ImuSample s =
        sample_at(t, Eigen::Vector3d::Zero(), R.transpose() * Eigen::Vector3d(0, 0, kG));
    for (int k = 0; k < 3; ++k) s.mag_uT[k] = mag(k);
    s.mag_valid = true;
    samples.push_back(s);
  }
  return samples;
}

// Issue 19, bug 5: a still cube's noise fitted as a 1 uT "field" passed with coverage 100 %.
TEST(ImuCalibrationRun, MagRefusesANearlyStillCube) {
  for (const double known_field_uT : {0.0, 44.7}) {  // --field-uT must not hide it either
    ImuCalibrationRun::Params params;
    params.sensor = ImuSensor::kMag;
    params.field_uT = known_field_uT;
    ImuCalibrationRun run(params);
    // 1.6 degrees of wobble in 30 s.
    const auto wobble = [](double t) {
      return Eigen::AngleAxisd(0.028 * std::sin(0.2 * t), Eigen::Vector3d::UnitX())
          .toRotationMatrix();
    };
    bool done = false;
    for (const protocol::ImuSample& s : mag_samples(wobble, 30.0, 0.3))
      done = done || run.add(s).done;
    EXPECT_FALSE(done) << "the progress counted the noise as coverage";
    EXPECT_EQ(run.progress().fraction, 0.0);
    imu::ImuCalibration cal;
    const Result result = run.finish(cal);
    EXPECT_FALSE(result.ok);
    EXPECT_FALSE(cal.has_mag);
    EXPECT_NE(result.error.find("outside the Earth's 15-80 uT"), std::string::npos) << result.error;
    EXPECT_NE(result.error.find("every direction"), std::string::npos) << result.error;
  }
}

// Turned about the vertical only (on a table): the readings trace a circle, not the sphere.
TEST(ImuCalibrationRun, MagRefusesTurnsAboutOneAxis) {
  ImuCalibrationRun::Params params;
  params.sensor = ImuSensor::kMag;
  ImuCalibrationRun run(params);
  const auto spin = [](double t) {
    return Eigen::AngleAxisd(0.8 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  };
  for (const protocol::ImuSample& s : mag_samples(spin, 30.0, 0.3)) run.add(s);
  imu::ImuCalibration cal;
  const Result result = run.finish(cal);
  EXPECT_FALSE(result.ok);
  EXPECT_FALSE(cal.has_mag);
  EXPECT_NE(result.error.find("too few axes"), std::string::npos) << result.error;
}

TEST(ImuCalibrationRun, SensorNames) {
  for (const ImuSensor s : {ImuSensor::kGyro, ImuSensor::kMag, ImuSensor::kAccel}) {
    EXPECT_EQ(parse_imu_sensor(to_string(s)), s);
  }
  EXPECT_FALSE(parse_imu_sensor("compass").has_value());
}

}  // namespace
}  // namespace cubexr::tools::calibration
