// `cubexr sim` in-process: arguments that would make cube i's id or port (id + i, port + i) run
// past their last value, or an unknown camera profile, are refused before any cube starts.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "tests/support/cli_runner.hpp"
#include "tools/commands.hpp"

namespace {

int run_sim(const std::vector<std::string>& args, std::string* err) {
  return cubexr::testing::run_cli_command(cubexr::tools::register_sim, "sim", args, err);
}

// Issue 19: the second cube of `--id ffffffffffff --count 2` wrapped round to 000000000000.
TEST(SimCli, IdsThatWouldWrapAreRefused) {
  std::string err;
  EXPECT_EQ(
      run_sim({"--id", "ffffffffffff", "--count", "2", "--port", "0", "--seconds", "0.1"}, &err),
      2);
  EXPECT_NE(err.find("ffffffffffff"), std::string::npos) << err;
  EXPECT_NE(err.find("--count 2"), std::string::npos) << err;
  EXPECT_NE(err.find("fffffffffffe"), std::string::npos) << err;  // the last id that fits
}

TEST(SimCli, PortsThatWouldWrapAreRefused) {
  std::string err;
  EXPECT_EQ(run_sim({"--port", "65535", "--count", "3", "--seconds", "0.1"}, &err), 2);
  EXPECT_NE(err.find("--port 65535"), std::string::npos) << err;
  EXPECT_NE(err.find("65533"), std::string::npos) << err;
}

// Issue 14: an unknown camera profile is refused before anything starts, naming it and the
// known ones (the option every simulating command shares).
TEST(SimCli, AnUnknownCameraProfileIsRefusedWithTheKnownOnes) {
  std::string err;
  EXPECT_EQ(run_sim({"--camera-port", "0", "--camera-profile", "webcam9", "--seconds", "0.1"}, &err),
            CLI::ValidationError("x", "y").get_exit_code());
  CLI::App app;
  std::string profile;
  cubexr::tools::add_camera_profile_option(app, profile);
  try {
    app.parse(std::vector<std::string>{"webcam9", "--camera-profile"});
    FAIL() << "accepted";
  } catch (const CLI::ValidationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("webcam9"), std::string::npos) << what;
    for (const char* known : {"ideal", "webcam", "webcam-short", "linear"}) {
      EXPECT_NE(what.find(known), std::string::npos) << what;
    }
  }
  app.parse(std::vector<std::string>{"webcam-short", "--camera-profile"});
  EXPECT_EQ(profile, "webcam-short");
}

}  // namespace
