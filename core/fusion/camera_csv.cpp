#include "core/fusion/camera_csv.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "core/imu/csv_fields.hpp"

namespace cubexr::fusion {
namespace {

using imu::fail_csv;
using imu::parse_csv_number;
using imu::split_csv_fields;
using imu::trim_csv_field;

// Reads a CSV whose columns `names` are all required (found by header name, extra columns
// ignored); calls `on_row(values)` with the values in the order of `names`, per data row.
template <size_t N, typename OnRow>
void read_columns(const std::string& path, const std::array<const char*, N>& names, OnRow on_row) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ":1: empty file (no header)");
  std::vector<std::string_view> fields;
  split_csv_fields(line, fields);
  std::array<size_t, N> cols{};
  for (size_t k = 0; k < N; ++k) {
    bool found = false;
    for (size_t i = 0; i < fields.size() && !found; ++i) {
      if (trim_csv_field(fields[i]) == names[k]) {
        cols[k] = i;
        found = true;
      }
    }
    if (!found) fail_csv(path, 1, std::string("missing required column '") + names[k] + "'");
  }
  std::array<double, N> values{};
  size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim_csv_field(line).empty()) continue;
    split_csv_fields(line, fields);
    for (size_t k = 0; k < N; ++k) {
      if (cols[k] >= fields.size()) {
        fail_csv(path, line_no,
             std::string("column '") + names[k] + "': missing (only " +
                 std::to_string(fields.size()) + " fields)");
      }
      values[k] = parse_csv_number(fields[cols[k]], path, line_no, names[k]);
    }
    on_row(values);
  }
}

// %.9g, but NaN always as "nan" (glibc would write "-nan" for a negative one), so that the
// files read back the same everywhere.
void put_number(std::string& out, double value) {
  if (std::isnan(value)) {
    out += "nan";
    return;
  }
  std::array<char, 32> buffer{};
  const int n = std::snprintf(buffer.data(), buffer.size(), "%.9g", value);
  out.append(buffer.data(), static_cast<size_t>(n));
}

void put_pose(std::string& out, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  for (int i = 0; i < 3; ++i) {
    out += ',';
    put_number(out, p[i]);
  }
  for (const double v : {q.w(), q.x(), q.y(), q.z()}) {
    out += ',';
    put_number(out, v);
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot open for writing");
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) throw std::runtime_error(path + ": write failed");
}

}  // namespace

std::vector<CameraCsvRow> read_camera_csv(const std::string& path) {
  static constexpr std::array<const char*, 9> kNames = {"t_s", "arrival_s", "px", "py", "pz",
                                                        "qw",  "qx",        "qy", "qz"};
  std::vector<CameraCsvRow> rows;
  read_columns(path, kNames, [&rows](const std::array<double, 9>& v) {
    CameraCsvRow row;
    row.t_s = v[0];
    row.arrival_s = v[1];
    row.p_W_M = Eigen::Vector3d(v[2], v[3], v[4]);
    // Kept as written (not normalised): the fusion judges the quaternion.
    row.q_W_M = Eigen::Quaterniond(v[5], v[6], v[7], v[8]);
    rows.push_back(row);
  });
  return rows;
}

void write_camera_csv(const std::string& path, const std::vector<CameraCsvRow>& rows) {
  std::string text = "t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n";
  text.reserve(text.size() + rows.size() * 120);
  for (const CameraCsvRow& row : rows) {
    put_number(text, row.t_s);
    text += ',';
    put_number(text, row.arrival_s);
    put_pose(text, row.p_W_M, row.q_W_M);
    text += '\n';
  }
  write_text(path, text);
}

std::vector<PoseCsvRow> read_pose_csv(const std::string& path) {
  static constexpr std::array<const char*, 8> kNames = {"t_s", "px", "py", "pz",
                                                        "qw",  "qx", "qy", "qz"};
  std::vector<PoseCsvRow> rows;
  read_columns(path, kNames, [&rows](const std::array<double, 8>& v) {
    PoseCsvRow row;
    row.t_s = v[0];
    row.p_W_M = Eigen::Vector3d(v[1], v[2], v[3]);
    row.q_W_M = Eigen::Quaterniond(v[4], v[5], v[6], v[7]);
    rows.push_back(row);
  });
  return rows;
}

void write_pose_csv(const std::string& path, const std::vector<PoseCsvRow>& rows) {
  std::string text = "t_s,px,py,pz,qw,qx,qy,qz\n";
  text.reserve(text.size() + rows.size() * 110);
  for (const PoseCsvRow& row : rows) {
    put_number(text, row.t_s);
    put_pose(text, row.p_W_M, row.q_W_M);
    text += '\n';
  }
  write_text(path, text);
}

CameraPose to_camera_pose(const CameraCsvRow& row) {
  // llround of NaN or of a time beyond ±292 years has no defined result.
  const auto to_ns = [](double t_s) {
    return std::isfinite(t_s) && std::abs(t_s) < 9e9 ? seconds_to_ns(t_s) : INT64_MIN;
  };
  CameraPose pose;
  pose.t_exposure_ns = to_ns(row.t_s);
  pose.t_arrival_ns = to_ns(row.arrival_s);
  pose.q_W_M = row.q_W_M;
  pose.p_W_M = row.p_W_M;
  return pose;
}

}  // namespace cubexr::fusion
