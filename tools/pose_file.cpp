#include "tools/pose_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

namespace cubexr::tools {
namespace {

constexpr const char* kColumns[] = {"image", "px", "py", "pz", "qw", "qx", "qy", "qz"};
constexpr size_t kColumnCount = 8;
// A quaternion further than this from unit norm is a mistake in the file, not rounding.
constexpr double kUnitTolerance = 1e-3;

[[noreturn]] void bad_pose_file(const std::string& message) {
  throw std::runtime_error(message);
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

}  // namespace

std::vector<PoseFileRow> read_pose_file(const std::string& path, const PoseFileRules& rules) {
  std::ifstream in(path);
  if (!in) bad_pose_file(path + ": cannot open the poses file");
  std::string line;
  std::string expected_header;
  for (const char* c : kColumns)
    expected_header += (expected_header.empty() ? "" : ",") + std::string(c);
  if (!std::getline(in, line) ||
      split(line) != std::vector<std::string>(std::begin(kColumns), std::end(kColumns))) {
    bad_pose_file(path + ":1: expected the header '" + expected_header + "'");
  }
  std::vector<PoseFileRow> rows;
  std::set<std::string> seen;
  for (int line_number = 2; std::getline(in, line); ++line_number) {
    if (trim(line).empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    const std::vector<std::string> fields = split(line);
    if (fields.size() != kColumnCount) {
      bad_pose_file(where + "expected " + std::to_string(kColumnCount) + " columns (" +
                    expected_header + "), got " + std::to_string(fields.size()));
    }
    PoseFileRow row;
    row.image = fields[0];
    std::string ext = std::filesystem::path(row.image).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const bool named = !row.image.empty() && row.image.find_first_of("/\\") == std::string::npos;
    if (!named || (rules.png_only && ext != ".png")) {
      bad_pose_file(where + "column 'image': expected a file name" +
                    (rules.png_only ? " ending in .png" : "") + " (no directories), got '" +
                    row.image + "'");
    }
    if (rules.unique_images && !seen.insert(row.image).second) {
      bad_pose_file(where + "column 'image': '" + row.image + "' has a row already");
    }
    double v[7];
    for (size_t i = 1; i < kColumnCount; ++i) {
      const std::string& f = fields[i];
      char* end = nullptr;
      v[i - 1] = f.empty() ? NAN : std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(v[i - 1])) {
        bad_pose_file(where + "column '" + kColumns[i] + "': expected a finite number, got '" + f +
                      "'");
      }
    }
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > kUnitTolerance) {
      bad_pose_file(where + "columns 'qw'..'qz': expected a unit quaternion, norm is " +
                    std::to_string(q.norm()));
    }
    row.T_C_B.linear() = q.normalized().toRotationMatrix();
    row.T_C_B.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace cubexr::tools
