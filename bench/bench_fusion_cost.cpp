// Cost of the fusion modes per IMU sample (Google Benchmark), next to their baselines in one run:
//   - EskfFusion::add_imu on a 1 kHz stream with 30 Hz camera poses 40 ms late (the delayed
//     updates and their re-propagation amortised over the samples), and through an occlusion
//     (propagation only); target ≤ 2 µs per sample;
//   - the seed's mode on the same stream (a Mahony filter + strapdown: the cheap reference);
//   - the ESKF's covariance step: the sparse blockwise Φ P Φᵀ against the dense product.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "core/fusion/eskf.hpp"
#include "core/fusion/eskf_fusion.hpp"
#include "core/fusion/seed_fusion.hpp"
#include "core/sim/imu_error_model.hpp"
#include "core/sim/imu_simulator.hpp"
#include "core/sim/motion.hpp"

namespace {

using namespace cubexr;

struct Stream {
  std::vector<fusion::ImuSample> imu;
  std::vector<fusion::CameraPose> camera;  // in arrival order
};

// 30 s of the "fast" hand motion: IMU at 1 kHz with datasheet errors, camera at 30 Hz with
// 0.5° / 2 mm noise arriving 40 ms after exposure. No camera during [occlusion_from_s, end).
Stream make_stream(double occlusion_from_s) {
  const auto motion = sim::make_motion("fast", 1);
  sim::ImuSimulator::Params p;
  p.errors.imu_rate_hz = 1000.0;
  sim::ImuSimulator imu_sim(*motion, p, 1);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  Stream s;
  const double duration_s = 30.0;
  for (int k = 0; k < static_cast<int>(duration_s * 1000); ++k) {
    const double t = k * 1e-3;
    const auto r = imu_sim.imu_at(t);
    fusion::ImuSample sample;
    sample.t_ns = fusion::seconds_to_ns(t);
    sample.gyr_rad_s = Eigen::Vector3d(r.gyr_rad_s[0], r.gyr_rad_s[1], r.gyr_rad_s[2]);
    sample.acc_m_s2 = Eigen::Vector3d(r.acc_m_s2[0], r.acc_m_s2[1], r.acc_m_s2[2]);
    s.imu.push_back(sample);
  }
  for (double t = 0.0; t < std::min(duration_s - 0.05, occlusion_from_s); t += 1.0 / 30.0) {
    const sim::MotionState truth = motion->at(t);
    fusion::CameraPose c;
    c.t_exposure_ns = fusion::seconds_to_ns(t);
    c.t_arrival_ns = fusion::seconds_to_ns(t + 0.040);
    c.q_W_M = (fusion::quaternion_exp(Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.0087) *
               truth.q_W_B).normalized();
    c.p_W_M = truth.p_W_B + 0.002 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.camera.push_back(c);
  }
  return s;
}

template <typename Fusion>
void run_stream(benchmark::State& state, const Stream& s) {
  Fusion fusion{fusion::FusionSetup{}};
  size_t k = 0, c = 0;
  for (auto _ : state) {
    if (k == s.imu.size()) {  // wrap: start the recording again
      fusion.reset();
      k = c = 0;
    }
    const fusion::ImuSample& sample = s.imu[k++];
    fusion.add_imu(sample);
    while (c < s.camera.size() && s.camera[c].t_arrival_ns <= sample.t_ns) {
      fusion.add_camera(s.camera[c++]);
    }
    benchmark::DoNotOptimize(fusion.pose());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

const Stream& tracked_stream() {
  static const Stream s = make_stream(1e9);
  return s;
}
// Camera for the first 2 s (initialisation), then none: every sample passes the horizon.
const Stream& occluded_stream() {
  static const Stream s = make_stream(2.0);
  return s;
}

void BM_EskfTracked(benchmark::State& state) {
  run_stream<fusion::EskfFusion>(state, tracked_stream());
}
void BM_EskfOccluded(benchmark::State& state) {
  run_stream<fusion::EskfFusion>(state, occluded_stream());
}
void BM_SeedTracked(benchmark::State& state) {
  run_stream<fusion::SeedFusion>(state, tracked_stream());
}

fusion::EskfCovariance random_covariance() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, fusion::kEskfDim, fusion::kEskfDim> L;
  for (int r = 0; r < fusion::kEskfDim; ++r) {
    for (int c = 0; c < fusion::kEskfDim; ++c) L(r, c) = n(rng);
  }
  return L * L.transpose() * 1e-4;
}

void BM_CovarianceSparse(benchmark::State& state) {
  fusion::EskfCovariance P = random_covariance();
  const fusion::EskfCovariance P0 = P;
  fusion::EskfState x;
  fusion::ImuInterval in;
  in.gyr_rad_s = {0.5, -1.0, 2.0};
  in.acc_m_s2 = {1.0, 2.0, 9.0};
  int k = 0;
  for (auto _ : state) {
    fusion::propagate_covariance(P, x, in, 1e-3, fusion::EskfNoise{}, true, true);
    if (++k == 1000) {  // keep the values in range
      P = P0;
      k = 0;
    }
    benchmark::DoNotOptimize(P.data());
  }
}

// Baseline: the textbook dense Φ P Φᵀ + Q (Φ built once; the sparse version builds its blocks
// every step, so this flatters the baseline).
void BM_CovarianceDense(benchmark::State& state) {
  fusion::EskfCovariance P = random_covariance();
  const fusion::EskfCovariance P0 = P;
  fusion::EskfCovariance Phi = fusion::EskfCovariance::Identity();
  Phi.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() * 1e-3;
  Phi.block<3, 3>(3, 6) = Eigen::Matrix3d::Random() * 1e-3;
  Phi.block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() - Eigen::Matrix3d::Random() * 1e-3;
  const fusion::EskfCovariance Q = fusion::EskfCovariance::Identity() * 1e-9;
  int k = 0;
  for (auto _ : state) {
    P = Phi * P * Phi.transpose() + Q;
    if (++k == 1000) {
      P = P0;
      k = 0;
    }
    benchmark::DoNotOptimize(P.data());
  }
}

BENCHMARK(BM_EskfTracked);
BENCHMARK(BM_EskfOccluded);
BENCHMARK(BM_SeedTracked);
BENCHMARK(BM_CovarianceSparse);
BENCHMARK(BM_CovarianceDense);

}  // namespace

BENCHMARK_MAIN();
