#include "tests/runtime/params.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace cubexr::test_runtime {
namespace {

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return (value != nullptr && value[0] != '\0') ? value : nullptr;
}

void complain(const char* name, const char* value) {
  std::fprintf(stderr, "cubexr test runtime: ignoring %s='%s' (malformed)\n", name, value);
}

void read_int(const char* name, int64_t& out, int64_t min_value) {
  const char* value = env(name);
  if (value == nullptr) return;
  char* end = nullptr;
  const long long parsed = std::strtoll(value, &end, 10);
  if (end == value || *end != '\0' || parsed < min_value) {
    complain(name, value);
    return;
  }
  out = parsed;
}

void read_pose(const char* name, XrPosef& out) {
  const char* value = env(name);
  if (value == nullptr) return;
  std::istringstream in(value);
  double v[7];
  for (double& x : v) {
    if (!(in >> x)) {
      complain(name, value);
      return;
    }
  }
  const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (norm < 1e-6) {
    complain(name, value);
    return;
  }
  out.position = {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
  out.orientation = {static_cast<float>(v[4] / norm), static_cast<float>(v[5] / norm),
                     static_cast<float>(v[6] / norm), static_cast<float>(v[3] / norm)};
}

}  // namespace

Params params_from_environment() {
  Params p;
  if (const char* value = env("CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME")) {
    p.headless_zero_time = std::string(value) != "0";
  }
  read_int("CUBEXR_TEST_RUNTIME_FRAME_PERIOD_NS", p.frame_period_ns, 1'000'000);
  read_int("CUBEXR_TEST_RUNTIME_TIME_OFFSET_NS", p.time_offset_ns, INT64_MIN);
  read_int("CUBEXR_TEST_RUNTIME_SELECT_TOGGLE_MS", p.select_toggle_ms, 0);
  read_pose("CUBEXR_TEST_RUNTIME_RIGHT_GRIP_POSE", p.right_grip_in_stage);
  return p;
}

}  // namespace cubexr::test_runtime
