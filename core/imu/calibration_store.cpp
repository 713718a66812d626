#include "core/imu/calibration_store.hpp"

#include <json/json.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

namespace cubexr::imu {

void fail_calibration_key(const std::string& source, const std::string& key,
                          const std::string& expected) {
  throw CalibrationFileError(source + ": key '" + key + "': expected " + expected);
}

void check_calibration_keys(const Json::Value& object, const std::string& source,
                            const std::string& prefix, const std::set<std::string>& allowed) {
  for (const std::string& name : object.getMemberNames()) {
    if (allowed.count(name) == 0) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail_calibration_key(source, prefix + name, "one of: " + list + " (unknown key)");
    }
  }
}

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& key,
                       const std::string& expected) {
  fail_calibration_key(source, key, expected);
}

void check_keys(const Json::Value& object, const std::string& source, const std::string& prefix,
                const std::set<std::string>& allowed) {
  check_calibration_keys(object, source, prefix, allowed);
}

const Json::Value& require(const Json::Value& object, const char* name, const std::string& source,
                           const std::string& key) {
  if (!object.isMember(name)) fail(source, key, "this key to be present");
  return object[name];
}

double read_number(const Json::Value& value, const std::string& source, const std::string& key) {
  if (!value.isNumeric() || !std::isfinite(value.asDouble())) fail(source, key, "a finite number");
  return value.asDouble();
}

Eigen::Vector3d read_vector(const Json::Value& value, const std::string& source,
                            const std::string& key) {
  if (!value.isArray() || value.size() != 3) fail(source, key, "an array of 3 numbers");
  Eigen::Vector3d v;
  for (Json::ArrayIndex i = 0; i < 3; ++i) {
    if (!value[i].isNumeric() || !std::isfinite(value[i].asDouble())) {
      fail(source, key, "an array of 3 finite numbers");
    }
    v(static_cast<Eigen::Index>(i)) = value[i].asDouble();
  }
  return v;
}

Eigen::Matrix3d read_matrix(const Json::Value& value, const std::string& source,
                            const std::string& key) {
  const char* what = "a 3x3 matrix (an array of 3 rows of 3 finite numbers)";
  if (!value.isArray() || value.size() != 3) fail(source, key, what);
  Eigen::Matrix3d m;
  for (Json::ArrayIndex r = 0; r < 3; ++r) {
    const Json::Value& row = value[r];
    if (!row.isArray() || row.size() != 3) fail(source, key, what);
    for (Json::ArrayIndex c = 0; c < 3; ++c) {
      if (!row[c].isNumeric() || !std::isfinite(row[c].asDouble())) fail(source, key, what);
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = row[c].asDouble();
    }
  }
  return m;
}

void require_invertible(const Eigen::Matrix3d& m, const std::string& source,
                        const std::string& key) {
  // Eigenvalues of m^T m are the squared singular values.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.transpose() * m);
  if (!(eig.eigenvalues()(0) > 1e-18 * eig.eigenvalues()(2))) {
    fail(source, key, "an invertible 3x3 matrix");
  }
}

Json::Value vector_json(const Eigen::Vector3d& v) {
  Json::Value a(Json::arrayValue);
  for (int i = 0; i < 3; ++i) a.append(v(i));
  return a;
}

Json::Value matrix_json(const Eigen::Matrix3d& m) {
  Json::Value a(Json::arrayValue);
  for (int r = 0; r < 3; ++r) {
    Json::Value row(Json::arrayValue);
    for (int c = 0; c < 3; ++c) row.append(m(r, c));
    a.append(row);
  }
  return a;
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string compact_json(const Json::Value& value) {
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "";
  writer["precision"] = 17;
  return Json::writeString(writer, value);
}

}  // namespace

void ImuCalibration::apply(protocol::ImuSample& sample) const {
  using Map = Eigen::Map<Eigen::Vector3d>;
  Map gyr(sample.gyr_rad_s);
  Map acc(sample.acc_m_s2);
  gyr = apply_gyro(gyr);
  acc = apply_accel(acc);
  if (sample.mag_valid) {
    Map mag(sample.mag_uT);
    mag = apply_mag(mag);
  }
}

std::filesystem::path calibration_file_path(std::string_view device_id) {
  bool ok = !device_id.empty() && device_id.front() != '.';
  for (const char c : device_id) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                       (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    ok = ok && plain;
  }
  if (!ok) {
    throw std::invalid_argument("device id '" + std::string(device_id) +
                                "': expected letters, digits, '_', '-', '.' (not leading)");
  }
  std::filesystem::path base;
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg != nullptr && *xdg != '\0') {
    base = xdg;
  } else {
    const char* home = std::getenv("HOME");
    if (home == nullptr || *home == '\0') {
      throw std::runtime_error("calibration file: neither XDG_DATA_HOME nor HOME is set");
    }
    base = std::filesystem::path(home) / ".local" / "share";
  }
  return base / "cubexr" / "devices" / (std::string(device_id) + ".json");
}

ImuCalibration parse_calibration(const std::string& json_text, const std::string& source) {
  Json::CharReaderBuilder builder;
  Json::CharReaderBuilder::strictMode(&builder.settings_);
  Json::Value root;
  std::string errors;
  std::istringstream in(json_text);
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    throw CalibrationFileError(source + ": not valid JSON: " + errors);
  }
  if (!root.isObject()) fail(source, "(root)", "a JSON object");
  check_keys(root, source, "",
             {"version", "device_id", "saved_utc", "gyro", "accel", "mag", "force"});
  ImuCalibration cal;
  const Json::Value& version = require(root, "version", source, "version");
  if (!version.isInt() || version.asInt() != ImuCalibration::kVersion) {
    fail(source, "version", "the integer " + std::to_string(ImuCalibration::kVersion));
  }
  if (root.isMember("device_id")) {
    if (!root["device_id"].isString()) fail(source, "device_id", "a string");
    cal.device_id = root["device_id"].asString();
  }
  if (root.isMember("saved_utc")) {
    if (!root["saved_utc"].isString()) fail(source, "saved_utc", "a string (ISO 8601 UTC)");
    cal.saved_utc = root["saved_utc"].asString();
  }
  if (root.isMember("gyro")) {
    const Json::Value& g = root["gyro"];
    if (!g.isObject()) fail(source, "gyro", "an object");
    check_keys(g, source, "gyro.", {"bias_rad_s", "correction_matrix"});
    cal.has_gyro = true;
    cal.gyro_bias_rad_s =
        read_vector(require(g, "bias_rad_s", source, "gyro.bias_rad_s"), source, "gyro.bias_rad_s");
    if (g.isMember("correction_matrix")) {
      cal.gyro_correction = read_matrix(g["correction_matrix"], source, "gyro.correction_matrix");
      require_invertible(cal.gyro_correction, source, "gyro.correction_matrix");
    }
  }
  if (root.isMember("accel")) {
    const Json::Value& a = root["accel"];
    if (!a.isObject()) fail(source, "accel", "an object");
    check_keys(a, source, "accel.", {"bias_m_s2", "correction_matrix"});
    cal.has_accel = true;
    cal.accel_bias_m_s2 = read_vector(require(a, "bias_m_s2", source, "accel.bias_m_s2"), source,
                                      "accel.bias_m_s2");
    if (a.isMember("correction_matrix")) {
      cal.accel_correction =
          read_matrix(a["correction_matrix"], source, "accel.correction_matrix");
      require_invertible(cal.accel_correction, source, "accel.correction_matrix");
    }
  }
  if (root.isMember("mag")) {
    const Json::Value& m = root["mag"];
    if (!m.isObject()) fail(source, "mag", "an object");
    check_keys(m, source, "mag.",
               {"hard_iron_uT", "soft_iron", "alignment_R_I_M", "field_norm_uT", "residual_uT"});
    cal.has_mag = true;
    cal.mag_hard_iron_uT = read_vector(require(m, "hard_iron_uT", source, "mag.hard_iron_uT"),
                                       source, "mag.hard_iron_uT");
    if (m.isMember("soft_iron")) {
      const Eigen::Matrix3d k = read_matrix(m["soft_iron"], source, "mag.soft_iron");
      const double asymmetry = (k - k.transpose()).cwiseAbs().maxCoeff();
      const Eigen::LLT<Eigen::Matrix3d> llt(k);
      if (asymmetry > 1e-9 * k.cwiseAbs().maxCoeff() || llt.info() != Eigen::Success) {
        fail(source, "mag.soft_iron", "a symmetric positive-definite 3x3 matrix");
      }
      cal.mag_soft_iron = k;
    }
    if (m.isMember("alignment_R_I_M")) {
      const Eigen::Matrix3d r = read_matrix(m["alignment_R_I_M"], source, "mag.alignment_R_I_M");
      if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
          r.determinant() < 0.0) {
        fail(source, "mag.alignment_R_I_M", "a rotation matrix (orthonormal, determinant +1)");
      }
      cal.mag_alignment_R_I_M = r;
    }
    if (m.isMember("field_norm_uT")) {
      cal.mag_field_norm_uT = read_number(m["field_norm_uT"], source, "mag.field_norm_uT");
    }
    if (m.isMember("residual_uT")) {
      cal.mag_residual_uT = read_number(m["residual_uT"], source, "mag.residual_uT");
    }
  }
  if (root.isMember("force")) {
    const Json::Value& f = root["force"];
    if (!f.isObject()) fail(source, "force", "an object");
    cal.force_json = compact_json(f);
  }
  return cal;
}

// A device (/dev/full reads zeros for ever), a FIFO or a folder is never a calibration file:
// reading one would hang or mislead, and renaming over one would replace it.
void check_calibration_path(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status) || std::filesystem::is_regular_file(status)) return;
  throw CalibrationFileError(path.string() +
                             ": not a regular file (a calibration is a JSON file; name a file)");
}

ImuCalibration load_calibration(const std::filesystem::path& path) {
  check_calibration_path(path);
  std::ifstream in(path);
  if (!in) throw CalibrationFileError(path.string() + ": cannot open for reading");
  std::stringstream text;
  text << in.rdbuf();
  return parse_calibration(text.str(), path.string());
}

std::string to_json(const ImuCalibration& cal) {
  Json::Value root(Json::objectValue);
  root["version"] = ImuCalibration::kVersion;
  root["device_id"] = cal.device_id;
  root["saved_utc"] = cal.saved_utc;
  if (cal.has_gyro) {
    root["gyro"]["bias_rad_s"] = vector_json(cal.gyro_bias_rad_s);
    root["gyro"]["correction_matrix"] = matrix_json(cal.gyro_correction);
  }
  if (cal.has_accel) {
    root["accel"]["bias_m_s2"] = vector_json(cal.accel_bias_m_s2);
    root["accel"]["correction_matrix"] = matrix_json(cal.accel_correction);
  }
  if (cal.has_mag) {
    Json::Value& m = root["mag"];
    m["hard_iron_uT"] = vector_json(cal.mag_hard_iron_uT);
    m["soft_iron"] = matrix_json(cal.mag_soft_iron);
    m["alignment_R_I_M"] = matrix_json(cal.mag_alignment_R_I_M);
    m["field_norm_uT"] = cal.mag_field_norm_uT;
    m["residual_uT"] = cal.mag_residual_uT;
  }
  if (!cal.force_json.empty()) {
    Json::CharReaderBuilder builder;
    Json::CharReaderBuilder::strictMode(&builder.settings_);
    Json::Value force;
    std::string errors;
    std::istringstream in(cal.force_json);
    if (!Json::parseFromStream(builder, in, &force, &errors) || !force.isObject()) {
      throw std::invalid_argument("calibration: the force section is not a JSON object: " + errors);
    }
    root["force"] = force;
  }
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "  ";
  writer["precision"] = 17;  // doubles round-trip exactly
  return Json::writeString(writer, root) + "\n";
}

void save_calibration(const std::filesystem::path& path, ImuCalibration& calibration) {
  calibration.saved_utc = utc_now();
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) throw CalibrationFileError(path.string() + ": cannot create directory: " + ec.message());
  check_calibration_path(path);
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << to_json(calibration);
    out.close();  // a full disk may only show when the buffer is flushed
    if (!out) {
      std::filesystem::remove(temporary, ec);
      throw CalibrationFileError(temporary.string() + ": cannot write");
    }
  }
  std::filesystem::rename(temporary, path, ec);
  if (ec) throw CalibrationFileError(path.string() + ": cannot replace: " + ec.message());
}

}  // namespace cubexr::imu
