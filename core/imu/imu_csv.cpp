#include "core/imu/imu_csv.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "core/imu/csv_fields.hpp"

namespace cubexr::imu {
namespace {

constexpr int kMissing = -1;

}  // namespace

std::vector<ImuCsvRow> read_imu_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");

  std::string line;
  size_t line_no = 1;
  if (!std::getline(in, line)) throw std::runtime_error(path + ":1: empty file (no header)");
  std::vector<std::string_view> fields;
  split_csv_fields(line, fields);
  std::vector<std::string> header;
  header.reserve(fields.size());
  for (const auto f : fields) header.emplace_back(trim_csv_field(f));

  const auto find = [&](const char* name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return kMissing;
  };
  // Column order in `cols`: t, gyr xyz, acc xyz, mag xyz (required), ref wxyz, movement,
  // ref_p xyz.
  static constexpr std::array<const char*, 18> kNames = {
      "t_s",   "gyr_x",  "gyr_y",  "gyr_z",  "acc_x",  "acc_y",    "acc_z",  "mag_x",  "mag_y",
      "mag_z", "ref_qw", "ref_qx", "ref_qy", "ref_qz", "movement", "ref_px", "ref_py", "ref_pz"};
  constexpr size_t kRequired = 10;
  std::array<int, kNames.size()> cols{};
  for (size_t k = 0; k < kNames.size(); ++k) {
    cols[k] = find(kNames[k]);
    if (k < kRequired && cols[k] == kMissing) {
      fail_csv(path, 1, std::string("missing required column '") + kNames[k] + "'");
    }
  }
  const bool has_ref_cols =
      cols[10] != kMissing && cols[11] != kMissing && cols[12] != kMissing && cols[13] != kMissing;
  const bool has_movement = cols[14] != kMissing;
  const bool has_ref_p_cols = cols[15] != kMissing && cols[16] != kMissing && cols[17] != kMissing;

  std::vector<ImuCsvRow> rows;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim_csv_field(line).empty() || trim_csv_field(line) == "\r") continue;
    split_csv_fields(line, fields);
    const auto get = [&](size_t k) {
      const auto c = static_cast<size_t>(cols[k]);
      if (c >= fields.size()) {
        fail_csv(path, line_no,
             "column '" + std::string(kNames[k]) + "': missing (only " +
                 std::to_string(fields.size()) + " fields)");
      }
      return parse_csv_number(fields[c], path, line_no, kNames[k]);
    };
    ImuCsvRow row;
    row.t_s = get(0);
    for (int i = 0; i < 3; ++i) {
      const auto u = static_cast<size_t>(i);
      row.gyr_rad_s[i] = get(1 + u);
      row.acc_m_s2[i] = get(4 + u);
      row.mag_uT[i] = get(7 + u);
    }
    if (has_ref_cols) {
      const double w = get(10), x = get(11), y = get(12), z = get(13);
      row.has_ref = std::isfinite(w) && std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
      if (row.has_ref) row.ref_q_E_I = Eigen::Quaterniond(w, x, y, z).normalized();
    }
    if (has_ref_p_cols) {
      const Eigen::Vector3d p(get(15), get(16), get(17));
      row.has_ref_p = p.allFinite();
      if (row.has_ref_p) row.ref_p_E_m = p;
    }
    if (has_movement) {
      const double m = get(14);
      row.movement = std::isfinite(m) && m > 0.5;
    }
    rows.push_back(row);
  }
  return rows;
}

void write_attitude_csv(const std::string& path, const std::vector<double>& t_s,
                        const std::vector<Eigen::Quaterniond>& q_E_I) {
  if (t_s.size() != q_E_I.size()) {
    throw std::runtime_error(path + ": " + std::to_string(t_s.size()) + " times but " +
                             std::to_string(q_E_I.size()) + " orientations");
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot open for writing");
  bool ok = std::fputs("t_s,qw,qx,qy,qz\n", f) >= 0;
  for (size_t i = 0; i < t_s.size() && ok; ++i) {
    const Eigen::Quaterniond& q = q_E_I[i];
    ok = std::fprintf(f, "%.9g,%.9g,%.9g,%.9g,%.9g\n", t_s[i], q.w(), q.x(), q.y(), q.z()) > 0;
  }
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) throw std::runtime_error(path + ": write failed");
}

}  // namespace cubexr::imu
