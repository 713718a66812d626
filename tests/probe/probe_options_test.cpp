// cubexr-probe's command line: defaults, every option, and what counts as bad usage.
#include "tools/probe/probe_options.hpp"

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace {

using cubexr::tools::probe::add_probe_options;
using cubexr::tools::probe::BaseSpace;
using cubexr::tools::probe::Hand;
using cubexr::tools::probe::ProbeOptions;

ProbeOptions parse(std::vector<std::string> args) {
  CLI::App app;
  ProbeOptions options;
  add_probe_options(app, options);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  app.parse(reversed);
  return options;
}

TEST(ProbeOptions, Defaults) {
  const ProbeOptions o = parse({});
  EXPECT_EQ(o.hand, Hand::kRight);
  EXPECT_EQ(o.space, BaseSpace::kStage);
  EXPECT_DOUBLE_EQ(o.rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(o.duration_s, 0.0);
  EXPECT_EQ(o.frames, 0u);
  EXPECT_EQ(o.log_level, "info");
  EXPECT_DOUBLE_EQ(o.ahead_ms, 0.0);
}

TEST(ProbeOptions, EveryOption) {
  const ProbeOptions o = parse({"--hand", "left", "--space", "LOCAL", "--rate", "25", "--duration",
                                "1.5", "--frames", "7", "--log-level", "debug", "--ahead-ms", "40"});
  EXPECT_EQ(o.hand, Hand::kLeft);
  EXPECT_EQ(o.space, BaseSpace::kLocal);
  EXPECT_DOUBLE_EQ(o.rate_hz, 25.0);
  EXPECT_DOUBLE_EQ(o.duration_s, 1.5);
  EXPECT_EQ(o.frames, 7u);
  EXPECT_EQ(o.log_level, "debug");
  EXPECT_DOUBLE_EQ(o.ahead_ms, 40.0);
}

TEST(ProbeOptions, NamesIgnoreCase) {
  const ProbeOptions o = parse({"--hand", "RIGHT", "--space", "local"});
  EXPECT_EQ(o.hand, Hand::kRight);
  EXPECT_EQ(o.space, BaseSpace::kLocal);
}

TEST(ProbeOptions, BadValuesAreParseErrors) {
  const std::vector<std::vector<std::string>> bad = {
      {"--hand", "middle"}, {"--space", "VIEW"},     {"--rate", "0"},
      {"--rate", "-3"},     {"--rate", "5000"},      {"--frames", "0"},
      {"--frames", "-1"},   {"--frames", "x"},       {"--frames", "99999999999999999999999"},
      {"--duration", "0"},  {"--log-level", "loud"}, {"--no-such-option"},
      {"--ahead-ms", "-5"}, {"--ahead-ms", "2000"},
      {"positional"}};
  for (const auto& args : bad) {
    EXPECT_THROW(parse(args), CLI::ParseError) << args[0] << (args.size() > 1 ? " " + args[1] : "");
  }
}

TEST(ProbeOptions, HelpDescribesTheOutput) {
  CLI::App app;
  ProbeOptions options;
  add_probe_options(app, options);
  const std::string help = app.help();
  EXPECT_NE(help.find("w, x, y, z"), std::string::npos) << help;
  EXPECT_NE(help.find("Exit codes"), std::string::npos) << help;
  EXPECT_NE(help.find("XR_KHR_convert_timespec_time"), std::string::npos) << help;
}

TEST(ProbeOptions, HandPaths) {
  EXPECT_STREQ(cubexr::tools::probe::hand_path(Hand::kLeft), "/user/hand/left");
  EXPECT_STREQ(cubexr::tools::probe::hand_path(Hand::kRight), "/user/hand/right");
}

}  // namespace
