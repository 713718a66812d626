#include "driver/layer_config.hpp"

#include <arpa/inet.h>
#include <json/reader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <sstream>
#include <system_error>

#include "core/fusion/pose_fusion.hpp"
#include "core/protocol/endpoint.hpp"

namespace cubexr::driver {

namespace {

namespace fs = std::filesystem;

// jsoncpp's own helpers read numbers loosely (asDouble of a string throws, isInt of a bool
// differs between versions): the checks below look at the stored type.
bool is_number(const Json::Value& v) {
  return v.type() == Json::intValue || v.type() == Json::uintValue || v.type() == Json::realValue;
}

std::string format_number(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

// What was found, for "got ...".
std::string describe(const Json::Value& v) {
  switch (v.type()) {
    case Json::nullValue:
      return "null";
    case Json::booleanValue:
      return v.asBool() ? "true" : "false";
    case Json::intValue:
    case Json::uintValue:
    case Json::realValue:
      return "the number " + format_number(v.asDouble());
    case Json::stringValue: {
      std::string text = v.asString();
      if (text.size() > 60) text = text.substr(0, 57) + "...";
      return "the string \"" + text + "\"";
    }
    case Json::arrayValue:
      return v.empty() ? std::string("an empty array")
                       : "an array of " + std::to_string(v.size()) +
                             (v.size() == 1 ? " element" : " elements");
    case Json::objectValue:
      return "an object";
  }
  return "a value";
}

// Edit distance (insertions, deletions, substitutions), case-insensitive: a key typed with the
// wrong case is one step from nothing.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (same ? 0 : 1)});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

bool same_letter(char a, char b) {
  return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
}

// Whether one starts with the other (case-insensitive, at least 3 letters): "warning" for
// "warn", "camera_source" for "camera".
bool is_prefix_either_way(const std::string& a, const std::string& b) {
  const std::string& shorter = a.size() < b.size() ? a : b;
  const std::string& longer = a.size() < b.size() ? b : a;
  if (shorter.size() < 3) return false;
  for (size_t i = 0; i < shorter.size(); ++i) {
    if (!same_letter(shorter[i], longer[i])) return false;
  }
  return true;
}

// Letters of `a` and `b` outside their common prefix and suffix: what the typo changed
// ("htc/vive" of "/interaction_profiles/htc/vive_controller" against the simple controller).
size_t differing_length(const std::string& a, const std::string& b) {
  size_t prefix = 0;
  while (prefix < a.size() && prefix < b.size() && same_letter(a[prefix], b[prefix])) ++prefix;
  size_t suffix = 0;
  while (suffix < a.size() - prefix && suffix < b.size() - prefix &&
         same_letter(a[a.size() - 1 - suffix], b[b.size() - 1 - suffix])) {
    ++suffix;
  }
  return std::max(a.size(), b.size()) - prefix - suffix;
}

// The candidate closest to `text`, when it is close enough to be a typo of it (at most a third
// of the letters that differ wrong, at least 2 allowed, or a prefix either way): "" otherwise.
std::string closest(const std::string& text, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = std::numeric_limits<size_t>::max();
  for (const std::string& c : candidates) {
    const size_t d = edit_distance(text, c);
    if (d < best_distance) best_distance = d, best = c;
  }
  if (best_distance <= std::max<size_t>(2, differing_length(text, best) / 3)) return best;
  for (const std::string& c : candidates) {
    if (is_prefix_either_way(text, c)) return c;
  }
  return {};
}

std::string quoted_list(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == items.size() ? " or " : ", ") + ("\"" + items[i] + "\"");
  }
  return out;
}

std::string home_expanded(const std::string& text) {
  if (text != "~" && text.rfind("~/", 0) != 0) return text;
  const char* home = std::getenv("HOME");
  if (home == nullptr || *home == '\0') return text;
  return std::string(home) + text.substr(1);
}

// One configuration being read: the file's name (for messages) and folder (for paths).
class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {
    std::error_code error;
    fs::path folder = fs::path(source).parent_path();
    if (folder.empty()) folder = fs::current_path(error);
    if (!error && folder.is_relative()) folder = fs::absolute(folder, error);
    if (!error) folder_ = folder.lexically_normal();
  }

  [[noreturn]] void fail(const std::string& key, const std::string& expected,
                         const std::string& got) const {
    throw ConfigError(source_, key, "expected " + expected + ", got " + got);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& expected,
                         const Json::Value& got) const {
    fail(key, expected, describe(got));
  }
  [[noreturn]] void fail_message(const std::string& key, const std::string& message) const {
    throw ConfigError(source_, key, message);
  }

  // A path from the file: "~/" expanded, relative ones taken from the file's folder.
  std::string resolve(const std::string& text) const {
    fs::path p(home_expanded(text));
    if (p.is_relative() && !folder_.empty()) p = folder_ / p;
    return p.lexically_normal().string();
  }

 private:
  std::string source_;
  fs::path folder_;
};

// One JSON object of the file with the keys allowed in it. Unknown keys are rejected when it is
// opened, with the closest allowed key as a hint.
class Object {
 public:
  // `value` null = the object is absent (every key takes its default).
  Object(const Reader& reader, const Json::Value* value, std::string path,
         std::initializer_list<const char*> keys, const char* what)
      : reader_(reader), path_(std::move(path)) {
    for (const char* k : keys) keys_.emplace_back(k);
    if (value == nullptr) return;
    if (!value->isObject()) {
      reader_.fail(path_.empty() ? "(top level)" : path_, std::string("an object (") + what + ")",
                   *value);
    }
    value_ = value;
    for (const std::string& key : value->getMemberNames()) {
      if (std::find(keys_.begin(), keys_.end(), key) != keys_.end()) continue;
      const std::string hint = closest(key, keys_);
      std::string allowed;
      for (const std::string& k : keys_) {
        if (!allowed.empty()) allowed += ", ";
        allowed += k;
      }
      reader_.fail_message(key_path(key.c_str()),
                           "unknown key" + (hint.empty() ? "" : "; did you mean '" + hint + "'?") +
                               " (expected one of: " + allowed + ")");
    }
  }

  // The value at `key`, nullptr when absent.
  const Json::Value* find(const char* key) const {
    if (value_ == nullptr || !value_->isMember(key)) return nullptr;
    return &(*value_)[key];
  }
  std::string key_path(const char* key) const {
    return path_.empty() ? std::string(key) : path_ + "." + key;
  }
  const Reader& reader() const { return reader_; }

  void read_string(const char* key, std::string& out, const char* what) const {
    const Json::Value* v = find(key);
    if (v == nullptr) return;
    if (!v->isString()) reader_.fail(key_path(key), std::string("a string (") + what + ")", *v);
    out = v->asString();
  }

  void read_bool(const char* key, bool& out) const {
    const Json::Value* v = find(key);
    if (v == nullptr) return;
    if (!v->isBool()) reader_.fail(key_path(key), "true or false", *v);
    out = v->asBool();
  }

  // A finite number in [min, max] (or (min, max] with min_exclusive). `unit` names it.
  void read_number(const char* key, double& out, double min, double max, const char* unit,
                   bool min_exclusive = false) const {
    const Json::Value* v = find(key);
    if (v == nullptr) return;
    const std::string range = std::string(min_exclusive ? "(" : "[") + format_number(min) + ", " +
                              format_number(max) + "]";
    const std::string expected = std::string("a number of ") + unit + " in " + range;
    if (!is_number(*v)) reader_.fail(key_path(key), expected, *v);
    const double x = v->asDouble();
    if (!std::isfinite(x) || x > max || x < min || (min_exclusive && x == min)) {
      reader_.fail(key_path(key), expected, *v);
    }
    out = x;
  }

  // An integer in [min, max] (an integral real such as 1280.0 counts).
  int64_t read_integer(const char* key, int64_t fallback, int64_t min, int64_t max,
                       const char* unit) const {
    const Json::Value* v = find(key);
    if (v == nullptr) return fallback;
    const std::string expected = std::string("an integer number of ") + unit + " in [" +
                                 std::to_string(min) + ", " + std::to_string(max) + "]";
    if (!is_number(*v)) reader_.fail(key_path(key), expected, *v);
    const double x = v->asDouble();
    if (!std::isfinite(x) || x != std::floor(x) || x < static_cast<double>(min) ||
        x > static_cast<double>(max)) {
      reader_.fail(key_path(key), expected, *v);
    }
    return static_cast<int64_t>(x);
  }

  // One of `allowed` (exact text); returns its index, or `fallback` when absent.
  size_t read_choice(const char* key, size_t fallback, const std::vector<std::string>& allowed) const {
    const Json::Value* v = find(key);
    if (v == nullptr) return fallback;
    return choice(*v, key_path(key), allowed);
  }
  // The same into a string; absent keeps `out`.
  void read_choice(const char* key, std::string& out, const std::vector<std::string>& allowed) const {
    const Json::Value* v = find(key);
    if (v != nullptr) out = allowed[choice(*v, key_path(key), allowed)];
  }

  size_t choice(const Json::Value& v, const std::string& key,
                const std::vector<std::string>& allowed) const {
    const std::string expected = "one of " + quoted_list(allowed);
    if (!v.isString()) reader_.fail(key, expected, v);
    const auto it = std::find(allowed.begin(), allowed.end(), v.asString());
    if (it == allowed.end()) {
      const std::string hint = closest(v.asString(), allowed);
      reader_.fail(key, expected, describe(v) + (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
    }
    return static_cast<size_t>(it - allowed.begin());
  }

 private:
  const Reader& reader_;
  const Json::Value* value_ = nullptr;
  std::string path_;
  std::vector<std::string> keys_;
};

const std::vector<std::string>& log_level_names() {
  // spdlog's level names, as layer_log's configure_log accepts them.
  static const std::vector<std::string> names = {"trace", "debug", "info", "warn",
                                                 "error", "critical", "off"};
  return names;
}

const std::vector<std::string> kHandNames = {"left", "right"};
const std::vector<std::string> kSpaceNames = {"STAGE", "LOCAL"};

// "a.b.c.d" or "a.b.c.d:port". Names are not resolved: a look-up would block the application's
// xrCreateInstance on DNS.
fw::Endpoint read_numeric_endpoint(const Reader& reader, const Json::Value& v,
                                   const std::string& key, uint16_t default_port) {
  const std::string expected =
      "an IPv4 address \"a.b.c.d\" or \"a.b.c.d:port\" (host names are not resolved here; a "
      "device's name belongs in device.id)";
  if (!v.isString()) reader.fail(key, expected, v);
  const std::string text = v.asString();
  const std::string host = text.substr(0, text.rfind(':'));
  in_addr numeric{};
  if (inet_pton(AF_INET, host.c_str(), &numeric) != 1) reader.fail(key, expected, v);
  std::string error;
  const std::optional<fw::Endpoint> endpoint = protocol::parse_endpoint(text, default_port, &error);
  if (!endpoint) reader.fail(key, expected, describe(v) + " (" + error + ")");
  return *endpoint;
}

bool is_hex_digit(char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; }

// A host name as DNS allows it: dot-separated labels of letters, digits and '-' (not at either
// end), 1 to 63 characters each, 253 in all.
bool is_host_name(const std::string& host) {
  if (host.empty() || host.size() > 253) return false;
  size_t start = 0;
  while (start <= host.size()) {
    const size_t end = std::min(host.find('.', start), host.size());
    const std::string label = host.substr(start, end - start);
    if (label.empty() || label.size() > 63 || label.front() == '-' || label.back() == '-') {
      return false;
    }
    for (const char c : label) {
      if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '-') return false;
    }
    start = end + 1;
  }
  return true;
}

// Hex-only text (an optional "0x", hex digits, ':' or '-') is what protocol::parse_device_id
// reads as an id: it needs the 12 hex digits of the cube's MAC. nullopt for other text.
std::optional<std::string> device_id_problem(const std::string& text) {
  const bool prefixed = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const std::string digits = prefixed ? text.substr(2) : text;
  const bool id_like = std::all_of(digits.begin(), digits.end(), [](char c) {
    return is_hex_digit(c) || c == ':' || c == '-';
  });
  if (!id_like) return std::nullopt;
  const auto count = std::count_if(digits.begin(), digits.end(), is_hex_digit);
  if (count == 12) return std::string();
  return "hex-only text is a device id, which has 12 hex digits; this has " +
         std::to_string(count);
}

// "host[:port]": a port in 1..65535, a well-formed IPv4 address or host name (not looked up).
std::string endpoint_problem(const std::string& text) {
  const size_t colon = text.rfind(':');
  const std::string host = text.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string port = text.substr(colon + 1);
    const bool digits_only = !port.empty() && port.size() <= 5 &&
                             std::all_of(port.begin(), port.end(), [](char c) {
                               return std::isdigit(static_cast<unsigned char>(c)) != 0;
                             });
    if (!digits_only || std::stoi(port) < 1 || std::stoi(port) > 65535) {
      return "the port '" + port + "' is not a number in 1..65535";
    }
  }
  const bool numeric = std::all_of(host.begin(), host.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '.';
  });
  if (numeric) {
    in_addr address{};
    if (inet_pton(AF_INET, host.c_str(), &address) == 1) return {};
    return "'" + host + "' is not an IPv4 address";
  }
  if (!is_host_name(host)) return "'" + host + "' is not a host name";
  return {};
}

// What is wrong with device.id as the tracker's DeviceClient will read it (an id, else an
// endpoint resolved when the tracker starts); "" when nothing is. Checked here, without a
// look-up (it would block the application's xrCreateInstance on DNS), so that the message
// names the file and the key.
std::string device_selector_problem(const std::string& text) {
  if (text.empty()) return {};
  if (const std::optional<std::string> id = device_id_problem(text)) return *id;
  return endpoint_problem(text);
}

void read_device(const Object& root, LayerConfig& config) {
  const Object device(root.reader(), root.find("device"), "device", {"id", "discovery"},
                      "id, discovery");
  const char* const id_expected =
      "a device id of 12 hex digits such as \"a4cf12f0e1d2\" (':' or '-' between them "
      "allowed), an endpoint \"host[:port]\" (an IPv4 address or a host name, a port in "
      "1..65535), or \"\" for the first device found";
  device.read_string("id", config.device.device, id_expected);
  if (const std::string problem = device_selector_problem(config.device.device);
      device.find("id") != nullptr && !problem.empty()) {
    root.reader().fail(device.key_path("id"), id_expected,
                       describe(*device.find("id")) + " (" + problem + ")");
  }
  const Object discovery(root.reader(), device.find("discovery"), "device.discovery",
                         {"interface_broadcasts", "limited_broadcast", "loopback_ports",
                          "device_port", "extra"},
                         "where discovery sends its requests");
  protocol::DiscoveryTargets& targets = config.device.targets;
  discovery.read_bool("interface_broadcasts", targets.interface_broadcasts);
  discovery.read_bool("limited_broadcast", targets.limited_broadcast);
  discovery.read_bool("loopback_ports", targets.loopback_ports);
  targets.device_port = static_cast<uint16_t>(
      discovery.read_integer("device_port", targets.device_port, 1, 65535, "UDP port"));
  if (const Json::Value* extra = discovery.find("extra")) {
    const std::string key = discovery.key_path("extra");
    if (!extra->isArray()) {
      root.reader().fail(key, "an array of addresses such as [\"10.0.0.7:51730\"]", *extra);
    }
    targets.extra.clear();
    for (Json::ArrayIndex i = 0; i < extra->size(); ++i) {
      targets.extra.push_back(read_numeric_endpoint(root.reader(), (*extra)[i],
                                                    key + "[" + std::to_string(i) + "]",
                                                    targets.device_port));
    }
  }
}

// A source that names a file or folder is a path like the others; device nodes, V4L2 indices
// and URLs are kept as written.
std::string resolve_camera_source(const Reader& reader, const std::string& source) {
  if (source.empty() || source.find("://") != std::string::npos) return source;
  if (std::all_of(source.begin(), source.end(),
                  [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; })) {
    return source;
  }
  return reader.resolve(source);
}

void read_camera(const Object& root, LayerConfig& config) {
  const Reader& reader = root.reader();
  const Object camera(reader, root.find("camera"), "camera",
                      {"source", "intrinsics", "width", "height", "fps", "latency_s", "exposure_ms", "gain"},
                      "source, intrinsics, width, height, fps, latency_s, exposure_ms, gain");
  std::string source = config.camera_source;
  camera.read_string("source", source,
                     "a camera: \"/dev/video0\", \"0\", \"http://HOST:PORT/stream.mjpg\", "
                     "\"rtsp://...\", a video file or an image folder; \"\" for none");
  config.camera_source = resolve_camera_source(reader, source);

  vision::CameraOptions& options = config.camera_options;
  options.width = static_cast<int>(camera.read_integer("width", options.width, 0, 16384, "pixels"));
  options.height =
      static_cast<int>(camera.read_integer("height", options.height, 0, 16384, "pixels"));
  camera.read_number("fps", options.fps, 0.0, 1000.0, "frames per second");
  camera.read_number("latency_s", options.latency_s, 0.0, 1.0, "seconds");
  // -1 (the default) keeps the camera's automatic exposure / its gain; the range's lower end
  // admits it.
  camera.read_number("exposure_ms", options.exposure_ms, -1.0, 1000.0,
                     "milliseconds (-1: automatic)");
  if (options.exposure_ms != -1.0 && options.exposure_ms < 0.05) {
    reader.fail_message(camera.key_path("exposure_ms"),
                        "expected -1 (automatic) or a manual exposure of 0.05 to 1000 ms, got " +
                            format_number(options.exposure_ms));
  }
  camera.read_number("gain", options.gain, -1.0, 1.0e6, "the camera's gain units (-1: as it is)");

  std::string intrinsics;
  camera.read_string("intrinsics", intrinsics,
                     "the path of the camera's intrinsics (OpenCV YAML), or \"\"");
  if (!intrinsics.empty()) {
    config.intrinsics_path = reader.resolve(intrinsics);
    // Said here rather than by OpenCV, which would also print its own error to the
    // application's stderr.
    std::error_code error;
    if (!fs::is_regular_file(config.intrinsics_path, error)) {
      reader.fail_message(camera.key_path("intrinsics"),
                          "cannot load the camera intrinsics: " + config.intrinsics_path +
                              ": no such file");
    }
    try {
      config.intrinsics = vision::load_intrinsics(config.intrinsics_path);
    } catch (const std::exception& e) {
      reader.fail_message(camera.key_path("intrinsics"),
                          "cannot load the camera intrinsics: " + std::string(e.what()));
    }
  } else {
    config.intrinsics_path.clear();
    config.intrinsics.reset();
  }
  if (!config.camera_source.empty() && !config.intrinsics) {
    reader.fail(camera.key_path("intrinsics"),
                "the path of the camera's intrinsics (OpenCV YAML) since camera.source is set",
                camera.find("intrinsics") != nullptr ? describe(*camera.find("intrinsics"))
                                                     : std::string("nothing"));
  }
  // A size asked of the camera that the calibration is not for would give wrong poses.
  if (config.intrinsics) {
    if (options.width != 0 && options.width != config.intrinsics->width) {
      reader.fail(camera.key_path("width"),
                  "0 or the intrinsics' image_width " + std::to_string(config.intrinsics->width) +
                      " (" + config.intrinsics_path + ")",
                  std::to_string(options.width));
    }
    if (options.height != 0 && options.height != config.intrinsics->height) {
      reader.fail(camera.key_path("height"),
                  "0 or the intrinsics' image_height " +
                      std::to_string(config.intrinsics->height) + " (" + config.intrinsics_path +
                      ")",
                  std::to_string(options.height));
    }
  }
}

void read_cube_model(const Object& root, LayerConfig& config) {
  std::string path;
  root.read_string("cube_model", path, "the path of a cube model (JSON), or \"\" for the default");
  if (path.empty()) {
    config.cube_model_path.clear();
    config.cube = vision::CubeModel::default_model();
    return;
  }
  config.cube_model_path = root.reader().resolve(path);
  try {
    config.cube = vision::load_cube_model(config.cube_model_path);
  } catch (const std::exception& e) {
    root.reader().fail_message("cube_model", "cannot load the cube model: " + std::string(e.what()));
  }
}

std::vector<double> read_numbers(const Reader& reader, const Json::Value* v, const std::string& key,
                                 unsigned n, const std::string& expected) {
  if (v == nullptr) reader.fail(key, expected, std::string("nothing (the key is missing)"));
  if (!v->isArray() || v->size() != n) reader.fail(key, expected, *v);
  std::vector<double> out;
  for (Json::ArrayIndex i = 0; i < n; ++i) {
    const Json::Value& x = (*v)[i];
    if (!is_number(x) || !std::isfinite(x.asDouble())) {
      reader.fail(key + "[" + std::to_string(i) + "]", "a number (" + expected + ")", x);
    }
    out.push_back(x.asDouble());
  }
  return out;
}

// A point of S, [x, y, z] in metres, each within kMaxConfiguredPositionM of the origin.
Eigen::Vector3d read_position(const Reader& reader, const Json::Value* v, const std::string& key) {
  const std::vector<double> p =
      read_numbers(reader, v, key, 3, "an array of 3 numbers [x, y, z] in metres");
  const double limit = kMaxConfiguredPositionM;
  for (size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p[i]) > limit) {
      reader.fail(key + "[" + std::to_string(i) + "]",
                  "a number of metres in [" + format_number(-limit) + ", " +
                      format_number(limit) + "] (a position in the reference space)",
                  "the number " + format_number(p[i]));
    }
  }
  return {p[0], p[1], p[2]};
}

void read_registration(const Object& root, LayerConfig& config) {
  const Reader& reader = root.reader();
  const Object registration(reader, root.find("registration"), "registration",
                            {"reference_space", "T_S_C", "position_without_camera"},
                            "reference_space, T_S_C, position_without_camera");
  config.reference_space = static_cast<RegistrationSpace>(registration.read_choice(
      "reference_space", static_cast<size_t>(config.reference_space), kSpaceNames));
  if (const Json::Value* p = registration.find("position_without_camera")) {
    config.p_S_without_camera =
        read_position(reader, p, registration.key_path("position_without_camera"));
  }
  const Json::Value* t = registration.find("T_S_C");
  if (t == nullptr) return;
  const Object pose(reader, t, "registration.T_S_C", {"p", "q"},
                    "the camera's pose in the reference space: p [x, y, z], q [w, x, y, z]");
  // Both parts: a rotation with the default position (or the reverse) is never a registration.
  const Eigen::Vector3d p = read_position(reader, pose.find("p"), pose.key_path("p"));
  const std::vector<double> q = read_numbers(reader, pose.find("q"), pose.key_path("q"), 4,
                                             "an array of 4 numbers [w, x, y, z]");
  Eigen::Quaterniond q_S_C(q[0], q[1], q[2], q[3]);
  const double norm = q_S_C.norm();
  if (std::abs(norm - 1.0) > 1e-3) {
    reader.fail(pose.key_path("q"), "a unit quaternion [w, x, y, z] (norm within 0.001 of 1)",
                "norm " + format_number(norm));
  }
  q_S_C.normalize();
  config.T_S_C = Eigen::Isometry3d::Identity();
  config.T_S_C.linear() = q_S_C.toRotationMatrix();
  config.T_S_C.translation() = p;
}

void read_emulated_profiles(const Object& root, LayerConfig& config) {
  const Json::Value* v = root.find("emulated_profiles");
  if (v == nullptr) return;
  const std::vector<std::string>& supported = supported_emulated_profiles();
  if (!v->isArray()) {
    root.reader().fail("emulated_profiles",
                       "an array of interaction profiles, each " + quoted_list(supported), *v);
  }
  config.emulated_profiles.clear();
  for (Json::ArrayIndex i = 0; i < v->size(); ++i) {
    const std::string key = "emulated_profiles[" + std::to_string(i) + "]";
    const std::string& profile = supported[root.choice((*v)[i], key, supported)];
    if (std::find(config.emulated_profiles.begin(), config.emulated_profiles.end(), profile) !=
        config.emulated_profiles.end()) {
      root.reader().fail(key, "a profile not listed before", "\"" + profile + "\" again");
    }
    config.emulated_profiles.push_back(profile);
  }
}

void read_force(const Object& root, LayerConfig& config) {
  const Object force(root.reader(), root.find("force"), "force",
                     {"full_scale_n", "press_threshold", "release_threshold"},
                     "full_scale_n, press_threshold, release_threshold");
  force::GripForceParams& grip = config.tracker.grip;
  force.read_number("full_scale_n", grip.full_scale_n, 0.0, 1000.0, "newtons", true);
  force.read_number("press_threshold", grip.press_threshold, 0.0, 1.0, "squeeze (0..1)", true);
  force.read_number("release_threshold", grip.release_threshold, 0.0, 1.0, "squeeze (0..1)");
  // The click's hysteresis needs release below press (and press below 1 to be reachable).
  if (grip.press_threshold >= 1.0) {
    root.reader().fail(force.key_path("press_threshold"), "a squeeze value below 1",
                       format_number(grip.press_threshold));
  }
  if (grip.release_threshold >= grip.press_threshold) {
    root.reader().fail(force.key_path("release_threshold"),
                       "a squeeze value below force.press_threshold (" +
                           format_number(grip.press_threshold) + ")",
                       format_number(grip.release_threshold));
  }
}

void read_tracker(const Object& root, LayerConfig& config) {
  const Object tracker(root.reader(), root.find("tracker"), "tracker",
                       {"fusion_mode", "tracking_timeout_s", "inertial_limit_s",
                        "predict_horizon_s", "load_device_calibration"},
                       "fusion_mode, tracking_timeout_s, inertial_limit_s, predict_horizon_s, "
                       "load_device_calibration");
  tracker::TrackerParams& params = config.tracker;
  tracker.read_choice("fusion_mode", params.fusion_mode, fusion::fusion_mode_names());
  tracker.read_number("tracking_timeout_s", params.tracking_timeout_s, 0.0, 10.0, "seconds", true);
  tracker.read_number("inertial_limit_s", params.inertial_limit_s, 0.0, 60.0, "seconds");
  tracker.read_number("predict_horizon_s", params.predict_horizon_s, 0.0, 1.0, "seconds");
  tracker.read_bool("load_device_calibration", params.load_device_calibration);
  // TrackerCore's rule: the position stays valid at least as long as it is tracked.
  if (params.inertial_limit_s < params.tracking_timeout_s) {
    root.reader().fail(tracker.key_path("inertial_limit_s"),
                       "at least tracker.tracking_timeout_s (" +
                           format_number(params.tracking_timeout_s) + " s)",
                       format_number(params.inertial_limit_s));
  }
}

void read_log(const Object& root, LayerConfig& config) {
  const Object log(root.reader(), root.find("log"), "log", {"level", "file"}, "level, file");
  log.read_choice("level", config.log_level, log_level_names());
  std::string file;
  log.read_string("file", file, "the path of the log file, or \"\" for stderr");
  config.log_file = file.empty() ? std::string() : root.reader().resolve(file);
}

Json::Value pose_to_json(const Eigen::Isometry3d& T) {
  Json::Value out;
  const Eigen::Vector3d p = T.translation();
  const Eigen::Quaterniond q(T.rotation());
  for (int i = 0; i < 3; ++i) out["p"].append(p[i]);
  out["q"].append(q.w());
  out["q"].append(q.x());
  out["q"].append(q.y());
  out["q"].append(q.z());
  return out;
}

}  // namespace

const char* to_string(Hand hand) { return hand == Hand::kLeft ? "left" : "right"; }

const char* to_string(RegistrationSpace space) {
  return space == RegistrationSpace::kLocal ? "LOCAL" : "STAGE";
}

const std::vector<std::string>& supported_emulated_profiles() {
  static const std::vector<std::string> profiles = {
      "/interaction_profiles/khr/simple_controller",
      "/interaction_profiles/valve/index_controller",
      "/interaction_profiles/oculus/touch_controller",
  };
  return profiles;
}

Eigen::Isometry3d default_T_S_C() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(0.0, 0.0, 0.0, 1.0).toRotationMatrix();  // x, y flipped
  T.translation() = Eigen::Vector3d(0.0, 1.0, -1.0);
  return T;
}

Eigen::Vector3d default_p_S_without_camera() { return {0.0, 1.0, -0.5}; }

ConfigError::ConfigError(const std::string& file, const std::string& key,
                         const std::string& message)
    : std::runtime_error((file.empty() ? std::string("configuration") : file) + ": " +
                         (key.empty() ? std::string() : key + ": ") + message),
      file_(file),
      key_(key) {}

LayerConfig parse_layer_config(const Json::Value& root, const std::string& source_name) {
  const Reader reader(source_name);
  const Object top(reader, &root, "",
                   {"device", "camera", "cube_model", "registration", "hand", "emulated_profiles",
                    "force", "tracker", "log"},
                   "the layer's configuration");
  LayerConfig config;
  config.source_path = source_name;
  read_device(top, config);
  read_camera(top, config);
  read_cube_model(top, config);
  read_registration(top, config);
  config.hand = static_cast<Hand>(top.read_choice("hand", static_cast<size_t>(config.hand), kHandNames));
  read_emulated_profiles(top, config);
  read_force(top, config);
  read_tracker(top, config);
  read_log(top, config);
  return config;
}

bool nothing_at(const std::string& path) {
  std::error_code error;
  const fs::file_status link = fs::symlink_status(path, error);
  return link.type() == fs::file_type::not_found;
}

// What is at `path` (something is) when it is not a regular file through its symbolic links,
// for the message; "" for a regular file. A FIFO or a device is refused too: reading one could
// block the application's xrCreateInstance.
std::string not_a_file(const std::string& path) {
  std::error_code link_error, error;
  const fs::file_status link = fs::symlink_status(path, link_error);
  const fs::file_status target = fs::status(path, error);
  if (fs::is_symlink(link) && error) {
    if (error == std::errc::too_many_symbolic_link_levels) {
      return "a symbolic link loop (" + error.message() + ")";
    }
    std::error_code ignored;
    const std::string to = fs::read_symlink(path, ignored).string();
    if (target.type() == fs::file_type::not_found) {
      return "a dangling symbolic link to '" + to + "' (" + error.message() + ")";
    }
    return "a symbolic link to '" + to + "' that cannot be followed (" + error.message() + ")";
  }
  if (error) return "a path that cannot be examined (" + error.message() + ")";
  switch (target.type()) {
    case fs::file_type::regular:
      return {};
    case fs::file_type::directory:
      return "a directory";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::socket:
      return "a socket";
    case fs::file_type::block:
    case fs::file_type::character:
      return "a device";
    default:
      return "something other than a file";
  }
}

LayerConfig load_layer_config(const std::string& path) {
  if (nothing_at(path)) throw ConfigError(path, "", "no configuration file there");
  if (const std::string what = not_a_file(path); !what.empty()) {
    throw ConfigError(path, "", "expected a configuration file (JSON), got " + what);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path, "", "cannot read the configuration file (" +
                                    std::error_code(errno, std::generic_category()).message() +
                                    ")");
  }
  Json::CharReaderBuilder builder;
  builder["collectComments"] = false;
  builder["allowComments"] = true;
  builder["failIfExtra"] = true;    // text after the object: a broken edit
  builder["rejectDupKeys"] = true;  // the second would silently win
  Json::Value root;
  std::string errors;
  bool parsed = false;
  try {
    parsed = Json::parseFromStream(builder, in, &root, &errors);
  } catch (const std::exception& e) {
    // jsoncpp throws rather than reports some failures ("Exceeded stackLimit in readValue()."
    // for nesting deeper than its limit of 1000): the same message, with the file's name.
    throw ConfigError(path, "", "not valid JSON: " + std::string(e.what()));
  }
  if (!parsed) {
    // jsoncpp's message spans lines ("* Line 3, Column 5\n  Missing ','...\n"): one log line,
    // "Line 3, Column 5: Missing ','...", errors separated by "; ".
    std::string message;
    std::istringstream lines(errors);
    for (std::string line; std::getline(lines, line);) {
      const size_t start = line.find_first_not_of(" *");
      if (start == std::string::npos) continue;
      if (!message.empty()) message += line[0] == '*' ? "; " : ": ";
      message.append(line, start, std::string::npos);
    }
    throw ConfigError(path, "", "not valid JSON: " + message);
  }
  return parse_layer_config(root, path);
}

Json::Value layer_config_to_json(const LayerConfig& c) {
  Json::Value root(Json::objectValue);
  Json::Value& device = root["device"];
  device["id"] = c.device.device;
  Json::Value& discovery = device["discovery"];
  discovery["interface_broadcasts"] = c.device.targets.interface_broadcasts;
  discovery["limited_broadcast"] = c.device.targets.limited_broadcast;
  discovery["loopback_ports"] = c.device.targets.loopback_ports;
  discovery["device_port"] = c.device.targets.device_port;
  discovery["extra"] = Json::Value(Json::arrayValue);
  for (const fw::Endpoint& e : c.device.targets.extra) discovery["extra"].append(protocol::to_string(e));

  Json::Value& camera = root["camera"];
  camera["source"] = c.camera_source;
  camera["intrinsics"] = c.intrinsics_path;
  camera["width"] = c.camera_options.width;
  camera["height"] = c.camera_options.height;
  camera["fps"] = c.camera_options.fps;
  camera["latency_s"] = c.camera_options.latency_s;
  camera["exposure_ms"] = c.camera_options.exposure_ms;
  camera["gain"] = c.camera_options.gain;

  root["cube_model"] = c.cube_model_path;
  root["registration"]["reference_space"] = to_string(c.reference_space);
  root["registration"]["T_S_C"] = pose_to_json(c.T_S_C);
  for (int i = 0; i < 3; ++i) {
    root["registration"]["position_without_camera"].append(c.p_S_without_camera[i]);
  }
  root["hand"] = to_string(c.hand);
  root["emulated_profiles"] = Json::Value(Json::arrayValue);
  for (const std::string& p : c.emulated_profiles) root["emulated_profiles"].append(p);

  root["force"]["full_scale_n"] = c.tracker.grip.full_scale_n;
  root["force"]["press_threshold"] = c.tracker.grip.press_threshold;
  root["force"]["release_threshold"] = c.tracker.grip.release_threshold;
  Json::Value& tracker = root["tracker"];
  tracker["fusion_mode"] = c.tracker.fusion_mode;
  tracker["tracking_timeout_s"] = c.tracker.tracking_timeout_s;
  tracker["inertial_limit_s"] = c.tracker.inertial_limit_s;
  tracker["predict_horizon_s"] = c.tracker.predict_horizon_s;
  tracker["load_device_calibration"] = c.tracker.load_device_calibration;
  root["log"]["level"] = c.log_level;
  root["log"]["file"] = c.log_file;
  return root;
}

}  // namespace cubexr::driver
