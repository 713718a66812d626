#include "core/force/force_calibration_file.hpp"

#include <json/json.h>

#include <cmath>
#include <set>
#include <sstream>

namespace cubexr::force {

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& key,
                       const std::string& expected) {
  imu::fail_calibration_key(source, key, expected);
}

double read_positive(const Json::Value& object, const char* name, const std::string& source,
                     const std::string& prefix) {
  const std::string key = prefix + name;
  if (!object.isMember(name)) fail(source, key, "this key to be present");
  const Json::Value& v = object[name];
  if (!v.isNumeric() || !std::isfinite(v.asDouble()) || !(v.asDouble() > 0.0)) {
    fail(source, key, "a positive finite number");
  }
  return v.asDouble();
}

}  // namespace

bool ForceCalibration::empty() const {
  for (const auto& c : channels) {
    if (c) return false;
  }
  return true;
}

std::array<FsrCalibration::Params, kForceChannels> ForceCalibration::params_or_default() const {
  std::array<FsrCalibration::Params, kForceChannels> params{};
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c]) params[c] = channels[c]->params;
  }
  return params;
}

ForceCalibration parse_force_calibration(const std::string& force_json, const std::string& source) {
  Json::CharReaderBuilder builder;
  Json::CharReaderBuilder::strictMode(&builder.settings_);
  Json::Value root;
  std::string errors;
  std::istringstream in(force_json);
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    throw imu::CalibrationFileError(source + ": key 'force': not valid JSON: " + errors);
  }
  if (!root.isObject()) fail(source, "force", "an object");
  imu::check_calibration_keys(root, source, "force.", {"channels"});
  if (!root.isMember("channels")) fail(source, "force.channels", "this key to be present");
  const Json::Value& list = root["channels"];
  if (!list.isArray()) fail(source, "force.channels", "an array of channel objects");
  ForceCalibration cal;
  for (Json::ArrayIndex i = 0; i < list.size(); ++i) {
    const std::string prefix = "force.channels[" + std::to_string(i) + "]";
    const Json::Value& entry = list[i];
    if (!entry.isObject()) fail(source, prefix, "an object");
    imu::check_calibration_keys(entry, source, prefix + ".",
               {"channel", "k_ohm", "exponent", "zero_ohm", "residual"});
    if (!entry.isMember("channel")) fail(source, prefix + ".channel", "this key to be present");
    const Json::Value& channel = entry["channel"];
    if (!channel.isInt() || channel.asInt() < 0 || channel.asInt() >= kForceChannels) {
      fail(source, prefix + ".channel", "an integer 0..2");
    }
    const auto c = static_cast<std::size_t>(channel.asInt());
    if (cal.channels[c]) {
      fail(source, prefix + ".channel",
           "each channel once (channel " + std::to_string(c) + " appears twice)");
    }
    ForceChannelCalibration ch;
    ch.params.k_ohm = read_positive(entry, "k_ohm", source, prefix + ".");
    ch.params.exponent = read_positive(entry, "exponent", source, prefix + ".");
    ch.params.zero_ohm = read_positive(entry, "zero_ohm", source, prefix + ".");
    if (entry.isMember("residual")) {
      const Json::Value& r = entry["residual"];
      if (!r.isNumeric() || !std::isfinite(r.asDouble()) || r.asDouble() < 0.0) {
        fail(source, prefix + ".residual", "a finite number >= 0");
      }
      ch.residual = r.asDouble();
    }
    cal.channels[c] = ch;
  }
  return cal;
}

std::string force_calibration_json(const ForceCalibration& calibration) {
  Json::Value root(Json::objectValue);
  Json::Value list(Json::arrayValue);
  for (std::size_t c = 0; c < calibration.channels.size(); ++c) {
    if (!calibration.channels[c]) continue;
    const ForceChannelCalibration& ch = *calibration.channels[c];
    Json::Value entry(Json::objectValue);
    entry["channel"] = static_cast<int>(c);
    entry["k_ohm"] = ch.params.k_ohm;
    entry["exponent"] = ch.params.exponent;
    entry["zero_ohm"] = ch.params.zero_ohm;
    entry["residual"] = ch.residual;
    list.append(entry);
  }
  root["channels"] = list;
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "";
  writer["precision"] = 17;
  return Json::writeString(writer, root);
}

ForceCalibration force_calibration_of(const imu::ImuCalibration& file, const std::string& source) {
  if (file.force_json.empty()) return ForceCalibration{};
  return parse_force_calibration(file.force_json, source);
}

void set_force_calibration(imu::ImuCalibration& file, const ForceCalibration& calibration) {
  file.force_json = calibration.empty() ? std::string() : force_calibration_json(calibration);
}

ForceCalibration load_force_calibration(const std::filesystem::path& path) {
  return force_calibration_of(imu::load_calibration(path), path.string());
}

}  // namespace cubexr::force
