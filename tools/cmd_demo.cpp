// `cubexr demo`: the whole driver with no hardware, as an OpenXR application sees it. A simulated
// cube (the firmware core on the simulated board, real UDP) and its rendered network camera run in
// this process, where the ground truth is known; cubexr-probe, a headless OpenXR application,
// runs as a child through the Khronos loader, the headless test runtime and this build's cubexr
// layer, which binds the cube, tracks it with the camera and the IMU and answers the probe's
// actions. The demo prints a live table of what the application sees next to the truth, then a
// summary, and writes a PNG plot (estimated vs true trajectory, grip force) and the rows as CSV.
//
// Frames: the layer's stage S is put at the simulation's world, T_S_C = T_C_W(sim)^-1, so the
// application's grip pose T_S_C · T_C_W(tracker) · T_W_B(tracker) compares with T_W_B(sim)
// directly (T_C_W · T_W_B is the cube in the camera, whatever world the tracker aligned).
#include <json/value.h>
#include <json/writer.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/plot/time_series_plot.hpp"
#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/probe/layer_run.hpp"
#include "tools/probe/probe_process.hpp"
#include "tools/sim_rig/sim_rig.hpp"
#include "tools/xr_app_paths.hpp"

namespace cubexr::tools {
namespace {

namespace fs = std::filesystem;
using probe::ProbeProcess;
using probe::ProbeResult;
using probe::ProbeRow;

constexpr const char* kCubeProfile = "/interaction_profiles/cubexr/instrumented_cube";

struct DemoOptions {
  double seconds = 12.0;
  std::string motion = "slow";
  std::string grip = "squeeze";
  uint64_t seed = 1;
  double rate_hz = 30.0;
  double table_period_s = 0.5;
  double hold_s = 3.0;
  // The simulated grip peaks at up to 3 x 15 N: a full scale above it keeps the squeeze curve
  // unclipped (the layer's default, 20 N, suits a real hand's relaxed grip).
  double full_scale_n = 40.0;
  std::string out_dir = "cubexr-demo";
  // 640x360: the renderer, the detector and the tracker share the machine with the application;
  // a 720p camera (camera-default.yaml) costs ~3x the CPU per frame.
  std::string intrinsics = std::string(CUBEXR_MANIFEST_DIR) + "/camera-640x360.yaml";
  std::string cube = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  std::string runtime;  // empty: this build's headless test runtime
  std::string probe;    // empty: this build's cubexr-probe, else the one next to cubexr
  std::string layer = "auto";
  std::string camera_profile = "webcam";  // the headline figures are those of real use
  bool json = false;
};

// The layer's configuration for the simulated cube (docs/configuration.md).
Json::Value layer_config(const DemoOptions& o, const SimRig& rig, const fs::path& out) {
  probe::LayerConfigParams c;
  c.device = rig.endpoint();
  c.camera = rig.camera_url();
  c.intrinsics_path = o.intrinsics;
  c.cube_path = o.cube;
  c.T_S_C = rig.T_C_W().inverse();
  c.full_scale_n = o.full_scale_n;
  // The simulated cube is ideal: a calibration file of this machine's real cube does not apply.
  c.load_device_calibration = false;
  c.log_file = (out / "layer.log").string();
  return probe::layer_config(c);
}

// What the application saw at one row, next to the truth at the same instant.
struct DemoRow {
  double t_s = 0.0;  // since the probe started
  ProbeRow seen;
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_true = Eigen::Quaterniond::Identity();
  double force_true_n = 0.0;
  double position_error_m = std::numeric_limits<double>::quiet_NaN();
  double angle_error_deg = std::numeric_limits<double>::quiet_NaN();
  // Another profile answered (the runtime's controller: the layer leaves it to the application
  // until the cube first appears): the row says nothing about the cube.
  bool other_controller = false;
};

DemoRow compare(const ProbeRow& seen, const SimRig& rig, double t0_s) {
  DemoRow r;
  r.t_s = seen.t_host_s - t0_s;
  r.seen = seen;
  if (seen.profile && *seen.profile != kCubeProfile) {
    r.other_controller = true;
    r.seen = ProbeRow{};
    r.seen.t_host_s = seen.t_host_s;
    r.seen.profile = seen.profile;
  }
  const auto t_ns = static_cast<int64_t>(std::llround(seen.t_host_s * 1e9));
  const Eigen::Isometry3d T_W_B = rig.T_W_B(t_ns);
  r.p_true = T_W_B.translation();
  r.q_true = Eigen::Quaterniond(T_W_B.rotation());
  r.force_true_n = rig.grip_force_n(t_ns);
  const ProbeRow& cube = r.seen;
  if (cube.has_p && cube.position_valid) {
    r.position_error_m = (Eigen::Vector3d(cube.p[0], cube.p[1], cube.p[2]) - r.p_true).norm();
  }
  if (cube.has_q && cube.orientation_valid) {
    const Eigen::Quaterniond q(cube.q_wxyz[0], cube.q_wxyz[1], cube.q_wxyz[2], cube.q_wxyz[3]);
    r.angle_error_deg = q.normalized().angularDistance(r.q_true) * 180.0 / M_PI;
  }
  return r;
}

const char* tracking_state(const DemoRow& row) {
  if (row.other_controller) return "runtime";
  const ProbeRow& r = row.seen;
  if (r.position_tracked) return "tracked";
  if (r.position_valid) return "bridging";
  if (r.orientation_tracked) return "attitude";
  return "lost";
}

void print_table_header() {
  std::printf("%7s  %-8s  %8s %8s %8s  %7s %6s  %7s %7s %5s\n", "t [s]", "state", "x [mm]",
              "y [mm]", "z [mm]", "err[mm]", "err[°]", "grip[N]", "true[N]", "click");
}

std::string cell(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

void print_table_row(const DemoRow& r, double full_scale_n) {
  const ProbeRow& s = r.seen;
  const bool p = s.has_p && s.position_valid;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double grip_n = s.squeeze ? *s.squeeze * full_scale_n : nan;
  std::printf(
      "%7.2f  %-8s  %8s %8s %8s  %7s %6s  %7s %7.2f %5s\n", r.t_s, tracking_state(r),
      cell(p ? s.p[0] * 1e3 : nan, "%.1f").c_str(), cell(p ? s.p[1] * 1e3 : nan, "%.1f").c_str(),
      cell(p ? s.p[2] * 1e3 : nan, "%.1f").c_str(), cell(r.position_error_m * 1e3, "%.2f").c_str(),
      cell(r.angle_error_deg, "%.2f").c_str(), cell(grip_n, "%.2f").c_str(), r.force_true_n,
      s.click ? (*s.click ? "on" : "off") : "-");
  std::fflush(stdout);
}

struct DemoSummary {
  size_t rows = 0;
  size_t position_tracked = 0;
  size_t orientation_valid = 0;
  double position_rms_mm = 0.0, position_max_mm = 0.0;
  double angle_rms_deg = 0.0, angle_max_deg = 0.0;
  double force_rms_n = 0.0;  // squeeze × full scale against the true grip force
  std::optional<std::string> profile;
};

DemoSummary summarise(const std::vector<DemoRow>& rows, double full_scale_n) {
  DemoSummary s;
  s.rows = rows.size();
  double p2 = 0.0, a2 = 0.0, f2 = 0.0;
  size_t np = 0, na = 0, nf = 0;
  for (const DemoRow& r : rows) {
    if (r.seen.profile) s.profile = r.seen.profile;
    if (r.seen.orientation_valid) ++s.orientation_valid;
    // Accuracy over the rows the application is told are tracked: bridged rows are estimates.
    if (r.seen.position_tracked && std::isfinite(r.position_error_m)) {
      ++s.position_tracked;
      p2 += r.position_error_m * r.position_error_m;
      s.position_max_mm = std::max(s.position_max_mm, r.position_error_m * 1e3);
      ++np;
    }
    if (r.seen.orientation_tracked && std::isfinite(r.angle_error_deg)) {
      a2 += r.angle_error_deg * r.angle_error_deg;
      s.angle_max_deg = std::max(s.angle_max_deg, r.angle_error_deg);
      ++na;
    }
    if (r.seen.squeeze) {
      const double e = *r.seen.squeeze * full_scale_n - std::min(r.force_true_n, full_scale_n);
      f2 += e * e;
      ++nf;
    }
  }
  if (np > 0) s.position_rms_mm = std::sqrt(p2 / static_cast<double>(np)) * 1e3;
  if (na > 0) s.angle_rms_deg = std::sqrt(a2 / static_cast<double>(na));
  if (nf > 0) s.force_rms_n = std::sqrt(f2 / static_cast<double>(nf));
  return s;
}

void write_csv(const fs::path& path, const std::vector<DemoRow>& rows, double full_scale_n) {
  std::ofstream out(path);
  out << "t_s,state,x_m,y_m,z_m,qw,qx,qy,qz,x_true_m,y_true_m,z_true_m,qw_true,qx_true,qy_true,"
         "qz_true,position_error_m,angle_error_deg,grip_n,grip_true_n,click\n";
  char line[512];
  for (const DemoRow& r : rows) {
    const ProbeRow& s = r.seen;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::snprintf(line, sizeof line,
                  "%.4f,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,"
                  "%.6f,%.4f,%.4f,%.4f,%s\n",
                  r.t_s, tracking_state(r), s.has_p ? s.p[0] : nan, s.has_p ? s.p[1] : nan,
                  s.has_p ? s.p[2] : nan, s.has_q ? s.q_wxyz[0] : nan, s.has_q ? s.q_wxyz[1] : nan,
                  s.has_q ? s.q_wxyz[2] : nan, s.has_q ? s.q_wxyz[3] : nan, r.p_true.x(),
                  r.p_true.y(), r.p_true.z(), r.q_true.w(), r.q_true.x(), r.q_true.y(),
                  r.q_true.z(), r.position_error_m, r.angle_error_deg,
                  s.squeeze ? *s.squeeze * full_scale_n : nan, r.force_true_n,
                  s.click ? (*s.click ? "1" : "0") : "");
    out << line;
  }
  if (!out) fail(4, "cannot write " + path.string());
}

void write_plot(const fs::path& path, const std::vector<DemoRow>& rows, const DemoOptions& o) {
  using plot::Panel;
  using plot::Series;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const plot::Rgb estimated = plot::kBlue, truth = plot::kBlack, error = plot::kRed;
  std::vector<Panel> panels;
  const char* axis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    Series est{"estimated (what the application sees)", {}, {}, estimated, false};
    Series tru{"true", {}, {}, truth, true};
    for (const DemoRow& r : rows) {
      const bool p = r.seen.has_p && r.seen.position_valid;
      est.t_s.push_back(r.t_s);
      est.value.push_back(p ? r.seen.p[i] : nan);
      tru.t_s.push_back(r.t_s);
      tru.value.push_back(r.p_true(i));
    }
    panels.push_back(Panel{std::string("grip position ") + axis[i] + " in STAGE",
                           "m",
                           {std::move(tru), std::move(est)},
                           std::nullopt});
  }
  Series pos{"position error", {}, {}, error, false};
  Series ang{"rotation error", {}, {}, error, false};
  Series grip{"squeeze x full scale", {}, {}, estimated, false};
  Series grip_true{"true grip force", {}, {}, truth, true};
  for (const DemoRow& r : rows) {
    pos.t_s.push_back(r.t_s);
    pos.value.push_back(r.position_error_m * 1e3);
    ang.t_s.push_back(r.t_s);
    ang.value.push_back(r.angle_error_deg);
    grip.t_s.push_back(r.t_s);
    grip.value.push_back(r.seen.squeeze ? *r.seen.squeeze * o.full_scale_n : nan);
    grip_true.t_s.push_back(r.t_s);
    grip_true.value.push_back(r.force_true_n);
  }
  panels.push_back(Panel{"position error", "mm", {std::move(pos)}, std::nullopt});
  panels.push_back(Panel{"rotation error", "deg", {std::move(ang)}, std::nullopt});
  panels.push_back(Panel{"grip force", "N", {std::move(grip_true), std::move(grip)}, std::nullopt});
  plot::TimeSeriesPlotParams params;
  params.title = "cubexr demo: simulated cube (motion " + o.motion + ", grip " + o.grip +
                 ", camera " + o.camera_profile +
                 ") through the OpenXR loader, test runtime and cubexr layer";
  plot::plot_time_series(path.string(), panels, params);
}

Json::Value summary_json(const DemoSummary& s, const fs::path& out) {
  Json::Value v(Json::objectValue);
  v["rows"] = Json::UInt64(s.rows);
  v["position_tracked_rows"] = Json::UInt64(s.position_tracked);
  v["orientation_valid_rows"] = Json::UInt64(s.orientation_valid);
  v["profile"] = s.profile ? Json::Value(*s.profile) : Json::Value();
  v["position_rms_mm"] = s.position_rms_mm;
  v["position_max_mm"] = s.position_max_mm;
  v["angle_rms_deg"] = s.angle_rms_deg;
  v["angle_max_deg"] = s.angle_max_deg;
  v["grip_force_rms_n"] = s.force_rms_n;
  v["plot"] = (out / "demo.png").string();
  v["csv"] = (out / "demo.csv").string();
  return v;
}

void run_demo(const DemoOptions& o) {
  keep_stdout_for_data();
  XrAppPaths paths;
  try {
    paths = resolve_xr_app_paths(o.runtime, o.probe, o.layer);
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  const fs::path out = fs::absolute(o.out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) fail(4, "cannot create --out " + out.string() + ": " + ec.message());

  SimRigParams sp;
  sp.motion = o.motion;
  sp.seed = o.seed;
  sp.grip = o.grip;
  sp.start_hold_s = o.hold_s;
  sp.name = "cubexr-demo";
  sp.camera_params.intrinsics_path = o.intrinsics;
  sp.camera_params.cube_path = o.cube;
  sp.camera_params.camera_profile = o.camera_profile;
  std::unique_ptr<SimRig> rig;
  try {
    rig = std::make_unique<SimRig>(sp);
  } catch (const std::exception& e) {
    fail(4, std::string("cannot start the simulated cube and camera: ") + e.what());
  }
  const fs::path config_path = out / "config.json";
  try {
    probe::write_json_file(config_path, layer_config(o, *rig, out));
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  if (!o.json) {
    std::printf("simulated cube %s at %s (motion %s, grip %s, seed %llu), camera %s (profile %s)\n",
                rig->device_id_string().c_str(), rig->endpoint().c_str(), o.motion.c_str(),
                o.grip.c_str(), static_cast<unsigned long long>(o.seed), rig->camera_url().c_str(),
                o.camera_profile.c_str());
    std::printf("application: %s through the OpenXR loader\n  runtime %s\n  layer   %s\n",
                paths.probe.c_str(), paths.runtime_manifest.c_str(),
                paths.layer_data_dir.empty() ? "the installed cubexr layer"
                                             : (paths.layer_data_dir + " (this build)").c_str());
    std::printf("  config  %s\n", config_path.c_str());
    std::fflush(stdout);
  }

  // In build-layer mode the loader's other search folders point at out/empty, so that an
  // installed copy of the layer (or any other implicit layer) stays out of the demo's chain.
  ProbeProcess::Env env;
  try {
    env = probe::layer_probe_env(paths.runtime_manifest, config_path.string(), paths.layer_data_dir,
                                 out / "empty");
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  char duration[32];
  std::snprintf(duration, sizeof duration, "%g", o.seconds);
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", o.rate_hz);
  install_interrupt_handler();
  ProbeProcess app(paths.probe,
                   {"--rate", rate, "--duration", duration, "--space", "STAGE", "--hand", "right"},
                   env, out.string());

  std::vector<DemoRow> rows;
  rows.reserve(static_cast<size_t>(o.seconds * o.rate_hz) + 64);
  std::optional<double> t0_s;
  double next_table_s = 0.0;
  std::optional<std::string> profile_seen;
  if (!o.json) print_table_header();
  bool running = true;
  bool stop_sent = false;
  while (running) {
    if (interrupted() && !stop_sent) {
      app.interrupt();
      stop_sent = true;
    }
    ProbeResult fresh;
    running = app.poll(fresh);
    for (const Json::Value& e : fresh.events) {
      if (!o.json) {
        std::printf("        interaction profile -> %s\n",
                    e["profile"].isString() ? e["profile"].asCString() : "(none)");
      }
    }
    for (const ProbeRow& seen : fresh.rows) {
      if (!t0_s) t0_s = seen.t_host_s;
      rows.push_back(compare(seen, *rig, *t0_s));
      if (seen.profile != profile_seen && !o.json && seen.profile) {
        std::printf("        application's profile: %s\n", seen.profile->c_str());
      }
      profile_seen = seen.profile;
      if (!o.json && rows.back().t_s >= next_table_s) {
        print_table_row(rows.back(), o.full_scale_n);
        next_table_s = rows.back().t_s + o.table_period_s;
      }
    }
    if (running) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const ProbeResult all = app.wait(std::chrono::seconds(10));
  // Lines written after the last poll: compared like the others.
  for (size_t i = rows.size(); i < all.rows.size(); ++i) {
    if (!t0_s) t0_s = all.rows[i].t_host_s;
    rows.push_back(compare(all.rows[i], *rig, *t0_s));
  }
  rig.reset();

  const DemoSummary s = summarise(rows, o.full_scale_n);
  if (!rows.empty()) {
    write_csv(out / "demo.csv", rows, o.full_scale_n);
    try {
      write_plot(out / "demo.png", rows, o);
    } catch (const std::exception& e) {
      fail(4, e.what());
    }
  }
  if (o.json) {
    Json::StreamWriterBuilder writer;
    writer["indentation"] = "";
    Json::Value summary = summary_json(s, out);
    summary["camera_profile"] = o.camera_profile;
    std::cout << Json::writeString(writer, summary) << "\n";
  } else {
    std::printf(
        "\n%zu rows; profile %s; position tracked in %zu (%.0f %%), orientation valid in %zu\n",
        s.rows, s.profile ? s.profile->c_str() : "(none)", s.position_tracked,
        s.rows ? 100.0 * static_cast<double>(s.position_tracked) / static_cast<double>(s.rows)
               : 0.0,
        s.orientation_valid);
    std::printf("pose vs truth (tracked rows): %.2f mm RMS (max %.2f), %.2f deg RMS (max %.2f)\n",
                s.position_rms_mm, s.position_max_mm, s.angle_rms_deg, s.angle_max_deg);
    std::printf("grip force (squeeze x %.0f N) vs truth: %.2f N RMS\n", o.full_scale_n,
                s.force_rms_n);
    std::printf("plot %s, rows %s, layer log %s\n", (out / "demo.png").c_str(),
                (out / "demo.csv").c_str(), (out / "layer.log").c_str());
  }
  if (all.exit_code != 0) {
    std::cerr << "cubexr demo: cubexr-probe exited with " << all.exit_code
              << " (its stderr: " << (out / "probe_stderr.txt").string() << ")\n"
              << all.err.substr(0, 2000);
    throw CLI::RuntimeError(all.exit_code > 0 ? all.exit_code : 1);
  }
  if (!s.profile || *s.profile != kCubeProfile || s.position_tracked == 0) {
    std::cerr << "cubexr demo: the application never saw the cube "
              << (s.profile ? "position-tracked" : "(no interaction profile)")
              << "; the layer's log: " << (out / "layer.log").string() << "\n";
    throw CLI::RuntimeError(1);
  }
}

}  // namespace

void register_demo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "The driver with no hardware: a simulated cube and camera, cubexr-probe through the OpenXR "
      "loader, the headless test runtime and the cubexr layer; a live table, then a PNG plot");
  cmd->add_option("--seconds", o->seconds, "How long the application runs")
      ->check(CLI::Range(3.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--motion", o->motion,
                  "Ground-truth motion of the simulated cube (a name or script:FILE.csv)")
      ->check(motion_check())
      ->capture_default_str();
  cmd->add_option("--grip", o->grip, "Grip-force profile")
      ->check(CLI::IsMember(choices(sim::GripProfile::names())))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the simulation")->capture_default_str();
  cmd->add_option("--hold", o->hold_s,
                  "The cube rests this long first (the tracker aligns its world meanwhile)")
      ->check(CLI::Range(1.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--rate", o->rate_hz, "Rows per second the application prints")
      ->check(CLI::Range(1.0, 240.0))
      ->capture_default_str();
  cmd->add_option("--table-period", o->table_period_s, "Seconds between rows of the live table")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--full-scale", o->full_scale_n, "Grip force read as squeeze 1.0, N")
      ->check(CLI::Range(1.0, 200.0))
      ->capture_default_str();
  cmd->add_option("--out", o->out_dir,
                  "Folder for demo.png, demo.csv, the layer's config.json and log, the probe's "
                  "output")
      ->capture_default_str();
  cmd->add_option("--intrinsics", o->intrinsics, "Intrinsics of the simulated camera")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--cube", o->cube, "Cube model (markers, IMU placement)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  add_camera_profile_option(*cmd, o->camera_profile);
  cmd->add_option("--runtime", o->runtime,
                  "OpenXR runtime manifest (XR_RUNTIME_JSON) with headless sessions; default: "
                  "this build's headless test runtime");
  cmd->add_option("--probe", o->probe, "The cubexr-probe executable; default: this build's");
  cmd->add_option("--layer", o->layer,
                  "Which cubexr layer the loader loads: build (this build tree's), installed "
                  "(install.sh / the package), auto (build when there is one)")
      ->check(CLI::IsMember({"auto", "build", "installed"}))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Print only a final JSON summary");
  cmd->callback(command_callback("demo", [o] { run_demo(*o); }));
}

}  // namespace cubexr::tools
