// The pose at the display time (issue 14, part 6), as markdown on stdout (docs/accuracy.md):
// the tracker (TrackerCore over a simulated cube: a calibrated MPU-9250 at 1 kHz, camera poses at
// 30 Hz, 40 ms late; tests/tracker/prediction_scenario.hpp) predicted 20, 40 and 50 ms ahead at
// 90 Hz while tracked, against the truth at that time: the tracker's prediction (fading
// accelerations, core/tracker/motion_extrapolation.hpp) next to constant velocity on the same
// snapshots (the baseline), per motion over seeds; then the persistence time τ swept, which is
// how its default was chosen (on every motion at once, not one).
//
//   bench_prediction [--seeds N] [--seconds S]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "tests/tracker/prediction_scenario.hpp"

namespace {

using cubexr::tracker::test::PredictionScenario;
using cubexr::tracker::test::PredictionScore;
using cubexr::tracker::test::run_prediction_scenario;

constexpr double kDeg = std::numbers::pi / 180.0;
const std::vector<std::string> kMotions = {"slow", "fast", "figure8"};

struct Mean {
  double p = 0, r = 0, cv_p = 0, cv_r = 0;
  int n = 0;
  void add(const PredictionScore& s) {
    p += s.position_rms_m;
    r += s.rotation_rms_rad;
    cv_p += s.cv_position_rms_m;
    cv_r += s.cv_rotation_rms_rad;
    ++n;
  }
};

// Mean over seeds of each horizon's RMS, for one motion and parameters.
std::vector<Mean> run(const std::string& motion, int seeds, double seconds, double tau_s) {
  std::vector<Mean> means;
  for (int seed = 1; seed <= seeds; ++seed) {
    PredictionScenario sc;
    sc.motion = motion;
    sc.seed = static_cast<uint64_t>(seed);
    sc.seconds = seconds;
    if (tau_s > 0) {
      sc.params.extrapolation.acceleration_persistence_s = tau_s;
      sc.params.extrapolation.angular_acceleration_persistence_s = tau_s;
    }
    const std::vector<PredictionScore> scores = run_prediction_scenario(sc);
    means.resize(scores.size());
    for (size_t h = 0; h < scores.size(); ++h) means[h].add(scores[h]);
  }
  return means;
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 3;
  double seconds = 20.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) {
      seeds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seconds" && i + 1 < argc) {
      seconds = std::max(2.0, std::atof(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_prediction [--seeds N] [--seconds S]\n");
      return 2;
    }
  }
  spdlog::set_level(spdlog::level::warn);  // the tracker's "world aligned" per run
  const std::vector<double> horizons = PredictionScenario{}.horizons_s;
  std::printf("## Prediction at the display time (seeds 1..%d, %.0f s of motion each)\n\n", seeds,
              seconds);
  std::printf("| motion | ahead | tracker mm | constant velocity mm | ratio | tracker ° | constant velocity ° | ratio |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const std::string& motion : kMotions) {
    const std::vector<Mean> m = run(motion, seeds, seconds, 0.0);
    for (size_t h = 0; h < m.size(); ++h) {
      const double k = 1.0 / m[h].n;
      std::printf("| %s | %.0f ms | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", motion.c_str(),
                  horizons[h] * 1e3, m[h].p * k * 1e3, m[h].cv_p * k * 1e3, m[h].p / m[h].cv_p,
                  m[h].r * k / kDeg, m[h].cv_r * k / kDeg, m[h].r / m[h].cv_r);
    }
  }
  std::printf("\n### The persistence time τ (linear and angular), 40 ms ahead, ratio to constant velocity\n\n");
  std::printf("| τ | slow mm | fast mm | figure8 mm | slow ° | fast ° | figure8 ° |\n");
  std::printf("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  size_t h40 = 0;
  for (size_t h = 0; h < horizons.size(); ++h) {
    if (std::abs(horizons[h] - 0.04) < 1e-9) h40 = h;
  }
  for (const double tau : {0.025, 0.05, 0.1, 0.2, 10.0}) {
    std::printf("| %g s |", tau);
    std::map<std::string, Mean> by_motion;
    for (const std::string& motion : kMotions) by_motion[motion] = run(motion, seeds, seconds, tau)[h40];
    for (const std::string& motion : kMotions) std::printf(" %.2f |", by_motion[motion].p / by_motion[motion].cv_p);
    for (const std::string& motion : kMotions) std::printf(" %.2f |", by_motion[motion].r / by_motion[motion].cv_r);
    std::printf("\n");
  }
  std::printf("\nTarget (issue 14): 40 ms ahead during fast motion ≤ 6 mm and ≤ 2° RMS, below constant velocity.\n");
  return 0;
}
