#include "core/tracker/session_format.hpp"

#include <json/json.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <system_error>

#include "core/imu/csv_fields.hpp"
#include "core/imu/json_params.hpp"

namespace cubexr::tracker {

namespace {

// ---- formatting ----

void append_double(std::string& out, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
  out.append(buf, static_cast<size_t>(n));
}

void append_int(std::string& out, int64_t v) {
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, end);
}

void append_uint(std::string& out, uint64_t v) {
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, end);
}

// Seconds with nanosecond digits, exact for any host_ns.
void append_seconds(std::string& out, int64_t ns) {
  char buf[40];
  const int64_t whole = ns / 1'000'000'000;
  int64_t frac = ns % 1'000'000'000;
  const bool negative = ns < 0;
  if (frac < 0) frac = -frac;
  const int n = std::snprintf(buf, sizeof buf, "%s%lld.%09lld", negative && whole == 0 ? "-" : "",
                              static_cast<long long>(whole), static_cast<long long>(frac));
  out.append(buf, static_cast<size_t>(n));
}

struct Sep {
  std::string& out;
  bool first = true;
  Sep& d(double v) {
    comma();
    append_double(out, v);
    return *this;
  }
  Sep& i(int64_t v) {
    comma();
    append_int(out, v);
    return *this;
  }
  Sep& u(uint64_t v) {
    comma();
    append_uint(out, v);
    return *this;
  }
  Sep& b(bool v) {
    comma();
    out.push_back(v ? '1' : '0');
    return *this;
  }
  Sep& s(const char* v) {
    comma();
    out.append(v);
    return *this;
  }
  Sep& t(int64_t ns) {
    comma();
    append_seconds(out, ns);
    return *this;
  }
  Sep& pose(const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.rotation());
    return d(T.translation().x())
        .d(T.translation().y())
        .d(T.translation().z())
        .d(q.w())
        .d(q.x())
        .d(q.y())
        .d(q.z());
  }
  void end() { out.push_back('\n'); }
  void comma() {
    if (!first) out.push_back(',');
    first = false;
  }
};

// ---- reading ----

class CsvTable {
 public:
  explicit CsvTable(const std::filesystem::path& path) : path_(path.string()), in_(path) {
    if (!in_) throw SessionFormatError(path_ + ": cannot read");
    if (!std::getline(in_, line_)) throw SessionFormatError(path_ + ": empty (no header line)");
    imu::split_csv_fields(line_, fields_);
    for (size_t c = 0; c < fields_.size(); ++c) {
      columns_.emplace(std::string(imu::trim_csv_field(fields_[c])), c);
    }
    header_ = line_;
  }

  // The column's index; throws naming the column when the header lacks it.
  size_t column(const char* name) const {
    const auto it = columns_.find(name);
    if (it == columns_.end()) {
      throw SessionFormatError(path_ + ": line 1: no column '" + name + "' in the header");
    }
    return it->second;
  }
  bool has(const char* name) const { return columns_.count(name) != 0; }

  // The next non-empty row; false at the end.
  bool next() {
    while (std::getline(in_, line_)) {
      ++line_no_;
      if (imu::trim_csv_field(line_).empty()) continue;
      imu::split_csv_fields(line_, fields_);
      if (fields_.size() < columns_.size()) {
        fail("expected " + std::to_string(columns_.size()) + " fields, found " +
             std::to_string(fields_.size()));
      }
      return true;
    }
    return false;
  }

  double number(size_t c, const char* name) const {
    return imu::parse_csv_number(fields_[c], path_, line_no_, name);
  }
  int64_t integer(size_t c, const char* name) const {
    const std::string_view f = imu::trim_csv_field(fields_[c]);
    int64_t v = 0;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || end != f.data() + f.size()) {
      fail(std::string("column '") + name + "': '" + std::string(f) + "' is not an integer");
    }
    return v;
  }
  uint64_t count(size_t c, const char* name) const {
    const int64_t v = integer(c, name);
    if (v < 0) fail(std::string("column '") + name + "': expected >= 0");
    return static_cast<uint64_t>(v);
  }
  bool flag(size_t c, const char* name) const {
    const int64_t v = integer(c, name);
    if (v != 0 && v != 1) fail(std::string("column '") + name + "': expected 0 or 1");
    return v == 1;
  }
  std::string_view text(size_t c) const { return imu::trim_csv_field(fields_[c]); }
  [[noreturn]] void fail(const std::string& what) const {
    throw SessionFormatError(path_ + ":" + std::to_string(line_no_) + ": " + what);
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::string line_, header_;
  std::vector<std::string_view> fields_;
  std::map<std::string, size_t> columns_;
  size_t line_no_ = 1;
};

Eigen::Isometry3d read_pose(const CsvTable& t, const std::array<size_t, 7>& c, const char* what) {
  Eigen::Quaterniond q(t.number(c[3], what), t.number(c[4], what), t.number(c[5], what),
                       t.number(c[6], what));
  if (!(q.norm() > 0.5 && q.norm() < 1.5))
    t.fail(std::string(what) + ": the quaternion is not a rotation");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() =
      Eigen::Vector3d(t.number(c[0], what), t.number(c[1], what), t.number(c[2], what));
  return T;
}

std::array<size_t, 7> pose_columns(const CsvTable& t, const std::string& prefix) {
  std::array<size_t, 7> c{};
  const char* names[7] = {"px", "py", "pz", "qw", "qx", "qy", "qz"};
  for (size_t k = 0; k < 7; ++k) c[k] = t.column((prefix + names[k]).c_str());
  return c;
}

// ---- session.json ----

[[noreturn]] void fail_key(const std::string& file, const std::string& key,
                           const std::string& expected) {
  throw SessionFormatError(file + ": key '" + key + "': expected " + expected);
}

void check_keys(const Json::Value& object, const std::string& file, const std::string& prefix,
                const std::set<std::string>& allowed) {
  for (const std::string& key : object.getMemberNames()) {
    if (allowed.count(key) == 0) fail_key(file, prefix + key, "no such key (unknown)");
  }
}

const Json::Value& member(const Json::Value& object, const char* key, const std::string& file,
                          const std::string& prefix, Json::ValueType type, const char* expected) {
  if (!object.isMember(key)) fail_key(file, prefix + key, std::string(expected) + " (missing)");
  const Json::Value& v = object[key];
  const bool ok = type == Json::objectValue    ? v.isObject()
                  : type == Json::stringValue  ? v.isString()
                  : type == Json::booleanValue ? v.isBool()
                  : type == Json::arrayValue   ? v.isArray()
                                               : v.isNumeric();
  if (!ok) fail_key(file, prefix + key, expected);
  return v;
}

uint64_t read_uint(const Json::Value& object, const char* key, const std::string& file,
                   const std::string& prefix, uint64_t max = UINT64_MAX) {
  const Json::Value& v =
      member(object, key, file, prefix, Json::uintValue, "a non-negative integer");
  if (!v.isUInt64() || v.asUInt64() > max) {
    fail_key(file, prefix + key, "a non-negative integer up to " + std::to_string(max));
  }
  return v.asUInt64();
}

Json::Value pose_json(const Eigen::Isometry3d& T) {
  Json::Value v(Json::objectValue);
  const Eigen::Quaterniond q(T.rotation());
  Json::Value p(Json::arrayValue), qa(Json::arrayValue);
  for (int k = 0; k < 3; ++k) p.append(T.translation()[k]);
  qa.append(q.w());
  qa.append(q.x());
  qa.append(q.y());
  qa.append(q.z());
  v["p"] = p;
  v["q_wxyz"] = qa;
  return v;
}

Eigen::Isometry3d pose_from_json(const Json::Value& v, const std::string& file,
                                 const std::string& key) {
  if (!v.isObject()) fail_key(file, key, "an object {\"p\": [x, y, z], \"q_wxyz\": [w, x, y, z]}");
  check_keys(v, file, key + ".", {"p", "q_wxyz"});
  const Json::Value& p = v["p"];
  const Json::Value& q = v["q_wxyz"];
  if (!p.isArray() || p.size() != 3) fail_key(file, key + ".p", "an array of 3 numbers (m)");
  if (!q.isArray() || q.size() != 4) fail_key(file, key + ".q_wxyz", "an array of 4 numbers");
  for (Json::ArrayIndex k = 0; k < 3; ++k) {
    if (!p[k].isNumeric()) fail_key(file, key + ".p", "an array of 3 numbers (m)");
  }
  for (Json::ArrayIndex k = 0; k < 4; ++k) {
    if (!q[k].isNumeric()) fail_key(file, key + ".q_wxyz", "an array of 4 numbers");
  }
  Eigen::Quaterniond quat(q[0].asDouble(), q[1].asDouble(), q[2].asDouble(), q[3].asDouble());
  if (!(quat.norm() > 0.5 && quat.norm() < 1.5))
    fail_key(file, key + ".q_wxyz", "a unit quaternion");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = quat.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[0].asDouble(), p[1].asDouble(), p[2].asDouble());
  return T;
}

Json::Value tracker_json(const TrackerParams& p) {
  Json::Value t(Json::objectValue);
  t["fusion_mode"] = p.fusion_mode;
  t["attitude_filter"] = p.attitude_filter;
  t["tracking_timeout_s"] = p.tracking_timeout_s;
  t["inertial_limit_s"] = p.inertial_limit_s;
  t["rest_gyro_bias"] = p.rest_gyro_bias;
  t["rest_gyro_bias_delay_s"] = p.rest_gyro_bias_delay_s;
  t["max_imu_gap_s"] = p.max_imu_gap_s;
  t["device_lost_after_s"] = p.device_lost_after_s;
  Json::Value g(Json::objectValue);
  g["tau_s"] = p.grip.tau_s;
  g["full_scale_n"] = p.grip.full_scale_n;
  g["press_threshold"] = p.grip.press_threshold;
  g["release_threshold"] = p.grip.release_threshold;
  g["timeout_s"] = p.grip.timeout_s;
  g["max_excess_v"] = p.grip.max_excess_v;
  t["grip"] = g;
  return t;
}

TrackerParams tracker_from_json(const Json::Value& t, const std::string& file) {
  TrackerParams p;
  if (!t.isObject()) fail_key(file, "tracker", "an object");
  const std::string prefix = "tracker.";
  if (t.isMember("fusion_mode")) {
    p.fusion_mode =
        member(t, "fusion_mode", file, prefix, Json::stringValue, "a string").asString();
  }
  if (t.isMember("attitude_filter")) {
    p.attitude_filter =
        member(t, "attitude_filter", file, prefix, Json::stringValue, "a string").asString();
  }
  Json::Value numbers(Json::objectValue);
  for (const std::string& key : t.getMemberNames()) {
    if (key != "fusion_mode" && key != "attitude_filter" && key != "grip") numbers[key] = t[key];
  }
  try {
    imu::JsonParamsReader r(&numbers, file + ": key 'tracker'");
    r.read_number("tracking_timeout_s", p.tracking_timeout_s, 1e-3, 60.0);
    r.read_number("inertial_limit_s", p.inertial_limit_s, 1e-3, 3600.0);
    r.read_bool("rest_gyro_bias", p.rest_gyro_bias);
    r.read_number("rest_gyro_bias_delay_s", p.rest_gyro_bias_delay_s, 0.0, 0.7);
    r.read_number("max_imu_gap_s", p.max_imu_gap_s, 1e-3, 60.0);
    r.read_number("device_lost_after_s", p.device_lost_after_s, 1e-3, 60.0);
    r.finish();
    if (t.isMember("grip")) {
      imu::JsonParamsReader g(&t["grip"], file + ": key 'tracker.grip'");
      g.read_number("tau_s", p.grip.tau_s, 0.0, 10.0);
      g.read_number("full_scale_n", p.grip.full_scale_n, 1e-3, 1e4);
      g.read_number("press_threshold", p.grip.press_threshold, 0.0, 1.0);
      g.read_number("release_threshold", p.grip.release_threshold, 0.0, 1.0);
      g.read_number("timeout_s", p.grip.timeout_s, 1e-3, 60.0);
      g.read_number("max_excess_v", p.grip.max_excess_v, 0.0, 10.0);
      g.finish();
    }
  } catch (const std::invalid_argument& e) {
    throw SessionFormatError(e.what());
  }
  return p;
}

// The file a key names, next to session.json, read by `load`; its errors name the key.
template <typename Load>
auto load_named_file(const Json::Value& object, const char* key, const std::filesystem::path& dir,
                     const std::string& file, const std::string& prefix, Load load) {
  const std::string name =
      member(object, key, file, prefix, Json::stringValue, "a file name").asString();
  try {
    return load((dir / name).string());
  } catch (const std::exception& e) {
    throw SessionFormatError(file + ": key '" + prefix + key + "': " + e.what());
  }
}

Json::StreamWriterBuilder json_writer() {
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "  ";
  writer["precision"] = 17;
  return writer;
}

// `text` into `path` whole or not at all: written beside it and renamed over it, so that a full
// disk leaves the previous file as it was instead of an empty one.
void replace_file(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path partial = path.string() + ".partial";
  std::FILE* out = std::fopen(partial.c_str(), "w");
  if (!out) throw SessionFormatError(path.string() + ": cannot create: " + os_error_text(errno));
  errno = 0;
  bool written =
      std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0;
  int error = errno;
  if (std::fclose(out) != 0 && written) {
    written = false;
    error = errno;
  }
  std::error_code ec;
  if (written) {
    std::filesystem::rename(partial, path, ec);
    if (!ec) return;
  }
  std::error_code ignored;  // the error worth reporting is the one above
  std::filesystem::remove(partial, ignored);
  throw SessionFormatError(path.string() +
                           ": cannot write: " + (written ? ec.message() : os_error_text(error)));
}

}  // namespace

std::string os_error_text(int error) {
  return error != 0 ? std::generic_category().message(error) : std::string("write failed");
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::optional<protocol::LinkState> parse_link_state(std::string_view name) {
  using protocol::LinkState;
  for (const LinkState s :
       {LinkState::kIdle, LinkState::kDiscovering, LinkState::kBinding, LinkState::kBound,
        LinkState::kStreaming, LinkState::kHalted, LinkState::kLost, LinkState::kRejected,
        LinkState::kTerminated, LinkState::kStopped}) {
    if (name == protocol::to_string(s)) return s;
  }
  return std::nullopt;
}

void write_session_info(const std::filesystem::path& dir, const SessionInfo& info) {
  write_session_json(dir, info);
  try {
    if (info.intrinsics)
      vision::save_intrinsics((dir / kSessionIntrinsics).string(), *info.intrinsics);
    replace_file(dir / kSessionCube,
                 Json::writeString(json_writer(), vision::cube_model_to_json(info.model)) + "\n");
  } catch (const SessionFormatError&) {
    throw;
  } catch (const std::exception& e) {
    throw SessionFormatError(e.what());
  }
}

void write_session_json(const std::filesystem::path& dir, const SessionInfo& info) {
  const std::string file = (dir / kSessionJson).string();
  Json::Value root(Json::objectValue);
  root["format"] = "cubexr-session";
  root["version"] = SessionInfo::kVersion;
  root["created_utc"] = info.created_utc.empty() ? utc_now_iso8601() : info.created_utc;
  root["source"] = info.source;
  if (info.has_device) {
    Json::Value d(Json::objectValue);
    d["id"] = info.device.id;
    d["name"] = info.device.name;
    d["firmware"] = info.device.firmware;
    d["boot_id"] = static_cast<Json::UInt64>(info.device.boot_id);
    d["imu_rate_hz"] = static_cast<Json::UInt64>(info.device.hello.imu_rate_hz);
    d["mag_rate_hz"] = static_cast<Json::UInt64>(info.device.hello.mag_rate_hz);
    d["force_rate_hz"] = static_cast<Json::UInt64>(info.device.hello.force_rate_hz);
    d["supply_mv"] = static_cast<Json::UInt64>(info.device.hello.supply_mv);
    d["divider_ohm"] = static_cast<Json::UInt64>(info.device.hello.divider_ohm);
    d["known_after_imu"] = static_cast<Json::UInt64>(info.device_after_imu);
    root["device"] = d;
  }
  if (info.calibration) {
    Json::CharReaderBuilder builder;
    Json::Value calibration;
    std::string errors;
    std::istringstream in(imu::to_json(*info.calibration));
    if (!Json::parseFromStream(builder, in, &calibration, &errors)) {
      throw SessionFormatError(file + ": the calibration could not be serialised: " + errors);
    }
    root["calibration"] = calibration;
  }
  root["tracker"] = tracker_json(info.tracker);
  Json::Value camera(Json::objectValue);
  camera["present"] = info.has_camera;
  camera["source"] = info.camera_source;
  camera["frames"] = info.has_frames;
  if (info.intrinsics) camera["intrinsics_file"] = kSessionIntrinsics;
  root["camera"] = camera;
  root["cube_model_file"] = kSessionCube;
  if (info.simulation) {
    Json::Value s(Json::objectValue);
    s["motion"] = info.simulation->motion;
    s["seed"] = static_cast<Json::UInt64>(info.simulation->seed);
    s["grip"] = info.simulation->grip;
    s["T_C_W"] = pose_json(info.simulation->T_C_W);
    root["simulation"] = s;
  }
  const SessionCounts& c = info.counts;
  Json::Value counts(Json::objectValue);
  counts["imu"] = static_cast<Json::UInt64>(c.imu);
  counts["force"] = static_cast<Json::UInt64>(c.force);
  counts["detections"] = static_cast<Json::UInt64>(c.detections);
  counts["link"] = static_cast<Json::UInt64>(c.link);
  counts["poses"] = static_cast<Json::UInt64>(c.poses);
  counts["frames"] = static_cast<Json::UInt64>(c.frames);
  counts["truth"] = static_cast<Json::UInt64>(c.truth);
  counts["dropped_imu"] = static_cast<Json::UInt64>(c.dropped_imu);
  counts["dropped_force"] = static_cast<Json::UInt64>(c.dropped_force);
  counts["dropped_detections"] = static_cast<Json::UInt64>(c.dropped_detections);
  counts["dropped_poses"] = static_cast<Json::UInt64>(c.dropped_poses);
  counts["dropped_frames"] = static_cast<Json::UInt64>(c.dropped_frames);
  root["counts"] = counts;
  root["duration_s"] = info.duration_s;
  if (!info.incomplete.empty()) root["incomplete"] = info.incomplete;
  replace_file(file, Json::writeString(json_writer(), root) + "\n");
}

SessionInfo read_session_info(const std::filesystem::path& dir) {
  const std::string file = (dir / kSessionJson).string();
  std::ifstream in(file);
  if (!in) throw SessionFormatError(file + ": cannot read (not a session directory?)");
  Json::CharReaderBuilder builder;
  builder["collectComments"] = false;
  Json::Value root;
  std::string errors;
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    throw SessionFormatError(file + ": not valid JSON: " + errors);
  }
  if (!root.isObject()) throw SessionFormatError(file + ": expected a JSON object");
  check_keys(root, file, "",
             {"format", "version", "created_utc", "source", "device", "calibration", "tracker",
              "camera", "cube_model_file", "simulation", "counts", "duration_s", "incomplete"});
  if (member(root, "format", file, "", Json::stringValue, "\"cubexr-session\"").asString() !=
      "cubexr-session") {
    fail_key(file, "format", "\"cubexr-session\"");
  }
  if (read_uint(root, "version", file, "") != static_cast<uint64_t>(SessionInfo::kVersion)) {
    fail_key(file, "version",
             std::to_string(SessionInfo::kVersion) + " (the version this build reads)");
  }
  SessionInfo info;
  if (root.isMember("created_utc")) {
    info.created_utc =
        member(root, "created_utc", file, "", Json::stringValue, "a string").asString();
  }
  info.source = member(root, "source", file, "", Json::stringValue, "\"device\" or \"simulation\"")
                    .asString();
  if (info.source != "device" && info.source != "simulation") {
    fail_key(file, "source", "\"device\" or \"simulation\"");
  }
  if (root.isMember("device")) {
    const Json::Value& d = member(root, "device", file, "", Json::objectValue, "an object");
    const std::string p = "device.";
    check_keys(d, file, p,
               {"id", "name", "firmware", "boot_id", "imu_rate_hz", "mag_rate_hz", "force_rate_hz",
                "supply_mv", "divider_ohm", "known_after_imu"});
    info.has_device = true;
    info.device.known = true;
    info.device.id = member(d, "id", file, p, Json::stringValue, "a string").asString();
    if (d.isMember("name"))
      info.device.name = member(d, "name", file, p, Json::stringValue, "a string").asString();
    if (d.isMember("firmware")) {
      info.device.firmware =
          member(d, "firmware", file, p, Json::stringValue, "a string").asString();
    }
    if (d.isMember("boot_id"))
      info.device.boot_id = static_cast<uint32_t>(read_uint(d, "boot_id", file, p, UINT32_MAX));
    auto u16 = [&](const char* key) {
      return d.isMember(key) ? static_cast<uint16_t>(read_uint(d, key, file, p, 65535))
                             : uint16_t{0};
    };
    info.device.hello.imu_rate_hz = u16("imu_rate_hz");
    info.device.hello.mag_rate_hz = u16("mag_rate_hz");
    info.device.hello.force_rate_hz = u16("force_rate_hz");
    info.device.hello.supply_mv = u16("supply_mv");
    if (d.isMember("divider_ohm")) {
      info.device.hello.divider_ohm =
          static_cast<uint32_t>(read_uint(d, "divider_ohm", file, p, UINT32_MAX));
    }
    if (d.isMember("known_after_imu"))
      info.device_after_imu = read_uint(d, "known_after_imu", file, p);
  }
  if (root.isMember("calibration")) {
    const Json::Value& c = member(root, "calibration", file, "", Json::objectValue, "an object");
    Json::StreamWriterBuilder writer;
    writer["precision"] = 17;
    try {
      info.calibration =
          imu::parse_calibration(Json::writeString(writer, c), file + ": key 'calibration'");
    } catch (const std::exception& e) {
      throw SessionFormatError(e.what());
    }
  }
  if (root.isMember("tracker")) info.tracker = tracker_from_json(root["tracker"], file);
  if (root.isMember("camera")) {
    const Json::Value& c = member(root, "camera", file, "", Json::objectValue, "an object");
    check_keys(c, file, "camera.", {"present", "source", "frames", "intrinsics_file"});
    if (c.isMember("present"))
      info.has_camera =
          member(c, "present", file, "camera.", Json::booleanValue, "true or false").asBool();
    if (c.isMember("source"))
      info.camera_source =
          member(c, "source", file, "camera.", Json::stringValue, "a string").asString();
    if (c.isMember("frames"))
      info.has_frames =
          member(c, "frames", file, "camera.", Json::booleanValue, "true or false").asBool();
    if (c.isMember("intrinsics_file")) {
      info.intrinsics =
          load_named_file(c, "intrinsics_file", dir, file, "camera.", vision::load_intrinsics);
    }
  }
  if (root.isMember("cube_model_file")) {
    info.model = load_named_file(root, "cube_model_file", dir, file, "", vision::load_cube_model);
  }
  if (root.isMember("simulation")) {
    const Json::Value& s = member(root, "simulation", file, "", Json::objectValue, "an object");
    check_keys(s, file, "simulation.", {"motion", "seed", "grip", "T_C_W"});
    SessionSimulation sim;
    sim.motion =
        member(s, "motion", file, "simulation.", Json::stringValue, "a motion name").asString();
    sim.seed = read_uint(s, "seed", file, "simulation.");
    if (s.isMember("grip"))
      sim.grip = member(s, "grip", file, "simulation.", Json::stringValue, "a string").asString();
    if (s.isMember("T_C_W")) sim.T_C_W = pose_from_json(s["T_C_W"], file, "simulation.T_C_W");
    info.simulation = sim;
  }
  if (root.isMember("counts")) {
    const Json::Value& c = member(root, "counts", file, "", Json::objectValue, "an object");
    const std::string p = "counts.";
    check_keys(c, file, p,
               {"imu", "force", "detections", "link", "poses", "frames", "truth", "dropped_imu",
                "dropped_force", "dropped_detections", "dropped_poses", "dropped_frames"});
    auto get = [&](const char* key, uint64_t& v) {
      if (c.isMember(key)) v = read_uint(c, key, file, p);
    };
    SessionCounts& n = info.counts;
    get("imu", n.imu);
    get("force", n.force);
    get("detections", n.detections);
    get("link", n.link);
    get("poses", n.poses);
    get("frames", n.frames);
    get("truth", n.truth);
    get("dropped_imu", n.dropped_imu);
    get("dropped_force", n.dropped_force);
    get("dropped_detections", n.dropped_detections);
    get("dropped_poses", n.dropped_poses);
    get("dropped_frames", n.dropped_frames);
  }
  if (root.isMember("duration_s")) {
    info.duration_s =
        member(root, "duration_s", file, "", Json::realValue, "a number (s)").asDouble();
  }
  if (root.isMember("incomplete")) {
    info.incomplete =
        member(root, "incomplete", file, "", Json::stringValue, "a string (why)").asString();
  }
  return info;
}

// ---- rows ----

const char* imu_csv_header() {
  return "t_s,host_ns,device_us,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,mag_valid,"
         "temp_c,temp_valid,saturated";
}

void append_imu_row(std::string& out, const protocol::ImuSample& s) {
  Sep r{out};
  r.t(s.host_time_ns).i(s.host_time_ns).i(s.device_time_us);
  for (const double v : s.gyr_rad_s) r.d(v);
  for (const double v : s.acc_m_s2) r.d(v);
  for (const double v : s.mag_uT) r.d(v);
  r.b(s.mag_valid).d(s.temp_c).b(s.temp_valid).b(s.saturated).end();
}

const char* force_csv_header() {
  return "t_s,host_ns,device_us,channel,volts,adc,after_imu";
}

void append_force_row(std::string& out, const ForceRecord& f) {
  Sep r{out};
  r.t(f.sample.host_time_ns)
      .i(f.sample.host_time_ns)
      .i(f.sample.device_time_us)
      .u(f.sample.channel)
      .d(f.sample.volts)
      .u(f.sample.adc)
      .u(f.after_imu)
      .end();
}

namespace {
constexpr int kCovarianceTerms = 21;  // the upper triangle of the 6x6, row by row
}

const char* detections_csv_header() {
  return "frame,exposure_ns,arrival_ns,ok,px,py,pz,qw,qx,qy,qz,has_covariance,"
         "c00,c01,c02,c03,c04,c05,c11,c12,c13,c14,c15,c22,c23,c24,c25,c33,c34,c35,c44,c45,c55,"
         "tracking_mode,full_frame_fallback,after_imu";
}

void append_detection_row(std::string& out, const DetectionRecord& d) {
  const CameraObservation& o = d.observation;
  Sep r{out};
  r.u(o.frame_index).i(o.t_exposure_ns).i(o.t_arrival_ns).b(o.ok);
  r.d(o.p_C_B.x()).d(o.p_C_B.y()).d(o.p_C_B.z());
  r.d(o.q_C_B.w()).d(o.q_C_B.x()).d(o.q_C_B.y()).d(o.q_C_B.z());
  r.b(o.has_covariance);
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) r.d(o.has_covariance ? o.covariance(i, j) : 0.0);
  }
  r.b(o.tracking_mode).b(o.fell_back_to_full_frame).u(d.after_imu).end();
}

const char* link_csv_header() {
  return "t_s,host_ns,state,after_imu";
}

void append_link_row(std::string& out, const LinkRecord& l) {
  Sep r{out};
  r.t(l.t_ns).i(l.t_ns).s(protocol::to_string(l.link)).u(l.after_imu).end();
}

const char* poses_csv_header() {
  return "t_s,host_ns,sequence,state,orientation_valid,orientation_tracked,position_valid,"
         "position_tracked,heading_from_camera,world_aligned,px,py,pz,qw,qx,qy,qz,vx,vy,vz,wx,wy,"
         "wz,"
         "position_sigma_m,orientation_sigma_rad,last_camera_exposure_ns,"
         "c_px,c_py,c_pz,c_qw,c_qx,c_qy,c_qz,squeeze,force_above_click,click,force_stale,"
         "grip_force_n,f0_n,f1_n,f2_n";
}

void append_pose_row(std::string& out, const PoseSnapshot& s) {
  Sep r{out};
  r.t(s.t_ns).i(s.t_ns).u(s.sequence).s(to_string(s.state));
  r.b(s.orientation_valid).b(s.orientation_tracked).b(s.position_valid).b(s.position_tracked);
  r.b(s.heading_from_camera).b(s.world_aligned);
  for (const double v : s.p_W_B) r.d(v);
  for (const double v : s.q_W_B) r.d(v);
  for (const double v : s.v_W_B) r.d(v);
  for (const double v : s.w_B) r.d(v);
  r.d(s.position_sigma_m).d(s.orientation_sigma_rad).i(s.last_camera_exposure_ns);
  // The cube in the camera frame (what the truth of a simulated session is compared with).
  r.pose(s.T_C_W() * s.T_W_B());
  r.d(s.squeeze).d(s.force_above_click).b(s.click).b(s.force_stale).d(s.grip_force_n);
  for (const double v : s.channel_force_n) r.d(v);
  r.end();
}

const char* truth_csv_header() {
  return "t_s,host_ns,px,py,pz,qw,qx,qy,qz,c_px,c_py,c_pz,c_qw,c_qx,c_qy,c_qz,grip_force_n,f0_n,f1_"
         "n,"
         "f2_n";
}

void append_truth_row(std::string& out, const TruthRecord& t) {
  Sep r{out};
  r.t(t.t_ns).i(t.t_ns).pose(t.T_W_B).pose(t.T_C_B).d(t.grip_force_n);
  for (const double v : t.channel_force_n) r.d(v);
  r.end();
}

std::vector<protocol::ImuSample> read_imu_records(const std::filesystem::path& path) {
  CsvTable t(path);
  const size_t c_ns = t.column("host_ns"), c_dev = t.column("device_us");
  const char* vec_names[9] = {"gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y",
                              "acc_z", "mag_x", "mag_y", "mag_z"};
  std::array<size_t, 9> c_vec{};
  for (size_t k = 0; k < 9; ++k) c_vec[k] = t.column(vec_names[k]);
  const size_t c_mv = t.column("mag_valid"), c_temp = t.column("temp_c"),
               c_tv = t.column("temp_valid"), c_sat = t.column("saturated");
  std::vector<protocol::ImuSample> rows;
  while (t.next()) {
    protocol::ImuSample s;
    s.host_time_ns = t.integer(c_ns, "host_ns");
    s.device_time_us = t.integer(c_dev, "device_us");
    for (size_t k = 0; k < 3; ++k) {
      s.gyr_rad_s[k] = t.number(c_vec[k], vec_names[k]);
      s.acc_m_s2[k] = t.number(c_vec[3 + k], vec_names[3 + k]);
      s.mag_uT[k] = t.number(c_vec[6 + k], vec_names[6 + k]);
    }
    s.mag_valid = t.flag(c_mv, "mag_valid");
    s.temp_c = t.number(c_temp, "temp_c");
    s.temp_valid = t.flag(c_tv, "temp_valid");
    s.saturated = t.flag(c_sat, "saturated");
    rows.push_back(s);
  }
  return rows;
}

std::vector<ForceRecord> read_force_records(const std::filesystem::path& path) {
  CsvTable t(path);
  const size_t c_ns = t.column("host_ns"), c_dev = t.column("device_us"),
               c_ch = t.column("channel"), c_v = t.column("volts"), c_adc = t.column("adc"),
               c_after = t.column("after_imu");
  std::vector<ForceRecord> rows;
  while (t.next()) {
    ForceRecord r;
    r.sample.host_time_ns = t.integer(c_ns, "host_ns");
    r.sample.device_time_us = t.integer(c_dev, "device_us");
    const int64_t channel = t.integer(c_ch, "channel");
    if (channel < 0 || channel > 3) t.fail("column 'channel': expected 0..3");
    r.sample.channel = static_cast<uint8_t>(channel);
    r.sample.volts = t.number(c_v, "volts");
    const int64_t adc = t.integer(c_adc, "adc");
    if (adc < 0 || adc > 65535) t.fail("column 'adc': expected 0..65535");
    r.sample.adc = static_cast<uint16_t>(adc);
    r.after_imu = t.count(c_after, "after_imu");
    rows.push_back(r);
  }
  return rows;
}

std::vector<DetectionRecord> read_detection_records(const std::filesystem::path& path) {
  CsvTable t(path);
  const size_t c_frame = t.column("frame"), c_exp = t.column("exposure_ns"),
               c_arr = t.column("arrival_ns"), c_ok = t.column("ok"),
               c_hc = t.column("has_covariance"), c_tm = t.column("tracking_mode"),
               c_fb = t.column("full_frame_fallback"), c_after = t.column("after_imu");
  const std::array<size_t, 7> c_pose = pose_columns(t, "");
  std::array<size_t, kCovarianceTerms> c_cov{};
  std::array<std::string, kCovarianceTerms> cov_names;
  {
    size_t k = 0;
    for (int i = 0; i < 6; ++i) {
      for (int j = i; j < 6; ++j, ++k) {
        cov_names[k] = "c" + std::to_string(i) + std::to_string(j);
        c_cov[k] = t.column(cov_names[k].c_str());
      }
    }
  }
  std::vector<DetectionRecord> rows;
  while (t.next()) {
    DetectionRecord r;
    CameraObservation& o = r.observation;
    o.frame_index = t.count(c_frame, "frame");
    o.t_exposure_ns = t.integer(c_exp, "exposure_ns");
    o.t_arrival_ns = t.integer(c_arr, "arrival_ns");
    o.ok = t.flag(c_ok, "ok");
    // The quaternion as written (not normalised: a replay must see the very numbers).
    o.p_C_B = Eigen::Vector3d(t.number(c_pose[0], "px"), t.number(c_pose[1], "py"),
                              t.number(c_pose[2], "pz"));
    o.q_C_B = Eigen::Quaterniond(t.number(c_pose[3], "qw"), t.number(c_pose[4], "qx"),
                                 t.number(c_pose[5], "qy"), t.number(c_pose[6], "qz"));
    o.has_covariance = t.flag(c_hc, "has_covariance");
    if (o.has_covariance) {
      size_t k = 0;
      for (int i = 0; i < 6; ++i) {
        for (int j = i; j < 6; ++j, ++k) {
          const double v = t.number(c_cov[k], cov_names[k].c_str());
          o.covariance(i, j) = v;
          o.covariance(j, i) = v;
        }
      }
    }
    o.tracking_mode = t.flag(c_tm, "tracking_mode");
    o.fell_back_to_full_frame = t.flag(c_fb, "full_frame_fallback");
    r.after_imu = t.count(c_after, "after_imu");
    rows.push_back(r);
  }
  return rows;
}

std::vector<LinkRecord> read_link_records(const std::filesystem::path& path) {
  CsvTable t(path);
  const size_t c_ns = t.column("host_ns"), c_state = t.column("state"),
               c_after = t.column("after_imu");
  std::vector<LinkRecord> rows;
  while (t.next()) {
    LinkRecord r;
    r.t_ns = t.integer(c_ns, "host_ns");
    const auto state = parse_link_state(t.text(c_state));
    if (!state)
      t.fail("column 'state': '" + std::string(t.text(c_state)) + "' is not a link state");
    r.link = *state;
    r.after_imu = t.count(c_after, "after_imu");
    rows.push_back(r);
  }
  return rows;
}

std::vector<TruthRecord> read_truth_records(const std::filesystem::path& path) {
  CsvTable t(path);
  const size_t c_ns = t.column("host_ns"), c_grip = t.column("grip_force_n");
  const std::array<size_t, 7> c_w = pose_columns(t, ""), c_c = pose_columns(t, "c_");
  const std::array<size_t, 3> c_f = {t.column("f0_n"), t.column("f1_n"), t.column("f2_n")};
  std::vector<TruthRecord> rows;
  while (t.next()) {
    TruthRecord r;
    r.t_ns = t.integer(c_ns, "host_ns");
    r.T_W_B = read_pose(t, c_w, "truth pose");
    r.T_C_B = read_pose(t, c_c, "truth pose in C");
    r.grip_force_n = t.number(c_grip, "grip_force_n");
    for (size_t k = 0; k < 3; ++k) r.channel_force_n[k] = t.number(c_f[k], "f_n");
    rows.push_back(r);
  }
  return rows;
}

}  // namespace cubexr::tracker
