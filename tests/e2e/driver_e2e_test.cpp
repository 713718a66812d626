// The OpenXR driver end to end (issue 6, item 7): what an unmodified OpenXR application
// (cubexr-probe, a child process) sees through the real Khronos loader, the headless test runtime
// and the installed cubexr layer, while the test process hosts the simulated cube (real UDP) and
// its rendered network camera, so every line is checked against the ground truth at its own
// t_host_s (CLOCK_MONOTONIC, the project's host clock).
//
// Frames: the layer reports the grip pose, the cube's body B, in STAGE as
//   T_S_B(t) = T_S_C · T_C_W(tracker) · T_W_B(tracker, t);
// the tracker's world W is its own (gravity-aligned, fixed to the camera), but the product
// T_C_W · T_W_B is the cube in the camera, whose truth is the simulation's T_C_Wsim · T_Wsim_B(t)
// (T_C_Wsim: the synthetic camera's pose, 0.6 m in front of the cube's start position).
#include <gtest/gtest.h>
#include <json/value.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include "core/protocol/host_clock.hpp"
#include "core/tracker/tracker_types.hpp"
#include "tests/e2e/e2e_fixture.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::e2e {
namespace {

using namespace std::chrono_literals;

// Sanitizer builds run the renderer, the detector and the tracker inside the probe several times
// slower (camera frames at a few per second under TSan, too few for the world alignment at
// rest): the tests whose subject is real-time accuracy are the release build's; the others run
// everywhere, with a wider margin on timing.
using cubexr::test::kSanitized;
constexpr double kSlack = kSanitized ? 1.0 : 0.0;
constexpr const char* kAccuracySkip =
    "real-time accuracy (camera, tracker and probe in step) is judged in the release build";

// The "true" registration of the second run: the camera somewhere else, turned 25° about the
// stage's up axis and tilted 10° down, as a user's camera on a shelf.
Eigen::Isometry3d true_T_S_C() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(25.0 / kRadToDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(-10.0 / kRadToDeg, Eigen::Vector3d::UnitX()) *
                Eigen::Quaterniond(0, 0, 0, 1))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.35, 1.25, -1.4);
  return T;
}

Eigen::Isometry3d expected_T_S_B(const tools::SimRig& sim, const Eigen::Isometry3d& T_S_C,
                                 double t_s) {
  return T_S_C * sim.T_C_W() * sim.T_W_B(to_ns(t_s));
}

struct PoseStats {
  size_t rows = 0;
  double rms_mm = 0, max_mm = 0, p95_mm = 0;
  double rms_deg = 0, max_deg = 0, p95_deg = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

// Position-tracked rows against the truth at each row's t_host_s.
// `lag_s` > 0 compares with the truth that much earlier (a diagnosis of latency, not the check).
// Until the cube first appears the layer leaves the runtime's controller (the test runtime's
// simple_controller at a fixed pose) to the application: only the cube's rows are compared.
bool from_cube(const ProbeRow& row) {
  return row.profile.value_or("") == kCubeProfile;
}

PoseStats pose_stats(const ProbeResult& r, const tools::SimRig& sim, const Eigen::Isometry3d& T_S_C,
                     double lag_s = 0.0) {
  PoseStats s;
  std::vector<double> mm, deg;
  double sum_mm2 = 0, sum_deg2 = 0;
  for (const ProbeRow& row : r.rows) {
    if (!from_cube(row) || !row.position_tracked || !row.has_p || !row.has_q) continue;
    const PoseError e = pose_error(row, expected_T_S_B(sim, T_S_C, row.t_host_s - lag_s));
    mm.push_back(e.position_m * 1e3);
    deg.push_back(e.angle_rad * kRadToDeg);
    sum_mm2 += mm.back() * mm.back();
    sum_deg2 += deg.back() * deg.back();
  }
  s.rows = mm.size();
  if (s.rows == 0) return s;
  s.rms_mm = std::sqrt(sum_mm2 / static_cast<double>(s.rows));
  s.rms_deg = std::sqrt(sum_deg2 / static_cast<double>(s.rows));
  s.max_mm = *std::max_element(mm.begin(), mm.end());
  s.max_deg = *std::max_element(deg.begin(), deg.end());
  s.p95_mm = percentile(mm, 0.95);
  s.p95_deg = percentile(deg, 0.95);
  return s;
}

void print_stats(const char* what, const PoseStats& s) {
  std::printf(
      "[e2e] %s: %zu position-tracked rows, position RMS %.2f mm, p95 %.2f, max %.2f; "
      "orientation RMS %.3f deg, p95 %.3f, max %.3f\n",
      what, s.rows, s.rms_mm, s.p95_mm, s.max_mm, s.rms_deg, s.p95_deg, s.max_deg);
}

size_t count_if_rows(const ProbeResult& r, bool (*pred)(const ProbeRow&)) {
  return static_cast<size_t>(std::count_if(r.rows.begin(), r.rows.end(), pred));
}

// ---- 1. the pose follows the truth, before and after `cubexr register-camera` --------------

TEST_F(DriverE2eTest, PoseFollowsTheTruthAfterRegistration) {
  if (kSanitized) GTEST_SKIP() << kAccuracySkip;
  const Eigen::Isometry3d T_S_C_configured = default_T_S_C();
  const Eigen::Isometry3d T_S_C_true = true_T_S_C();
  const std::string pairs_path = (root() / "pairs.csv").string();
  // A user's registration: the cube put down at a few places in view, each time against a
  // tracked controller. Here: four short sessions, the cube at rest at its start pose with the
  // camera placed so that the cube sits at a different place in the image each time (a plane's
  // worth, 24 cm x 16 cm, register-camera wants more than a line). The tracker's cube centre in
  // C is the probe's position (mean over the at-rest, position-tracked rows) mapped back with the
  // registration it was configured with; the controller's grip is the cube's true centre under
  // the "true" registration.
  {
    std::ofstream pairs(pairs_path);
    pairs << "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z\n";
    pairs.precision(9);
    const Eigen::Vector3d places[] = {
        {-0.12, -0.08, 0.0}, {0.12, -0.08, 0.05}, {0.12, 0.08, 0.0}, {-0.12, 0.08, 0.1}};
    for (const Eigen::Vector3d& place : places) {
      tools::SimRigParams params = sim_params(true);
      params.camera_params.cube_offset_C = place;
      params.start_hold_s = 3.0;
      tools::SimRig sim(params);
      write_config(sim, T_S_C_configured);
      const ProbeResult r = run_probe({"--rate", "30", "--duration", "3"});
      ASSERT_EQ(r.exit_code, 0) << describe(r);
      // Rows while the cube is still at rest (the truth does not move), averaged: the probe's
      // position and the true one at the same instants.
      Eigen::Vector3d sum_probe = Eigen::Vector3d::Zero(), sum_true = Eigen::Vector3d::Zero();
      int n = 0;
      const PoseStats at_rest = pose_stats(r, sim, T_S_C_configured);
      for (const ProbeRow& row : r.rows) {
        if (!from_cube(row) || !row.position_tracked || !row.has_p) continue;
        if (sim.speed_m_s(to_ns(row.t_host_s)) > 1e-6) continue;
        sum_probe += Eigen::Vector3d(row.p[0], row.p[1], row.p[2]);
        sum_true += expected_T_S_B(sim, T_S_C_true, row.t_host_s).translation();
        ++n;
      }
      std::printf(
          "[e2e] registration place (%.2f, %.2f, %.2f): %d rows at rest; vs truth RMS "
          "%.2f mm, %.3f deg\n",
          place.x(), place.y(), place.z(), n, at_rest.rms_mm, at_rest.rms_deg);
      ASSERT_GE(n, 5) << describe(r);
      const Eigen::Vector3d p_C = T_S_C_configured.inverse() * (sum_probe / n);
      const Eigen::Vector3d p_S = sum_true / n;
      pairs << p_C.x() << ',' << p_C.y() << ',' << p_C.z() << ',' << p_S.x() << ',' << p_S.y()
            << ',' << p_S.z() << '\n';
    }
  }

  const ShellResult registered =
      run_shell(sh_quote(CUBEXR_E2E_CLI) + " register-camera --pairs " + sh_quote(pairs_path) +
                " --config " + sh_quote(config_path().string()) + " --write");
  ASSERT_EQ(registered.status, 0) << registered.output << "\n" << read_text(pairs_path);
  std::printf("[e2e] cubexr register-camera:\n%s%s", read_text(pairs_path).c_str(),
              registered.output.c_str());
  Json::Value config = read_config();
  const Eigen::Isometry3d T_S_C_written = pose_from_json(config["registration"]["T_S_C"]);
  const double registration_mm =
      (T_S_C_written.translation() - T_S_C_true.translation()).norm() * 1e3;
  const double registration_deg =
      Eigen::AngleAxisd(T_S_C_written.rotation().transpose() * T_S_C_true.rotation()).angle() *
      kRadToDeg;
  std::printf("[e2e] registration written vs true: %.2f mm, %.3f deg\n", registration_mm,
              registration_deg);

  // The second run with the written configuration; only the new simulation's endpoints change.
  tools::SimRig sim(sim_params(true));
  config["device"]["id"] = sim.endpoint();
  config["camera"]["source"] = sim.camera_url();
  write_config_json(config);
  const ProbeResult r = run_probe({"--rate", "30", "--duration", "9"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const PoseStats after = pose_stats(r, sim, T_S_C_true);
  print_stats("run 2 (slow, registered)", after);
  // How much of the error is timing: the lag at which the rows fit the truth best.
  double best_lag_s = 0.0;
  PoseStats best = after;
  for (double lag = -0.05; lag <= 0.1001; lag += 0.005) {
    const PoseStats at = pose_stats(r, sim, T_S_C_true, lag);
    if (at.rms_mm < best.rms_mm) {
      best = at;
      best_lag_s = lag;
    }
  }
  std::printf(
      "[e2e] run 2 best fit at a lag of %.0f ms: position RMS %.2f mm, orientation RMS "
      "%.3f deg\n",
      best_lag_s * 1e3, best.rms_mm, best.rms_deg);
  ASSERT_GE(after.rows, 60u) << describe(r);
  // RMS over the position-tracked rows (p95 and max are printed: single rows right after a
  // camera dropout are worse).
  EXPECT_LE(after.rms_mm, 5.0);
  EXPECT_LE(after.rms_deg, 1.0);
  // Once the cube is there, every position-tracked row is the cube's.
  bool cube_seen = false;
  for (const ProbeRow& row : r.rows) {
    cube_seen = cube_seen || from_cube(row);
    if (cube_seen && row.position_tracked) {
      EXPECT_EQ(row.profile.value_or(""), kCubeProfile);
    }
  }
}

// ---- 2. squeeze follows the simulated grip force -------------------------------------------

TEST_F(DriverE2eTest, SqueezeFollowsTheGripProfile) {
  if (kSanitized) GTEST_SKIP() << kAccuracySkip;
  tools::SimRigParams params = sim_params(false);
  params.start_hold_s = 0.5;
  tools::SimRig sim(params);
  write_config(sim, default_T_S_C());
  const ProbeResult r = run_probe({"--rate", "50", "--duration", "12"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  auto expected = [&](double t_s) {
    return std::clamp(sim.grip_force_n(to_ns(t_s)) / 20.0, 0.0, 1.0);
  };
  std::vector<const ProbeRow*> rows;
  double peak = 0.0;
  for (const ProbeRow& row : r.rows) {
    if (!row.squeeze) continue;
    rows.push_back(&row);
    peak = std::max(peak, expected(row.t_host_s));
  }
  ASSERT_GE(rows.size(), 300u) << describe(r);
  ASSERT_GE(peak, 0.5) << "the grip profile did not squeeze during the run";

  // The lag of the force path that fits best (FSR sample -> UDP -> tracker -> sync -> a row
  // located one frame ahead), then the error at that lag.
  double best_lag_s = 0.0, best_rms = 1e9, max_at_best = 0.0;
  for (double lag = 0.0; lag <= 0.1001; lag += 0.002) {
    double sum2 = 0.0, worst = 0.0;
    for (const ProbeRow* row : rows) {
      const double e = *row->squeeze - expected(row->t_host_s - lag);
      sum2 += e * e;
      worst = std::max(worst, std::abs(e));
    }
    const double rms = std::sqrt(sum2 / static_cast<double>(rows.size()));
    if (rms < best_rms) {
      best_rms = rms;
      best_lag_s = lag;
      max_at_best = worst;
    }
  }
  // The check: each value lies within kValueTolerance of the truth somewhere in the window
  // [t - kWindow, t]. kWindow covers the path's latency (one 90 Hz frame of prediction, the
  // tracker's 10 ms poll, the force samples' own period and UDP: a few tens of ms);
  // kValueTolerance the layer's force model against the simulated sensors: data-sheet FSR
  // parameters with each simulated part's k drawn within ±6 %, i.e. ±7 % of the force
  // (F ∝ k^(1/0.8631)), at most 0.07 of full scale below the clamp, plus ADC quantisation.
  constexpr double kWindowS = 0.060;
  constexpr double kValueTolerance = 0.08;
  double worst_window = 0.0;
  for (const ProbeRow* row : rows) {
    double lo = 1.0, hi = 0.0;
    for (double dt = 0.0; dt <= kWindowS + 1e-9; dt += 0.002) {
      const double v = expected(row->t_host_s - dt);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    const double s = *row->squeeze;
    const double off = s < lo ? lo - s : (s > hi ? s - hi : 0.0);
    worst_window = std::max(worst_window, off);
    EXPECT_LE(off, kValueTolerance) << "t_host_s " << row->t_host_s << " squeeze " << s
                                    << " truth in [" << lo << ", " << hi << "]";
  }
  std::printf(
      "[e2e] squeeze: %zu rows, peak truth %.2f; best-fit lag %.0f ms: RMS %.4f, max "
      "%.4f; worst distance from the truth's range over the %.0f ms window %.4f\n",
      rows.size(), peak, best_lag_s * 1e3, best_rms, max_at_best, kWindowS * 1e3, worst_window);
  EXPECT_LE(best_lag_s, kWindowS);
  EXPECT_LE(best_rms, 0.04);
}

// ---- 3. the interaction-profile-changed event ----------------------------------------------

TEST_F(DriverE2eTest, ProfileChangedEventNamesTheCubesProfile) {
  tools::SimRigParams params = sim_params(false);
  params.start_hold_s = 0.5;
  tools::SimRig sim(params);
  write_config(sim, default_T_S_C());
  const ProbeResult r = run_probe({"--rate", "20", "--duration", "4"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_FALSE(r.events.empty()) << describe(r);
  bool cube_event = false;
  for (const Json::Value& e : r.events) {
    EXPECT_EQ(e["event"].asString(), "interaction_profile_changed");
    cube_event = cube_event || e["profile"].asString() == kCubeProfile;
  }
  EXPECT_TRUE(cube_event) << describe(r);
  EXPECT_EQ(r.events.back()["profile"].asString(), kCubeProfile) << describe(r);
  ASSERT_FALSE(r.rows.empty());
  EXPECT_EQ(r.rows.back().profile.value_or(""), kCubeProfile) << describe(r);
}

// ---- 4. the cube stopped: inactive within 250 ms; a new one on the same port: active again -

TEST_F(DriverE2eTest, StoppedCubeGoesInactiveAndComesBackAfterRebind) {
  tools::SimRigParams params = sim_params(false);
  params.start_hold_s = 0.5;
  auto sim = std::make_unique<tools::SimRig>(params);
  params.port = sim->port();
  write_config(*sim, default_T_S_C());
  auto probe = start_probe({"--rate", "50", "--duration", "11"});
  std::this_thread::sleep_for(4s);
  const double t_stop = static_cast<double>(sim->stop_device()) * 1e-9;
  std::this_thread::sleep_for(1500ms);
  sim.reset();  // frees the port
  const double t_restart = static_cast<double>(protocol::host_now_ns()) * 1e-9;
  sim = std::make_unique<tools::SimRig>(params);
  const ProbeResult r = probe->wait(40s);
  ASSERT_EQ(r.exit_code, 0) << describe(r);

  // A row's t_host_s is the display time xrWaitFrame predicted, one frame period (90 Hz, the
  // test runtime's default) after the probe read the actions: the row shows the state then.
  constexpr double kFramePeriodS = 1.0 / 90.0;
  // The tracker decides: the device is lost device_lost_after_s (200 ms) after its last datagram,
  // and the layer's actions go inactive with it. The margin (50 ms on an idle release build:
  // inactive within 250 ms; wider in a sanitizer build) is for the tracker's and the layer's
  // threads, and is scaled.
  const double lost_after_s = tracker::TrackerParams{}.device_lost_after_s;
  const double inactive_after_s = lost_after_s + test::scaled(0.05 + kSlack * 0.15);
  size_t active_before = 0, rows_before = 0;
  std::optional<double> first_inactive, first_active_again;
  for (const ProbeRow& row : r.rows) {
    const double read_s = row.t_host_s - kFramePeriodS;
    if (read_s > t_stop - 1.0 && read_s < t_stop) {
      ++rows_before;
      active_before += row.all_active ? 1 : 0;
    }
    if (read_s >= t_stop && read_s < t_restart) {
      if (!first_inactive && row.none_active) first_inactive = read_s;
      // Every row read from inactive_after_s (250 ms) after the stop until the new cube: nothing.
      if (read_s >= t_stop + inactive_after_s) {
        EXPECT_TRUE(row.none_active) << "read at t_stop + " << read_s - t_stop << " s";
      }
    }
    if (read_s >= t_restart && !first_active_again && row.all_active) first_active_again = read_s;
  }
  ASSERT_GE(rows_before, 30u) << describe(r);
  EXPECT_EQ(active_before, rows_before) << "the cube was not active before the stop";
  ASSERT_TRUE(first_inactive.has_value()) << describe(r);
  // The probe reads every 20 ms: the first inactive read may come that much after the change.
  EXPECT_LE(*first_inactive - t_stop, inactive_after_s + 0.02);
  ASSERT_TRUE(first_active_again.has_value()) << "never active again after the re-bind\n"
                                              << describe(r);
  // Once back, it stays. Under ThreadSanitizer the simulated cube's force stream can fall behind
  // the grip's staleness limit for a frame (the grip actions go inactive, as they should for a
  // silent sensor): a few such rows are allowed there, none in the release build.
  size_t rows_after = 0, flickers = 0;
  for (const ProbeRow& row : r.rows) {
    if (row.t_host_s - kFramePeriodS >= *first_active_again + 0.5) {
      ++rows_after;
      if (!row.all_active) ++flickers;
    }
  }
  EXPECT_LE(flickers, kSanitized ? rows_after / 20 : 0u)
      << flickers << " of " << rows_after << " rows after the re-bind not all active";
  std::printf(
      "[e2e] stop -> every action inactive after %.0f ms (probe at 50 Hz); new cube -> "
      "active again after %.0f ms\n",
      (*first_inactive - t_stop) * 1e3, (*first_active_again - t_restart) * 1e3);
}

// ---- 5. under Debian's core validation layer: no validation error --------------------------

TEST_F(DriverE2eTest, CoreValidationReportsNoErrors) {
  if (!std::filesystem::exists(CUBEXR_E2E_CORE_VALIDATION_DIR))
    GTEST_SKIP() << "install openxr-layer-corevalidation";
  tools::SimRig sim(sim_params(true));
  write_config(sim, default_T_S_C());
  const std::string report = (root() / "core_validation.txt").string();
  auto probe =
      start_probe({"--rate", "30", "--duration", "7"},
                  {{"XR_API_LAYER_PATH", std::string(CUBEXR_E2E_CORE_VALIDATION_DIR)},
                   {"XR_ENABLE_API_LAYERS", std::string("XR_APILAYER_LUNARG_core_validation")},
                   {"XR_CORE_VALIDATION_EXPORT_TYPE", std::string("text")},
                   {"XR_CORE_VALIDATION_FILE_NAME", report}});
  // Both layers are in the chain: the loader has mapped both libraries into the probe.
  std::this_thread::sleep_for(3s);
  const std::string maps = probe->memory_map();
  const ProbeResult r = probe->wait(40s);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(maps.find("libXrApiLayer_core_validation.so"), std::string::npos) << maps;
  EXPECT_NE(
      maps.find(
          (home_->data_home() / "cubexr/lib/libXR_APILAYER_CUBEXR_instrumented_cube.so").string()),
      std::string::npos)
      << maps;
  // ... and the cube was answered through them.
  EXPECT_GT(count_if_rows(r,
                          [](const ProbeRow& row) {
                            return row.profile.value_or("") == kCubeProfile && row.position_tracked;
                          }),
            0u)
      << describe(r);
  const std::string text = read_text(report);
  EXPECT_EQ(text.find("VUID"), std::string::npos) << text;
  EXPECT_EQ(text.find("VALID_ERROR"), std::string::npos) << text;
  std::printf("[e2e] core validation report: %zu bytes (VALID_WARNING: %s)\n", text.size(),
              text.find("VALID_WARNING") == std::string::npos ? "none" : "some, see the report");
}

// ---- 6. CUBEXR_LAYER_DISABLE=1: the runtime alone ------------------------------------------

TEST_F(DriverE2eTest, DisableVariableLeavesTheRuntimeAlone) {
  tools::SimRigParams params = sim_params(false);
  params.start_hold_s = 0.5;
  tools::SimRig sim(params);
  write_config(sim, default_T_S_C());
  std::this_thread::sleep_for(500ms);  // the cube is there to be found, were the layer loaded
  const ProbeResult r =
      run_probe({"--rate", "20", "--frames", "10"}, {{"CUBEXR_LAYER_DISABLE", std::string("1")}});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.rows.size(), 10u) << describe(r);
  for (const ProbeRow& row : r.rows) {
    EXPECT_EQ(row.profile.value_or(""), kSimpleProfile);
    ASSERT_TRUE(row.has_p && row.has_q);
    EXPECT_NEAR(row.p[0], 0.2, 1e-4);
    EXPECT_NEAR(row.p[1], 1.2, 1e-4);
    EXPECT_NEAR(row.p[2], -0.3, 1e-4);
    EXPECT_NEAR(row.q_wxyz[0], 1.0, 1e-4);
  }
  for (const Json::Value& e : r.events) EXPECT_NE(e["profile"].asString(), kCubeProfile);
  // The layer never ran: it logged nothing.
  EXPECT_FALSE(std::filesystem::exists(layer_log())) << read_text(layer_log());
}

}  // namespace
}  // namespace cubexr::e2e
