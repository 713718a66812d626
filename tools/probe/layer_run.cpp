#include "tools/probe/layer_run.hpp"

#include <json/writer.h>

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace cubexr::tools::probe {

namespace fs = std::filesystem;

Json::Value pose_json(const Eigen::Isometry3d& T) {
  Json::Value v(Json::objectValue);
  const Eigen::Quaterniond q(T.rotation());
  for (int i = 0; i < 3; ++i) v["p"].append(T.translation()(i));
  for (double c : {q.w(), q.x(), q.y(), q.z()}) v["q"].append(c);
  return v;
}

Json::Value layer_config(const LayerConfigParams& p) {
  Json::Value c(Json::objectValue);
  if (!p.device.empty()) c["device"]["id"] = p.device;
  if (!p.camera.empty()) {
    c["camera"]["source"] = p.camera;
    c["camera"]["intrinsics"] = fs::absolute(p.intrinsics_path).string();
  }
  if (!p.cube_path.empty()) c["cube_model"] = fs::absolute(p.cube_path).string();
  if (p.T_S_C) {
    c["registration"]["reference_space"] = "STAGE";
    c["registration"]["T_S_C"] = pose_json(*p.T_S_C);
  }
  c["hand"] = p.hand;
  c["force"]["full_scale_n"] = p.full_scale_n;
  // The layer takes thresholds as fractions of the full scale, below 1 (a click must be reachable).
  if (p.click_press_n)
    c["force"]["press_threshold"] = std::min(0.95, *p.click_press_n / p.full_scale_n);
  if (p.click_release_n) {
    c["force"]["release_threshold"] = std::min(0.9, *p.click_release_n / p.full_scale_n);
  }
  c["tracker"]["load_device_calibration"] = p.load_device_calibration;
  c["log"]["level"] = "info";
  if (!p.log_file.empty()) c["log"]["file"] = p.log_file;
  return c;
}

void write_json_file(const fs::path& path, const Json::Value& value) {
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "  ";
  writer["precision"] = 12;
  std::ofstream out(path);
  out << Json::writeString(writer, value) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

ProbeProcess::Env layer_probe_env(const std::string& runtime_manifest,
                                  const std::string& config_path, const std::string& layer_data_dir,
                                  const fs::path& empty_dir) {
  ProbeProcess::Env env{{"XR_RUNTIME_JSON", runtime_manifest},
                        {"CUBEXR_LAYER_ENABLE", "1"},
                        {"CUBEXR_LAYER_DISABLE", std::nullopt}};
  if (!config_path.empty()) env.emplace_back("CUBEXR_CONFIG", config_path);
  if (!layer_data_dir.empty()) {
    std::error_code ec;
    fs::create_directories(empty_dir, ec);
    if (ec) throw std::runtime_error("cannot create " + empty_dir.string() + ": " + ec.message());
    env.emplace_back("XDG_DATA_HOME", layer_data_dir);
    env.emplace_back("XDG_DATA_DIRS", empty_dir.string());
    env.emplace_back("XDG_CONFIG_DIRS", empty_dir.string());
  }
  return env;
}

}  // namespace cubexr::tools::probe
