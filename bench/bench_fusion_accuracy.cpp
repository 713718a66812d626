// Accuracy of the fusion modes (core/fusion), as markdown tables on stdout (docs/accuracy.md):
//   - BROAD trials (../shared/data/broad): real IMU data meeting a simulated camera made from the
//     optical reference with `cubexr camsim`'s defaults (30 Hz, 40 ms late, 0.7°, 2/8 mm, 5 %
//     drops, 1.2 s occlusions about every 10 s), several seeds per trial, lever arm unknown;
//   - simulated sessions (core/sim hand motions, an MPU-9250 with the residual errors of a
//     calibrated cube, 1 kHz) with 1 s and 3 s occlusions.
// For each: orientation and position RMSE over the scored rows, the median position error 0.5 s
// and 1 s after the last camera frame of every gap, and the jitter at rest; for the ESKF, the
// seed's method and the baseline of holding the last camera pose, side by side.
//
//   bench_fusion_accuracy [BROAD_DIR] [--seeds N] [--sim-seconds S]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/fusion/camera_stream_sim.hpp"
#include "core/fusion/eskf_fusion.hpp"
#include "core/fusion/fusion_metrics.hpp"
#include "core/fusion/offline_fusion.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/imu_csv.hpp"
#include "core/imu/sensor_delay.hpp"
#include "core/sim/imu_error_model.hpp"
#include "core/sim/imu_simulator.hpp"
#include "core/sim/motion.hpp"

#ifndef CUBEXR_BROAD_DIR
#define CUBEXR_BROAD_DIR "../shared/data/broad"
#endif

namespace {

using namespace cubexr;
using fusion::CameraCsvRow;
using fusion::FusionErrors;

// The baseline: the newest camera pose that has arrived, held.
class HoldLastPose final : public fusion::PoseFusion {
 public:
  std::string_view name() const override { return "hold"; }
  bool add_imu(const fusion::ImuSample& s) override {
    t_ns_ = s.t_ns;
    return true;
  }
  bool add_camera(const fusion::CameraPose& c) override {
    if (!c.p_W_M.allFinite() || !c.q_W_M.coeffs().allFinite()) return false;
    last_ = c;
    has_ = true;
    return true;
  }
  fusion::FusedPose pose() const override {
    fusion::FusedPose p;
    p.valid = has_;
    p.position_valid = has_;
    p.t_ns = t_ns_;
    p.q_W_M = last_.q_W_M;
    p.p_W_M = last_.p_W_M;
    p.last_camera_exposure_ns = last_.t_exposure_ns;
    return p;
  }
  fusion::FusedPose predict(int64_t) const override { return pose(); }
  fusion::FusionStats stats() const override { return {}; }
  void reset() override { has_ = false; }

 private:
  fusion::CameraPose last_;
  bool has_ = false;
  int64_t t_ns_ = 0;
};

struct Score {
  double rot_deg = 0, pos_mm = 0, after_05_mm = 0, after_1_mm = 0, jitter_mm = 0;
  int n = 0;
  void add(double rot, double pos, double after_05, double after_1, double jitter) {
    rot_deg += rot;
    pos_mm += pos;
    after_05_mm += after_05;
    after_1_mm += after_1;
    jitter_mm += std::isnan(jitter) ? 0.0 : jitter;
    ++n;
  }
  Score mean() const {
    Score s = *this;
    const double k = n > 0 ? 1.0 / n : 0.0;
    s.rot_deg *= k;
    s.pos_mm *= k;
    s.after_05_mm *= k;
    s.after_1_mm *= k;
    s.jitter_mm *= k;
    return s;
  }
};

const std::vector<std::string> kModes = {"eskf", "seed", "hold"};

std::unique_ptr<fusion::PoseFusion> make_mode(const std::string& mode,
                                              const fusion::FusionSetup& setup) {
  if (mode == "hold") return std::make_unique<HoldLastPose>();
  return fusion::make_pose_fusion(mode, setup);
}

// The modes of the outage table: the ESKF, the ESKF as it was before issue 14
// (EskfFusion::legacy_params), the seed's method and holding the last pose.
const std::vector<std::string>& outage_modes() {
  static const std::vector<std::string> modes = {"eskf", "eskf before", "seed", "hold"};
  return modes;
}

std::unique_ptr<fusion::PoseFusion> make_outage_mode(const std::string& mode,
                                                     const fusion::FusionSetup& setup) {
  if (mode == "eskf before") {
    return std::make_unique<fusion::EskfFusion>(setup, fusion::EskfFusion::legacy_params());
  }
  return make_mode(mode, setup);
}

void score_run(const std::string& mode, const fusion::FusionSetup& setup,
               const std::vector<imu::ImuCsvRow>& rows,
               const std::vector<fusion::ReferenceRow>& reference,
               const std::vector<CameraCsvRow>& camera, Score& score) {
  auto f = make_mode(mode, setup);
  const fusion::OfflineFusionResult run = fusion::run_offline_fusion(*f, rows, camera);
  const FusionErrors e = fusion::fusion_errors(run.poses, run.valid, reference, camera);
  const fusion::RestJitter j = fusion::rest_jitter(run.poses, run.valid, reference);
  score.add(e.orientation_rmse_deg, e.position_rmse_mm, e.median_after_0_5s_mm,
            e.median_after_1s_mm, j.position_rms_mm);
}

void print_header(const char* first) {
  std::printf("| %s | mode | orientation RMSE ° | position RMSE mm | after 0.5 s mm | after 1 s mm | jitter at rest mm |\n",
              first);
  std::printf("| --- | --- | ---: | ---: | ---: | ---: | ---: |\n");
}

void print_row(const std::string& label, const std::string& mode, const Score& s) {
  std::printf("| %s | %s | %.3f | %.2f | %.1f | %.1f | %.3f |\n", label.c_str(), mode.c_str(),
              s.rot_deg, s.pos_mm, s.after_05_mm, s.after_1_mm, s.jitter_mm);
}

// The trials (CSV files) in a BROAD folder, sorted; none when it is absent.
std::vector<std::filesystem::path> broad_trials(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir)) {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() == ".csv") files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

void broad(const std::string& dir, int seeds) {
  const std::vector<std::filesystem::path> files = broad_trials(dir);
  if (files.empty()) {
    std::printf("BROAD: no trials in %s (skipped)\n\n", dir.c_str());
    return;
  }
  std::printf("## BROAD trials + simulated camera (camsim defaults, seeds 1..%d, lever arm unknown)\n\n",
              seeds);
  print_header("trial");
  std::map<std::string, Score> total;
  fusion::FusionSetup setup;
  setup.lever_arm_known = false;
  for (const auto& path : files) {
    const auto rows = imu::read_imu_csv(path.string());
    const auto reference = fusion::reference_rows(rows);
    std::map<std::string, Score> per_trial;
    for (int seed = 1; seed <= seeds; ++seed) {
      fusion::CameraStreamParams cam;
      cam.seed = static_cast<uint64_t>(seed);
      const auto camera = fusion::simulate_camera_stream(reference, cam);
      for (const auto& mode : kModes) score_run(mode, setup, rows, reference, camera, per_trial[mode]);
    }
    const std::string trial = path.filename().string().substr(0, 2);
    for (const auto& mode : kModes) {
      const Score s = per_trial[mode].mean();
      print_row(trial, mode, s);
      total[mode].add(s.rot_deg, s.pos_mm, s.after_05_mm, s.after_1_mm, s.jitter_mm);
    }
  }
  for (const auto& mode : kModes) print_row("**mean**", mode, total[mode].mean());
  std::printf("\nTargets (ESKF, mean over trials): orientation ≤ 0.5°, position ≤ 10 mm, ≤ 15 mm "
              "after 0.5 s and ≤ 40 mm after 1 s without camera.\n\n");
}

// BROAD with a camera that loses the frames its exposure smears (issue 14): every trial, seeds
// 1..N, per trial the figures of an outage-prone camera (fusion_metrics.hpp: OutageErrors).
double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

struct OutageScore {
  double rot_deg = 0, pos_near_mm = 0, max_mm = 0;
  std::vector<double> returns_mm, sustained_mm;
  int n = 0;
  void add(const fusion::OutageErrors& e) {
    rot_deg += e.orientation_rmse_deg;
    pos_near_mm += e.position_rmse_near_camera_mm;
    max_mm = std::max(max_mm, e.max_position_error_mm);
    returns_mm.insert(returns_mm.end(), e.after_return_mm.begin(), e.after_return_mm.end());
    sustained_mm.insert(sustained_mm.end(), e.after_sustained_return_mm.begin(),
                        e.after_sustained_return_mm.end());
    ++n;
  }
};

void broad_motion_camera(const std::string& dir, int seeds) {
  const std::vector<std::filesystem::path> files = broad_trials(dir);
  if (files.empty()) return;
  fusion::CameraStreamParams cam;
  cam.exposure_s = 0.010;
  cam.max_smear_px = 12.0;
  std::printf("## BROAD + motion-correlated camera (%.0f ms exposure, %.0f px limit; camsim "
              "defaults otherwise, seeds 1..%d, lever arm unknown)\n\n",
              cam.exposure_s * 1e3, cam.max_smear_px, seeds);
  std::printf("| trial | frames kept %% | longest gap s | mode | orientation RMSE ° | position RMSE "
              "≤ 1 s from a frame mm | max position error mm | 0.5 s after a return: median mm "
              "| worst mm | returns the camera stays for: median mm | worst mm |\n");
  std::printf("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  fusion::FusionSetup setup;
  setup.lever_arm_known = false;
  struct Summary {
    double rot = 0, pos = 0, worst_rot = 0, worst_pos = 0, max_mm = 0;
    std::vector<double> returns, sustained;
    int trials = 0;
  };
  std::map<std::string, Summary> summary;
  for (const auto& path : files) {
    const auto rows = imu::read_imu_csv(path.string());
    const auto reference = fusion::reference_rows(rows);
    std::map<std::string, OutageScore> per_trial;
    double kept = 0.0, longest_gap = 0.0;
    for (int seed = 1; seed <= seeds; ++seed) {
      cam.seed = static_cast<uint64_t>(seed);
      const auto camera = fusion::simulate_camera_stream(reference, cam);
      fusion::CameraStreamParams clean = cam;
      clean.exposure_s = 0.0;
      kept += static_cast<double>(camera.size()) /
              static_cast<double>(std::max<size_t>(1, fusion::simulate_camera_stream(reference, clean).size()));
      for (size_t k = 0; k + 1 < camera.size(); ++k) {
        longest_gap = std::max(longest_gap, camera[k + 1].t_s - camera[k].t_s);
      }
      for (const auto& mode : outage_modes()) {
        auto f = make_outage_mode(mode, setup);
        const fusion::OfflineFusionResult run = fusion::run_offline_fusion(*f, rows, camera);
        per_trial[mode].add(fusion::outage_errors(run.poses, run.valid, reference, camera));
      }
    }
    const std::string trial = path.filename().string().substr(0, 2);
    for (const auto& mode : outage_modes()) {
      const OutageScore& s = per_trial[mode];
      const double rot = s.rot_deg / s.n, pos = s.pos_near_mm / s.n;
      std::printf("| %s | %.0f | %.1f | %s | %.3f | %.2f | %.0f | %.1f | %.1f | %.1f | %.1f |\n",
                  trial.c_str(), 100.0 * kept / seeds, longest_gap, mode.c_str(), rot, pos,
                  s.max_mm, median_of(s.returns_mm), max_of(s.returns_mm),
                  median_of(s.sustained_mm), max_of(s.sustained_mm));
      Summary& m = summary[mode];
      m.rot += rot;
      m.pos += pos;
      m.worst_rot = std::max(m.worst_rot, rot);
      m.worst_pos = std::max(m.worst_pos, pos);
      m.max_mm = std::max(m.max_mm, s.max_mm);
      m.returns.insert(m.returns.end(), s.returns_mm.begin(), s.returns_mm.end());
      m.sustained.insert(m.sustained.end(), s.sustained_mm.begin(), s.sustained_mm.end());
      ++m.trials;
    }
  }
  for (const auto& mode : outage_modes()) {
    const Summary& m = summary.at(mode);
    std::printf(
        "| **mean** (worst trial) | | | %s | %.3f (%.3f) | %.2f (%.2f) | %.0f | %.1f | %.1f | %.1f "
        "| %.1f |\n",
        mode.c_str(), m.rot / m.trials, m.worst_rot, m.pos / m.trials, m.worst_pos, m.max_mm,
        median_of(m.returns), max_of(m.returns), median_of(m.sustained), max_of(m.sustained));
  }
  std::printf("\nTargets (ESKF, issue 14): orientation ≤ 0.6° mean and ≤ 1° every trial; position "
              "≤ 20 mm mean and ≤ 50 mm every trial; never > 1000 mm from the truth; 0.5 s after "
              "a return from a gap ≥ 1 s ≤ 5 mm median and ≤ 20 mm worst. Returns the camera "
              "stays for: no gap > 0.2 s among its frames over those 0.5 s.\n\n");
}

// A hand motion after 10 s at rest, sensed by a calibrated cube's MPU-9250 at 1 kHz.
class RestThenMotion final : public sim::Motion {
 public:
  explicit RestThenMotion(std::unique_ptr<sim::Motion> inner) : inner_(std::move(inner)) {}
  sim::MotionState at(double t_s) const override {
    sim::MotionState s = inner_->at(std::max(0.0, t_s - kLeadIn_s));
    s.t_s = t_s;
    if (t_s < kLeadIn_s) {
      s.v_W.setZero();
      s.a_W.setZero();
      s.w_B.setZero();
      s.alpha_B.setZero();
    }
    return s;
  }
  static constexpr double kLeadIn_s = 10.0;

 private:
  std::unique_ptr<sim::Motion> inner_;
};

void simulated(double seconds, int seeds) {
  std::printf("## Simulated sessions (calibrated MPU-9250 at 1 kHz, camsim noise and latency)\n\n");
  print_header("motion / occlusion");
  for (const double occlusion_s : {1.0, 3.0}) {
    std::map<std::string, Score> total;
    for (const std::string motion_name : {"slow", "fast", "figure8"}) {
      std::map<std::string, Score> per;
      for (int seed = 1; seed <= seeds; ++seed) {
        const RestThenMotion motion(sim::make_motion(motion_name, static_cast<uint64_t>(seed)));
        sim::ImuSimulator::Params p;
        p.errors = sim::ImuErrorModel::Params{};  // datasheet noise densities
        p.errors.imu_rate_hz = 1000.0;
        // What is left after the calibrations of #3: biases and scale factors well below the
        // data sheet's initial tolerances.
        p.errors.gyro_bias_max_rad_s = 0.5 * std::numbers::pi / 180.0;
        p.errors.acc_bias_max_m_s2 = Eigen::Vector3d::Constant(0.02 * 9.80665);
        p.errors.gyro_scale_max = p.errors.acc_scale_max = 0.005;
        p.errors.gyro_misalignment_max = p.errors.acc_misalignment_max = 0.002;
        sim::ImuSimulator imu_sim(motion, p, static_cast<uint64_t>(seed));
        const double dt = 1e-3;
        const auto n = static_cast<size_t>((RestThenMotion::kLeadIn_s + seconds) / dt);
        std::vector<imu::ImuCsvRow> rows(n);
        std::vector<fusion::ReferenceRow> reference(n);
        for (size_t i = 0; i < n; ++i) {
          const double t = static_cast<double>(i) * dt;
          const auto r = imu_sim.imu_at(std::max(0.0, t - imu::kCubeGyroDelay_s));
          rows[i].t_s = t;
          rows[i].gyr_rad_s = Eigen::Vector3d(r.gyr_rad_s[0], r.gyr_rad_s[1], r.gyr_rad_s[2]);
          rows[i].acc_m_s2 = Eigen::Vector3d(r.acc_m_s2[0], r.acc_m_s2[1], r.acc_m_s2[2]);
          const sim::MotionState truth = motion.at(t);
          reference[i].t_s = t;
          reference[i].has_ref = true;
          reference[i].p_W_M = truth.p_W_B;
          reference[i].q_W_M = truth.q_W_B;
          reference[i].scored = t >= RestThenMotion::kLeadIn_s;
        }
        fusion::CameraStreamParams cam;
        cam.seed = static_cast<uint64_t>(seed);
        cam.occlusion_duration_s = occlusion_s;
        cam.occlusion_period_s = 10.0;
        const auto camera = fusion::simulate_camera_stream(reference, cam);
        fusion::FusionSetup setup;  // M = B, T_B_I = identity: known
        for (const auto& mode : kModes) score_run(mode, setup, rows, reference, camera, per[mode]);
      }
      for (const auto& mode : kModes) {
        const Score s = per[mode].mean();
        char label[64];
        std::snprintf(label, sizeof label, "%s / %.0f s", motion_name.c_str(), occlusion_s);
        print_row(label, mode, s);
      }
    }
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = CUBEXR_BROAD_DIR;
  int seeds = 3;
  double sim_seconds = 60.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) {
      seeds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--sim-seconds" && i + 1 < argc) {
      sim_seconds = std::max(5.0, std::atof(argv[++i]));
    } else if (!a.empty() && a[0] != '-') {
      dir = a;
    } else {
      std::fprintf(stderr, "usage: bench_fusion_accuracy [BROAD_DIR] [--seeds N] [--sim-seconds S]\n");
      return 2;
    }
  }
  broad(dir, seeds);
  broad_motion_camera(dir, seeds);
  simulated(sim_seconds, seeds);
  return 0;
}
