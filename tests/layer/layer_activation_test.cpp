// Where the layer looks for its configuration, why it passes through, and its log file.
#include "driver/layer_activation.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "driver/layer_log.hpp"
#include "tests/support/scoped_env.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::driver {
namespace {

using cubexr::test::EnvVar;

TEST(LayerActivation, ConfigurationPathFollowsTheEnvironment) {
  EnvVar home("HOME", "/home/someone");
  {
    EnvVar xdg("XDG_CONFIG_HOME", nullptr);
    EnvVar config("CUBEXR_CONFIG", nullptr);
    EXPECT_EQ(config_path_from_environment(), "/home/someone/.config/cubexr/config.json");
  }
  {
    EnvVar xdg("XDG_CONFIG_HOME", "/xdg");
    EnvVar config("CUBEXR_CONFIG", nullptr);
    EXPECT_EQ(config_path_from_environment(), "/xdg/cubexr/config.json");
  }
  {
    EnvVar xdg("XDG_CONFIG_HOME", "/xdg");
    EnvVar config("CUBEXR_CONFIG", "/etc/my-cube.json");
    EXPECT_EQ(config_path_from_environment(), "/etc/my-cube.json");
  }
}

TEST(LayerActivation, PassesThroughAndSaysWhy) {
  cubexr::testing::TempDir dir("cubexr_layer_activation");
  {
    EnvVar config("CUBEXR_CONFIG", dir.file("missing.json").c_str());
    const Activation a = resolve_activation();
    EXPECT_FALSE(a.active());
    EXPECT_FALSE(a.config_found);
    EXPECT_NE(a.pass_through_reason.find("no configuration at"), std::string::npos);
    EXPECT_NE(a.pass_through_reason.find("missing.json"), std::string::npos);
  }
  {
    std::ofstream(dir.file("config.json")) << "{}\n";
    EnvVar config("CUBEXR_CONFIG", dir.file("config.json").c_str());
    const Activation a = resolve_activation();
    EXPECT_TRUE(a.config_found);
    // Found: active (whether it reads well is the behaviour's business, hooks_factory).
    EXPECT_TRUE(a.active());
    EXPECT_EQ(a.config_path, dir.file("config.json"));
  }
  {
    EnvVar config("CUBEXR_CONFIG", nullptr);
    EnvVar xdg("XDG_CONFIG_HOME", nullptr);
    EnvVar home("HOME", nullptr);
    const Activation a = resolve_activation();
    EXPECT_FALSE(a.active());
    EXPECT_TRUE(a.config_path.empty());
  }
}

TEST(LayerLog, WritesToTheConfiguredFileAndFallsBackToStderr) {
  cubexr::testing::TempDir dir("cubexr_layer_log");
  ASSERT_TRUE(configure_log({"debug", dir.file("layer.log")}));
  layer_log().debug("hello {}", 42);
  layer_log().flush();
  std::stringstream text;
  text << std::ifstream(dir.file("layer.log")).rdbuf();
  EXPECT_NE(text.str().find("hello 42"), std::string::npos);
  EXPECT_NE(text.str().find("[cubexr layer]"), std::string::npos);
  // A path that cannot be a file (below a file; spdlog creates missing folders): stderr, false.
  EXPECT_FALSE(configure_log({"info", dir.file("layer.log") + "/inside/a/file.log"}));
  EXPECT_FALSE(configure_log({"loud", ""}));  // unknown level: info, and false
  EXPECT_TRUE(configure_log({"info", ""}));
}

}  // namespace
}  // namespace cubexr::driver
