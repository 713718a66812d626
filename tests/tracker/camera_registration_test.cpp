// The camera registration T_S_C from matched points: exact and noisy synthetic pairs from a
// known transform, the degenerate sets it refuses, gross outliers, and pairs from snapshots.
#include "core/tracker/camera_registration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace cubexr::tracker {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Isometry3d truth_T_S_C() {
  // A camera on a shelf, 2 m from the stage origin, looking down and across: a rotation about
  // no particular axis, so no component of the fit is trivially right.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(2.3, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.2, 1.6, -2.1);
  return T;
}

// `n` places the cube was held in view of the camera (C: z forward): first the 8 corners of a
// 0.8 x 0.6 x 0.8 m box 0.7..1.5 m away (how a user spreads the holds over the play area), then
// random places in and around it; each matched with T p_C. `noise_m` is the RMS length of the
// independent noise added to either point.
std::vector<RegistrationPair> synthetic_pairs(const Eigen::Isometry3d& T_S_C, size_t n,
                                              double noise_m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-0.5, 0.5), y(-0.35, 0.35), z(0.6, 1.8);
  std::normal_distribution<double> noise(0.0, noise_m / std::sqrt(3.0));
  const auto jitter = [&] {
    return noise_m > 0.0 ? Eigen::Vector3d(noise(rng), noise(rng), noise(rng))
                         : Eigen::Vector3d::Zero();
  };
  std::vector<RegistrationPair> pairs(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p_C =
        i < 8 ? Eigen::Vector3d((i & 1) ? 0.4 : -0.4, (i & 2) ? 0.3 : -0.3, (i & 4) ? 0.7 : 1.5)
              : Eigen::Vector3d(x(rng), y(rng), z(rng));
    pairs[i].p_S = T_S_C * p_C + jitter();
    pairs[i].p_C = p_C + jitter();
  }
  return pairs;
}

double angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

double distance_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

// The reason in an invalid_argument thrown by register_camera.
std::string reason(const std::vector<RegistrationPair>& pairs,
                   const CameraRegistrationParams& params = {}) {
  try {
    register_camera(pairs, params);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(CameraRegistration, ExactPairsGiveTheTransform) {
  const Eigen::Isometry3d T = truth_T_S_C();
  const std::vector<RegistrationPair> pairs = synthetic_pairs(T, 5, 0.0, 1);
  const CameraRegistration r = register_camera(pairs);
  EXPECT_LT((r.T_S_C.matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(r.rms_m, 1e-9);
  EXPECT_LT(r.max_m, 1e-9);
  EXPECT_EQ(r.pairs_used, 5u);
  EXPECT_TRUE(r.rejected.empty());
  ASSERT_EQ(r.residuals_m.size(), 5u);
  // A rotation, not a reflection.
  EXPECT_NEAR(r.T_S_C.linear().determinant(), 1.0, 1e-12);
}

TEST(CameraRegistration, ThreePairsAreEnough) {
  const Eigen::Isometry3d T = truth_T_S_C();
  const CameraRegistration r = register_camera(synthetic_pairs(T, 3, 0.0, 2));
  EXPECT_LT((r.T_S_C.matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

// The camera's origin (T_S_C's translation) lies about a metre behind the holds, so the rotation
// error is levered onto it: with 12 holds, 1 mm on each point, its error is 0.7 mm typically and
// 1.8 mm at the 99th percentile (2000 seeds), the rotation's 0.04° and 0.1°.
TEST(CameraRegistration, MillimetreNoiseRecoversWithinTwoMillimetresAndAFifthOfADegree) {
  const Eigen::Isometry3d T = truth_T_S_C();
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    const std::vector<RegistrationPair> pairs = synthetic_pairs(T, 12, 0.001, seed);
    const CameraRegistration r = register_camera(pairs);
    EXPECT_LT(distance_between(r.T_S_C, T), 0.002) << "seed " << seed;
    EXPECT_LT(angle_between(r.T_S_C, T), 0.2 * kDeg) << "seed " << seed;
    EXPECT_TRUE(r.rejected.empty()) << "seed " << seed;
    // Two independent 1 mm errors per pair, less what the 6 parameters absorb.
    EXPECT_GT(r.rms_m, 0.0005) << "seed " << seed;
    EXPECT_LT(r.rms_m, 0.0025) << "seed " << seed;
    EXPECT_GE(r.max_m, r.rms_m);
  }
}

TEST(CameraRegistration, ResidualsAreThoseOfTheFit) {
  const std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 6, 0.002, 3);
  const CameraRegistration r = register_camera(pairs);
  double sum_sq = 0.0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double e = (pairs[i].p_S - r.T_S_C * pairs[i].p_C).norm();
    EXPECT_NEAR(r.residuals_m[i], e, 1e-12);
    sum_sq += e * e;
  }
  EXPECT_NEAR(r.rms_m, std::sqrt(sum_sq / 6.0), 1e-12);
}

TEST(CameraRegistration, TooFewPairsAreRefused) {
  const std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 2, 0.0, 4);
  EXPECT_NE(reason(pairs).find("too few pairs: 2 (need at least 3)"), std::string::npos)
      << reason(pairs);
  EXPECT_NE(reason({}).find("too few pairs: 0"), std::string::npos);
  CameraRegistrationParams params;
  params.min_pairs = 6;
  EXPECT_NE(reason(synthetic_pairs(truth_T_S_C(), 5, 0.0, 4), params).find("need at least 6"),
            std::string::npos);
}

TEST(CameraRegistration, CollinearPointsAreRefused) {
  const Eigen::Isometry3d T = truth_T_S_C();
  std::vector<RegistrationPair> pairs;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d p_C = Eigen::Vector3d(-0.3, 0.1, 0.8) + 0.12 * i * Eigen::Vector3d(1, 0.2, 0.5);
    pairs.push_back({p_C, T * p_C});
  }
  const std::string why = reason(pairs);
  EXPECT_NE(why.find("degenerate geometry"), std::string::npos) << why;
  EXPECT_NE(why.find("collinear"), std::string::npos) << why;
  EXPECT_NE(why.find("0.0 mm"), std::string::npos) << why;  // the spread it measured
}

TEST(CameraRegistration, PointsTooCloseTogetherAreRefused) {
  const Eigen::Isometry3d T = truth_T_S_C();
  std::vector<RegistrationPair> pairs = synthetic_pairs(T, 6, 0.0, 5);
  for (RegistrationPair& p : pairs) {  // shrink the set to a 4 cm ball around its first point
    p.p_C = pairs[0].p_C + 0.04 * (p.p_C - pairs[0].p_C);
    p.p_S = T * p.p_C;
  }
  const std::string why = reason(pairs);
  EXPECT_NE(why.find("too close"), std::string::npos) << why;
  EXPECT_NE(why.find("need at least 50.0 mm"), std::string::npos) << why;
}

TEST(CameraRegistration, NonFiniteCoordinatesAreRefusedByIndex) {
  std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 5, 0.0, 6);
  pairs[3].p_S.y() = std::nan("");
  EXPECT_NE(reason(pairs).find("pair 3"), std::string::npos) << reason(pairs);
}

TEST(CameraRegistration, AGrossOutlierIsRejectedAndReported) {
  const Eigen::Isometry3d T = truth_T_S_C();
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    std::vector<RegistrationPair> pairs = synthetic_pairs(T, 12, 0.001, seed);
    const size_t bad = seed % 12;
    pairs[bad].p_S += 0.20 * Eigen::Vector3d(0.6, 0.0, 0.8);  // 20 cm off
    const CameraRegistration r = register_camera(pairs);
    ASSERT_EQ(r.rejected.size(), 1u) << "seed " << seed;
    EXPECT_EQ(r.rejected[0], bad) << "seed " << seed;
    EXPECT_EQ(r.pairs_used, 11u);
    EXPECT_GT(r.residuals_m[bad], 0.18);  // reported against the final fit
    EXPECT_LT(r.max_m, 0.005);            // over the pairs used only
    EXPECT_LT(distance_between(r.T_S_C, T), 0.002) << "seed " << seed;
    EXPECT_LT(angle_between(r.T_S_C, T), 0.2 * kDeg) << "seed " << seed;
  }
}

TEST(CameraRegistration, WithoutRejectionTheOutlierStays) {
  std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 8, 0.001, 7);
  pairs[2].p_S.x() += 0.2;
  CameraRegistrationParams params;
  params.outlier_threshold_m = 0.0;
  const CameraRegistration r = register_camera(pairs, params);
  EXPECT_TRUE(r.rejected.empty());
  EXPECT_EQ(r.pairs_used, 8u);
  EXPECT_GT(r.rms_m, 0.03);
}

TEST(CameraRegistration, RejectsAtMostAQuarterOfThePairs) {
  // Wrong data as a whole (half the pairs off): the fit keeps most of them and shows the error
  // in its residuals rather than fitting a hand-picked few.
  std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 8, 0.001, 8);
  for (size_t i = 0; i < 8; i += 2) pairs[i].p_S.z() += 0.1 + 0.05 * static_cast<double>(i);
  const CameraRegistration r = register_camera(pairs);
  EXPECT_LE(r.rejected.size(), 2u);
  EXPECT_GE(r.pairs_used, 6u);
  EXPECT_GT(r.rms_m, 0.01);
}

TEST(CameraRegistration, NeverRejectsBelowThreePairs) {
  std::vector<RegistrationPair> pairs = synthetic_pairs(truth_T_S_C(), 4, 0.0, 9);
  pairs[1].p_S.x() += 0.2;
  CameraRegistrationParams params;
  params.max_rejected_fraction = 1.0;
  const CameraRegistration r = register_camera(pairs, params);
  EXPECT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.pairs_used, 3u);
}

TEST(CameraRegistration, MirroredPointsStillGiveARotation) {
  // p_S = −p_C is a reflection; the fit must stay in SO(3) (Umeyama's sign correction).
  std::vector<RegistrationPair> pairs = synthetic_pairs(Eigen::Isometry3d::Identity(), 6, 0.0, 10);
  for (RegistrationPair& p : pairs) p.p_S = Eigen::Vector3d(-p.p_C.x(), p.p_C.y(), p.p_C.z());
  CameraRegistrationParams params;
  params.outlier_threshold_m = 0.0;
  const CameraRegistration r = register_camera(pairs, params);
  EXPECT_NEAR(r.T_S_C.linear().determinant(), 1.0, 1e-9);
  EXPECT_GT(r.rms_m, 0.01);
}

TEST(CameraRegistration, SpreadIsTheDistanceFromTheBestFitLine) {
  // An equilateral triangle of side a: the in-plane variance is a²/6 along every axis.
  const double a = 0.3;
  const std::vector<Eigen::Vector3d> triangle = {
      {0, 0, 1}, {a, 0, 1}, {a / 2, a * std::sqrt(3.0) / 2, 1}};
  EXPECT_NEAR(point_spread_m(triangle), a / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(point_spread_m({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}), 0.0, 1e-6);  // √ of round-off
  EXPECT_EQ(point_spread_m({{1, 2, 3}}), 0.0);
}

TEST(CameraRegistration, PairFromASnapshotAndAGripPose) {
  PoseSnapshot cube;
  cube.world_aligned = true;
  cube.position_valid = cube.position_tracked = true;
  Eigen::Isometry3d T_C_W = Eigen::Isometry3d::Identity();
  T_C_W.linear() = Eigen::AngleAxisd(-1.7, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T_C_W.translation() = Eigen::Vector3d(0.0, 0.4, 1.1);
  cube.set_T_C_W(T_C_W);
  cube.set_p_W_B({0.1, -0.2, 0.3});
  cube.set_q_W_B(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ())));
  Eigen::Isometry3d T_S_G = Eigen::Isometry3d::Identity();
  T_S_G.linear() = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  T_S_G.translation() = Eigen::Vector3d(0.3, 1.2, -0.5);
  const Eigen::Vector3d offset_G(0.0, -0.02, 0.07);

  const RegistrationPair pair = pair_from(cube, T_S_G, offset_G);
  EXPECT_LT((pair.p_C - T_C_W * Eigen::Vector3d(0.1, -0.2, 0.3)).norm(), 1e-12);
  EXPECT_LT((pair.p_S - (T_S_G.translation() + T_S_G.linear() * offset_G)).norm(), 1e-12);

  cube.position_tracked = false;  // dead-reckoned: not a measurement of where the cube is
  EXPECT_THROW(pair_from(cube, T_S_G, offset_G), std::invalid_argument);
  cube.position_tracked = true;
  cube.world_aligned = false;
  EXPECT_THROW(pair_from(cube, T_S_G, offset_G), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::tracker
