// `cubexr camsim`: makes a simulated camera stream (core/fusion/camera_stream_sim.hpp) from the
// optical reference of a BROAD-format recording (`ref_qw..qz` = q_W_I in ENU, `ref_px..pz` the
// marker position in m, NaN where the markers were lost): frames at a fixed rate with pose noise,
// a latency, drops and occlusion bursts, and with --exposure-ms motion-correlated losses (frames
// smeared beyond --max-smear-px lost, the others noisier with their smear), written as a camera
// CSV for `cubexr fuse`.
//
// Exit codes: 0 success; 1 no frame could be made (the reference has no rows with both a
// quaternion and a position); 4 bad arguments, an unreadable or malformed input, or an
// unwritable output.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/fusion/camera_stream_sim.hpp"
#include "core/fusion/fusion_metrics.hpp"
#include "core/imu/imu_csv.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

struct CamsimOptions {
  std::string reference_path;
  std::string out_path;
  double rate_hz = 30.0;
  double latency_ms = 40.0;
  double latency_jitter_ms = 0.0;
  double rot_deg = 0.7;
  std::string pos_mm = "2,8";
  double drop = 0.05;
  std::string occlude = "1.2,10";
  std::string depth_axis = "0,1,0";
  double exposure_ms = 0.0;
  double max_smear_px = 12.0;
  double distance_m = 0.5;
  double focal_px = 900.0;
  double extent_mm = 52.0;
  double smear_noise = 0.1;
  uint64_t seed = 1;
};

std::vector<double> parse_numbers(const std::string& option, const std::string& text, size_t count,
                                  const char* expected) {
  return number_list("camsim", option, text, count, expected);
}

void run_camsim(const CamsimOptions& o) {
  fusion::CameraStreamParams params;
  params.rate_hz = o.rate_hz;
  params.latency_s = o.latency_ms * 1e-3;
  params.latency_jitter_s = o.latency_jitter_ms * 1e-3;
  params.rotation_sigma_deg = o.rot_deg;
  const std::vector<double> pos = parse_numbers("--pos-mm", o.pos_mm, 2, "LATERAL,DEPTH (mm)");
  params.position_sigma_lateral_m = pos[0] * 1e-3;
  params.position_sigma_depth_m = pos[1] * 1e-3;
  params.drop_probability = o.drop;
  if (o.occlude == "0") {
    params.occlusion_duration_s = 0.0;
  } else {
    const std::vector<double> occ =
        parse_numbers("--occlude", o.occlude, 2, "DURATION_S,PERIOD_S, or 0 for none");
    params.occlusion_duration_s = occ[0];
    params.occlusion_period_s = occ[1];
  }
  const std::vector<double> axis = parse_numbers("--depth-axis", o.depth_axis, 3, "X,Y,Z");
  params.depth_axis_W = Eigen::Vector3d(axis[0], axis[1], axis[2]);
  params.exposure_s = o.exposure_ms * 1e-3;
  params.max_smear_px = o.max_smear_px;
  params.camera_distance_m = o.distance_m;
  params.focal_px = o.focal_px;
  params.body_extent_m = o.extent_mm * 1e-3;
  params.noise_growth_per_smear_px = o.smear_noise;
  params.seed = o.seed;

  std::vector<imu::ImuCsvRow> rows;
  try {
    rows = imu::read_imu_csv(o.reference_path);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot read --reference: ") + e.what());
  }
  const std::vector<fusion::ReferenceRow> reference = fusion::reference_rows(rows);
  if (std::none_of(reference.begin(), reference.end(),
                   [](const fusion::ReferenceRow& r) { return r.has_ref; })) {
    fail(kExitNoFrames, o.reference_path +
                            ": no row has a reference pose (columns ref_qw..ref_qz and "
                            "ref_px..ref_pz, not NaN)");
  }
  std::vector<fusion::CameraCsvRow> frames;
  try {
    frames = fusion::simulate_camera_stream(reference, params);
  } catch (const std::invalid_argument& e) {
    fail(kExitBadInput, std::string(e.what()) + " (in " + o.reference_path + ")");
  }
  if (frames.empty()) fail(kExitNoFrames, "no frame made from " + o.reference_path);
  try {
    fusion::write_camera_csv(o.out_path, frames);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot write --out: ") + e.what());
  }
  std::cerr << "cubexr camsim: " << frames.size() << " frames from " << rows.size()
            << " reference rows written to " << o.out_path << "\n";
}

}  // namespace

void register_camsim(CLI::App& app) {
  auto options = std::make_shared<CamsimOptions>();
  CLI::App* cmd = app.add_subcommand(
      "camsim",
      "Simulate a camera pose stream (rate, noise, latency, drops, occlusions) from the optical "
      "reference of a BROAD-format CSV");
  cmd->add_option("--reference", options->reference_path,
                  "BROAD-format CSV with ref_qw..ref_qz (q_W_I, ENU), ref_px..ref_pz (m) and "
                  "the IMU columns")
      ->required();
  cmd->add_option("--out", options->out_path,
                  "Camera CSV to write: t_s,arrival_s,px,py,pz,qw,qx,qy,qz")
      ->required();
  cmd->add_option("--rate", options->rate_hz, "Frame rate (Hz)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--latency-ms", options->latency_ms, "Arrival minus exposure (ms)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--latency-jitter-ms", options->latency_jitter_ms,
                  "Extra latency, uniform in [0, this] (ms)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--rot-deg", options->rot_deg, "Rotation noise sigma per axis (deg)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--pos-mm", options->pos_mm,
                  "Position noise sigmas LATERAL,DEPTH (mm): across and along the depth axis")
      ->capture_default_str();
  cmd->add_option("--depth-axis", options->depth_axis,
                  "The camera's optical axis in W (X,Y,Z; normalised; write --depth-axis=-1,0,0 "
                  "for a negative first value)")
      ->capture_default_str();
  cmd->add_option("--drop", options->drop, "Probability of dropping each frame")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--occlude", options->occlude,
                  "Occlusion bursts DURATION_S,PERIOD_S (mean time between starts, uniform "
                  "+-25%); 0: none")
      ->capture_default_str();
  cmd->add_option("--exposure-ms", options->exposure_ms,
                  "Exposure time (ms): motion blur from the reference's velocities; 0: none")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-smear-px", options->max_smear_px,
                  "Frames whose smear over the exposure exceeds this (px) are lost")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--distance-m", options->distance_m, "Camera-to-body distance for the smear (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--focal-px", options->focal_px, "Focal length for the smear (px)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--extent-mm", options->extent_mm,
                  "The body's extent for the rotational smear (mm; 52: a 60 mm cube's corners)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--smear-noise", options->smear_noise,
                  "Noise growth with the smear: every sigma x (1 + this * smear px)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Random seed (same seed, same stream)")
      ->capture_default_str();
  cmd->callback(command_callback("camsim", [options] { run_camsim(*options); }));
}

}  // namespace cubexr::tools
