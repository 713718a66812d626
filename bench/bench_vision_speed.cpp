// Speed of detection + cube pose per 1280x720 frame (issue 4), side by side with
// cv::aruco::detectMarkers at its default parameters on the same frames, and the ratio (the
// figure to read on a noisy machine). Frames: the default cube rendered at seeded poses
// 0.4-1.0 m, plain background and with clutter. Tracking mode is given the true pose perturbed
// by 1 cm and 2° (a fusion prediction's error). Arg 2, "in the hand" (issue 14): at 0.4-0.7 m,
// two finger-wide bars across the cube on even frames, linear motion blur of 0-20 px on odd ones
// (tracking mode given the velocities), tests/support/in_hand_frames.hpp.
//
//   bench_vision_speed [--benchmark_* flags]
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <opencv2/aruco.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/cube_detector.hpp"
#include "tests/support/in_hand_frames.hpp"

namespace {

using cubexr::vision::CameraIntrinsics;
using cubexr::vision::CubeModel;

struct Frames {
  std::vector<cv::Mat> images;
  std::vector<Eigen::Isometry3d> truth, predicted;
  std::vector<std::optional<cubexr::vision::ExposureMotion>> motion;
};

enum FrameSet { kPlain = 0, kClutter = 1, kInHand = 2 };

const Frames& frames(int set) {
  static std::map<int, Frames> cache;
  auto it = cache.find(set);
  if (it != cache.end()) return it->second;
  const bool clutter = set == kClutter;
  const bool in_hand = set == kInHand;
  Frames f;
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900.0);
  const cubexr::sim::CubeRenderer renderer(CubeModel::default_model(), cam);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> z(0.4, 1.0), lateral(-0.15, 0.15);
  for (int i = 0; i < 16; ++i) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    const double depth = in_hand ? 0.4 + 0.3 * (z(rng) - 0.4) / 0.6 : z(rng);
    t.translation() = Eigen::Vector3d(lateral(rng) * depth, lateral(rng) * depth, depth);
    cubexr::sim::RenderParams rp;
    rp.blur_px = 0.6;
    rp.background_clutter = clutter;
    rp.seed = static_cast<uint64_t>(i + 1);
    std::optional<cubexr::vision::ExposureMotion> motion;
    if (in_hand && i % 2 == 1) {
      motion = cubexr::test_support::motion_with_smear(20.0 * (i / 2) / 7.0, 0.010, t, cam, rng);
      cubexr::test_support::apply_motion(rp, *motion);
    }
    cv::Mat image = renderer.render(t, rp);
    if (in_hand && i % 2 == 0) {
      cubexr::test_support::draw_finger_bars(image, t, cam, CubeModel::default_model().edge_m, rng);
    }
    f.images.push_back(image);
    f.motion.push_back(motion);
    f.truth.push_back(t);
    Eigen::Isometry3d p = t;
    p.translation() += Eigen::Vector3d(0.01, -0.005, 0.005);
    p.linear() = p.linear() * Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    f.predicted.push_back(p);
  }
  return cache.emplace(set, std::move(f)).first->second;
}

void BM_OpenCvDetectMarkers(benchmark::State& state) {
  const Frames& f = frames(static_cast<int>(state.range(0)));
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  size_t i = 0, found = 0;
  for (auto _ : state) {
    cv::aruco::detectMarkers(f.images[i++ % f.images.size()], dict, corners, ids, params);
    found += ids.size();
  }
  state.counters["markers_per_frame"] =
      static_cast<double>(found) / static_cast<double>(state.iterations());
}

void BM_CubeDetector(benchmark::State& state, bool tracking) {
  const Frames& f = frames(static_cast<int>(state.range(0)));
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900.0);
  cubexr::vision::CubeDetector detector(CubeModel::default_model(), cam);
  size_t i = 0, ok = 0, fallbacks = 0, edge_fits = 0;
  for (auto _ : state) {
    const size_t k = i++ % f.images.size();
    const auto& d = tracking ? detector.detect(f.images[k], f.predicted[k], std::nullopt, f.motion[k])
                             : detector.detect(f.images[k]);
    ok += d.pose.ok ? 1 : 0;
    fallbacks += d.fell_back_to_full_frame ? 1 : 0;
    edge_fits += d.path == cubexr::vision::DetectionPath::kEdgeTracking ? 1 : 0;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["pose_ok"] = static_cast<double>(ok) / n;
  if (tracking) {
    state.counters["fallback"] = static_cast<double>(fallbacks) / n;
    state.counters["edge_fit"] = static_cast<double>(edge_fits) / n;
  }
}

void BM_CubeDetectorFullFrame(benchmark::State& state) { BM_CubeDetector(state, false); }
void BM_CubeDetectorTracking(benchmark::State& state) { BM_CubeDetector(state, true); }

BENCHMARK(BM_OpenCvDetectMarkers)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_CubeDetectorFullFrame)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_CubeDetectorTracking)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Keeps each run's real time per iteration, for the ratios printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Iteration) times_ms_[r.benchmark_name()] = r.GetAdjustedRealTime();
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void print_ratios() const {
    std::printf("\nms per 1280x720 frame, and OpenCV detectMarkers (default parameters) / ours:\n");
    for (const char* arg : {"0", "1", "2"}) {
      const std::string suffix = std::string("/") + arg + "/min_time:1.000";
      const auto get = [&](const std::string& name) {
        const auto it = times_ms_.find(name + suffix);
        return it == times_ms_.end() ? NAN : it->second;
      };
      const double cv_ms = get("BM_OpenCvDetectMarkers");
      const double full_ms = get("BM_CubeDetectorFullFrame");
      const double track_ms = get("BM_CubeDetectorTracking");
      std::printf("  %s: OpenCV %.2f ms, full frame %.2f ms (ratio %.2f), tracking %.2f ms "
                  "(ratio %.2f)\n",
                  arg[0] == '0'   ? "plain background"
                  : arg[0] == '1' ? "cluttered background"
                                  : "in the hand (finger bars, blur 0-20 px)",
                  cv_ms, full_ms,
                  cv_ms / full_ms, track_ms, cv_ms / track_ms);
    }
  }

 private:
  std::map<std::string, double> times_ms_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
