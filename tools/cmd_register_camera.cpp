// `cubexr register-camera`: the camera's registration T_S_C in the XR reference space from a few
// places where the cube was held against a tracked controller
// (core/tracker/camera_registration.hpp), printed and optionally written into the configuration.
//
//   cubexr register-camera --pairs PAIRS.csv [--offset X,Y,Z] [--config CONFIG.json --write]
//   [--json]
//
// PAIRS.csv: a header line, then one row per place; blank lines and lines starting with '#' are
// skipped. Columns, in any order:
//   p_C_x,p_C_y,p_C_z                the cube's centre in the camera frame C (m, from the tracker)
//   p_S_x,p_S_y,p_S_z                the controller's grip position in the XR space S (m)
//   q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z  optional: the grip orientation in S (needed by --offset)
// --offset is the cube's centre in the grip frame G: the point matched with p_C is then
// p_S + R_S_G offset. Without it the grip origin itself is taken as the cube's centre.
//
// Output: T_S_C as {"p":[x,y,z],"q":[w,x,y,z]} with the RMS and largest residual (mm) and the
// pairs used and rejected; --json prints all of it as one JSON object instead. An RMS residual
// above 5 mm is warned about on stderr (a wrong offset, a cube not held still or not against
// the controller).
//
// --config F --write stores the result as F's registration.T_S_C {"p","q"} and keeps every other
// key (and comment) of F; registration.reference_space is kept, or set to "STAGE". F is replaced
// atomically (a temporary file in the same folder, then rename), so a reader never sees half a
// file; a missing F is created.
//
// Exit codes: 0 registered; 1 the pairs do not determine a registration (too few, collinear or
// too close together); 4 bad arguments, a malformed PAIRS.csv (the message names the file, line
// and column) or CONFIG.json (the key), or a configuration that cannot be written.
#include <fcntl.h>
#include <json/reader.h>
#include <json/value.h>
#include <json/writer.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/imu/csv_fields.hpp"
#include "core/tracker/camera_registration.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

constexpr int kExitNoRegistration = 1;
// Above this RMS residual the registration is suspect: the tracker and a runtime's controller
// are each good to a few millimetres when the cube is held still against the controller.
constexpr double kWarnRmsM = 0.005;
// A hand-typed quaternion (0.7071, 0, 0.7071, 0) is a rotation; (1, 1, 0, 0) is a mistake.
constexpr double kUnitQuaternionTolerance = 0.01;

constexpr std::array<const char*, 6> kPositionColumns = {"p_C_x", "p_C_y", "p_C_z",
                                                         "p_S_x", "p_S_y", "p_S_z"};
constexpr std::array<const char*, 4> kOrientationColumns = {"q_S_G_w", "q_S_G_x", "q_S_G_y",
                                                            "q_S_G_z"};
constexpr const char* kHeader =
    "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z[,q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z]";

struct RegisterCameraOptions {
  std::string pairs_path;
  std::string offset;
  std::string config_path;
  bool write = false;
  bool json = false;
};

struct PairsFile {
  std::vector<tracker::RegistrationPair> pairs;
  std::vector<size_t> lines;  // the CSV line of each pair, for the messages
  bool has_orientation = false;
};

bool skipped(std::string_view line) {
  const std::string_view text = imu::trim_csv_field(line);
  return text.empty() || text.front() == '#';
}

// Column name → field index, from the header line.
std::map<std::string, size_t, std::less<>> read_header(const std::vector<std::string_view>& fields,
                                                       const std::string& path, size_t line) {
  std::map<std::string, size_t, std::less<>> columns;
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string name(imu::trim_csv_field(fields[i]));
    const auto known = [&](const auto& list) {
      return std::find(list.begin(), list.end(), name) != list.end();
    };
    if (!known(kPositionColumns) && !known(kOrientationColumns)) {
      imu::fail_csv(path, line, "header: unknown column '" + name + "' (expected " + kHeader + ")");
    }
    if (!columns.emplace(name, i).second) {
      imu::fail_csv(path, line, "header: column '" + name + "' appears twice");
    }
  }
  for (const char* name : kPositionColumns) {
    if (columns.count(name) == 0) {
      imu::fail_csv(path, line,
                    std::string("header: no column '") + name + "' (expected " + kHeader + ")");
    }
  }
  size_t orientation = 0;
  for (const char* name : kOrientationColumns) orientation += columns.count(name);
  if (orientation != 0 && orientation != kOrientationColumns.size()) {
    for (const char* name : kOrientationColumns) {
      if (columns.count(name) == 0) {
        imu::fail_csv(path, line,
                      std::string("header: no column '") + name +
                          "' (the orientation needs all of q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z)");
      }
    }
  }
  return columns;
}

PairsFile read_pairs(const std::string& path, const std::optional<Eigen::Vector3d>& offset_G) {
  std::ifstream in(path);
  if (!in) fail(kExitBadInput, path + ": cannot open for reading");
  PairsFile file;
  std::map<std::string, size_t, std::less<>> columns;
  std::vector<std::string_view> fields;
  std::string line;
  size_t line_no = 0;
  try {
    while (std::getline(in, line)) {
      ++line_no;
      if (skipped(line)) continue;
      imu::split_csv_fields(line, fields);
      if (columns.empty()) {
        columns = read_header(fields, path, line_no);
        file.has_orientation = columns.count(kOrientationColumns[0]) != 0;
        if (offset_G && !file.has_orientation) {
          fail(kExitBadInput, "--offset needs the controller's orientation: " + path +
                                  " has no columns q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z");
        }
        continue;
      }
      if (fields.size() != columns.size()) {
        imu::fail_csv(path, line_no,
                      "expected " + std::to_string(columns.size()) +
                          " fields (as in the header), got " + std::to_string(fields.size()));
      }
      const auto number = [&](const char* column) {
        const double value =
            imu::parse_csv_number(fields[columns.find(column)->second], path, line_no, column);
        if (!std::isfinite(value)) {
          imu::fail_csv(path, line_no, std::string("column '") + column + "': not a finite number");
        }
        return value;
      };
      tracker::RegistrationPair pair;
      pair.p_C = {number("p_C_x"), number("p_C_y"), number("p_C_z")};
      pair.p_S = {number("p_S_x"), number("p_S_y"), number("p_S_z")};
      if (file.has_orientation) {
        Eigen::Quaterniond q_S_G(number("q_S_G_w"), number("q_S_G_x"), number("q_S_G_y"),
                                 number("q_S_G_z"));
        const double norm = q_S_G.norm();
        if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
          char what[160];
          std::snprintf(what, sizeof what,
                        "columns q_S_G_w..q_S_G_z: not a unit quaternion (norm %.4f)", norm);
          imu::fail_csv(path, line_no, what);
        }
        if (offset_G) pair.p_S += q_S_G.normalized() * *offset_G;
      }
      file.pairs.push_back(pair);
      file.lines.push_back(line_no);
    }
  } catch (const CLI::Error&) {
    throw;  // already reported (a CLI::Error is a std::runtime_error too)
  } catch (const std::runtime_error& e) {
    fail(kExitBadInput, e.what());
  }
  if (in.bad()) fail(kExitBadInput, path + ": read error");
  if (columns.empty()) fail(kExitBadInput, path + ": empty (expected the header " + kHeader + ")");
  return file;
}

// The configuration as it is, so that everything but registration.T_S_C is written back.
Json::Value read_config(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Json::Value(Json::objectValue);
  std::ifstream in(path);
  if (!in) fail(kExitBadInput, path + ": cannot open for reading");
  Json::CharReaderBuilder builder;
  // Strict, except that comments are allowed and kept: the file is the user's.
  builder["collectComments"] = true;
  builder["allowComments"] = true;
  builder["strictRoot"] = true;
  builder["allowDroppedNullPlaceholders"] = false;
  builder["allowNumericKeys"] = false;
  builder["allowSingleQuotes"] = false;
  builder["allowTrailingCommas"] = false;
  builder["failIfExtra"] = true;
  builder["rejectDupKeys"] = true;
  builder["allowSpecialFloats"] = false;
  Json::Value root;
  std::string errors;
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    fail(kExitBadInput, path + ": not valid JSON: " + errors);
  }
  if (!root.isObject()) fail(kExitBadInput, path + ": expected a JSON object at the top level");
  if (root.isMember("registration")) {
    const Json::Value& registration = root["registration"];
    if (!registration.isObject())
      fail(kExitBadInput, path + ": key 'registration': expected an object");
    if (registration.isMember("reference_space") && !registration["reference_space"].isString()) {
      fail(kExitBadInput, path + ": key 'registration.reference_space': expected a string");
    }
  }
  return root;
}

Json::Value pose_json(const Eigen::Isometry3d& T) {
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // the same rotation; w >= 0 reads better
  Json::Value pose(Json::objectValue);
  Json::Value& p = pose["p"] = Json::Value(Json::arrayValue);
  for (int i = 0; i < 3; ++i) p.append(T.translation()(i));
  Json::Value& qv = pose["q"] = Json::Value(Json::arrayValue);
  for (const double c : {q.w(), q.x(), q.y(), q.z()}) qv.append(c);
  return pose;
}

std::string write_json(const Json::Value& value, const char* indentation, unsigned precision,
                       const char* precision_type = "significant") {
  Json::StreamWriterBuilder writer;
  writer["indentation"] = indentation;
  // 15 significant digits reproduce every number a user typed with up to 15 digits exactly
  // (DBL_DIG), so the other keys of a configuration read back as they were written, and they
  // keep T_S_C to far below a micrometre.
  writer["precision"] = precision;
  writer["precisionType"] = precision_type;
  writer["emitUTF8"] = true;
  return Json::writeString(writer, value);
}

// Writes `text` to `path` through a temporary file in the same folder and a rename: a reader
// sees the old file or the new one, never a part; the new one keeps the old one's permissions.
void replace_file(const std::string& path, const std::string& text) {
  std::error_code ec;
  std::filesystem::path target = path;
  if (std::filesystem::is_symlink(target, ec)) {
    target = std::filesystem::canonical(target, ec);  // replace the file, keep the link
    if (ec) fail(kExitBadInput, path + ": cannot resolve the link: " + ec.message());
  }
  mode_t mode = 0644;
  struct stat existing {};
  if (::stat(target.c_str(), &existing) == 0) mode = existing.st_mode & 07777;
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  const std::string temporary =
      (folder / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()))).string();
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) fail(kExitBadInput, temporary + ": cannot create: " + std::strerror(errno));
  int error = 0;  // the first errno
  size_t written = 0;
  while (error == 0 && written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) error = n < 0 ? errno : EIO;
    if (n > 0) written += static_cast<size_t>(n);
  }
  // fsync before the rename: otherwise a crash can leave the new name with no data.
  if (error == 0 && ::fchmod(fd, mode) != 0) error = errno;
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error != 0) {
    ::unlink(temporary.c_str());
    fail(kExitBadInput, temporary + ": write failed: " + std::strerror(error));
  }
  if (::rename(temporary.c_str(), target.c_str()) != 0) {
    const int rename_errno = errno;
    ::unlink(temporary.c_str());
    fail(kExitBadInput, target.string() + ": cannot replace: " + std::strerror(rename_errno));
  }
}

void run_register_camera(const RegisterCameraOptions& o) {
  std::optional<Eigen::Vector3d> offset_G;
  if (!o.offset.empty()) {
    const std::vector<double> v =
        number_list("register-camera", "--offset", o.offset, 3, "x,y,z in metres");
    offset_G = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  // Read the configuration first: a file that cannot be updated fails before any result.
  Json::Value config;
  if (o.write) config = read_config(o.config_path);
  const PairsFile file = read_pairs(o.pairs_path, offset_G);

  tracker::CameraRegistration r;
  try {
    r = tracker::register_camera(file.pairs);
  } catch (const std::invalid_argument& e) {
    fail(kExitNoRegistration, o.pairs_path + ": " + e.what());
  }

  const Json::Value T_S_C = pose_json(r.T_S_C);
  std::string reference_space = "STAGE";
  if (o.write) {
    Json::Value& registration = config["registration"];
    if (registration.isNull()) registration = Json::Value(Json::objectValue);
    if (registration.isMember("reference_space")) {
      reference_space = registration["reference_space"].asString();
    } else {
      registration["reference_space"] = reference_space;
    }
    registration["T_S_C"] = T_S_C;
  }

  if (o.json) {
    Json::Value root(Json::objectValue);
    root["T_S_C"] = T_S_C;
    root["rms_mm"] = r.rms_m * 1e3;
    root["max_mm"] = r.max_m * 1e3;
    root["spread_mm"] = r.spread_m * 1e3;
    root["pairs"] = static_cast<Json::UInt64>(file.pairs.size());
    root["pairs_used"] = static_cast<Json::UInt64>(r.pairs_used);
    Json::Value& residuals = root["residuals_mm"] = Json::Value(Json::arrayValue);
    for (const double e : r.residuals_m) residuals.append(e * 1e3);
    Json::Value& rejected = root["rejected"] = Json::Value(Json::arrayValue);
    for (const size_t i : r.rejected) {
      Json::Value entry(Json::objectValue);
      entry["line"] = static_cast<Json::UInt64>(file.lines[i]);
      entry["residual_mm"] = r.residuals_m[i] * 1e3;
      rejected.append(entry);
    }
    if (o.write) {
      root["config"] = o.config_path;
      root["reference_space"] = reference_space;
    }
    std::cout << write_json(root, "", 15) << "\n";
  } else {
    std::cout << "T_S_C " << write_json(T_S_C, "", 6, "decimal") << "\n";
    char line[160];
    std::snprintf(line, sizeof line,
                  "rms %.1f mm, max %.1f mm over %zu of %zu pairs (spread %.0f mm)\n",
                  r.rms_m * 1e3, r.max_m * 1e3, r.pairs_used, file.pairs.size(), r.spread_m * 1e3);
    std::cout << line;
    for (const size_t i : r.rejected) {
      std::snprintf(line, sizeof line, "rejected %s:%zu: residual %.1f mm\n", o.pairs_path.c_str(),
                    file.lines[i], r.residuals_m[i] * 1e3);
      std::cout << line;
    }
  }
  if (r.rms_m > kWarnRmsM) {
    char warning[200];
    std::snprintf(warning, sizeof warning,
                  "warning: rms residual %.1f mm is above %.0f mm: check --offset, that the cube "
                  "was held still against the controller and that both were tracked",
                  r.rms_m * 1e3, kWarnRmsM * 1e3);
    std::cerr << "cubexr register-camera: " << warning << "\n";
  }
  if (o.write) {
    replace_file(o.config_path, write_json(config, "  ", 15) + "\n");
    if (!o.json) {
      std::cout << "wrote registration.T_S_C (" << reference_space << ") to " << o.config_path
                << "\n";
    }
  }
}

}  // namespace

void register_register_camera(CLI::App& app) {
  auto o = std::make_shared<RegisterCameraOptions>();
  CLI::App* cmd = app.add_subcommand("register-camera",
                                     "Register the camera in the XR space (T_S_C) from places "
                                     "where the cube touched a tracked controller");
  cmd->add_option("--pairs", o->pairs_path,
                  "CSV: p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z[,q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z]")
      ->required();
  cmd->add_option(
      "--offset", o->offset,
      "x,y,z: the cube's centre in the controller's grip frame, m (needs the q_S_G columns)");
  CLI::Option* config =
      cmd->add_option("--config", o->config_path, "Configuration JSON to store the result in");
  CLI::Option* write =
      cmd->add_flag("--write", o->write, "Write registration.T_S_C into --config (atomically)");
  write->needs(config);
  config->needs(write);
  cmd->add_flag("--json", o->json, "Print the result as one JSON object");
  cmd->callback(command_callback("register-camera", [o] {
    keep_stdout_for_data();
    run_register_camera(*o);
  }));
}

}  // namespace cubexr::tools
