// The plain-number CSV files of cubexr (IMU recordings, camera streams, poses): one parser for
// their fields, so every reader reports a bad field the same way — "file:line: column 'x': ...".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cubexr::imu {

// Splits one line at commas (no quoting: the files hold numbers only). A trailing '\r' is
// dropped so files written on Windows read the same.
void split_csv_fields(std::string_view line, std::vector<std::string_view>& fields);

// Without leading/trailing spaces, tabs and '\r'.
std::string_view trim_csv_field(std::string_view s);

// Throws std::runtime_error("path:line: what").
[[noreturn]] void fail_csv(const std::string& path, size_t line, const std::string& what);

// The whole field as a number (strtod: "nan" and "inf" accepted); else fail_csv naming the
// column, for an empty field or trailing characters.
double parse_csv_number(std::string_view field, const std::string& path, size_t line,
                        std::string_view column);

}  // namespace cubexr::imu
