#include "core/imu/csv_fields.hpp"

#include <cstdlib>
#include <stdexcept>

namespace cubexr::imu {

void split_csv_fields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string_view trim_csv_field(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

void fail_csv(const std::string& path, size_t line, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
}

double parse_csv_number(std::string_view field, const std::string& path, size_t line,
                        std::string_view column) {
  const std::string text(trim_csv_field(field));
  const std::string name = "column '" + std::string(column) + "': ";
  if (text.empty()) fail_csv(path, line, name + "empty field");
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) fail_csv(path, line, name + "not a number: '" + text + "'");
  return value;
}

}  // namespace cubexr::imu
