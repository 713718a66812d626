// Writes the probe's output: one compact JSON object per line, flushed at once so that a reader
// on a pipe (cubexr demo, the tests) sees every line as it is produced.
#pragma once

#include <json/json.h>

#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "tools/probe/probe_sample.hpp"

namespace cubexr::tools::probe {

struct JsonLineWriterParams {
  // Digits after the decimal point: 1 µm, 1e-6 in a quaternion, 1 µs in t_host_s.
  int decimals = 6;
};

class JsonLineWriter {
 public:
  explicit JsonLineWriter(std::ostream& out, const JsonLineWriterParams& params = {});

  void write_sample(const ProbeSample& sample);
  // {"event": "interaction_profile_changed", "profile": <path or null>}
  void write_profile_changed(const std::optional<std::string>& profile);

  // The JSON value of a sample, as written (for tests and for other writers).
  static Json::Value to_json(const ProbeSample& sample);

 private:
  void write(const Json::Value& value);

  std::ostream& out_;
  std::unique_ptr<Json::StreamWriter> writer_;
};

}  // namespace cubexr::tools::probe
