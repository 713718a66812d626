// Where the layer looks for its configuration, why it passes through, and its log file.
#include "driver/layer_activation.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "driver/layer_log.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::driver {
namespace {

// Sets one variable for a scope.
class EnvVar {
 public:
  EnvVar(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~EnvVar() {
    if (had_) {
      setenv(name_.c_str(), old_.c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }
  EnvVar(const EnvVar&) = delete;
  EnvVar& operator=(const EnvVar&) = delete;

 private:
  std::string name_, old_;
  bool had_ = false;
};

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
    // This build hosts no tracker: it still passes through, and says so.
    EXPECT_FALSE(a.active());
    EXPECT_NE(a.pass_through_reason.find("config.json"), std::string::npos);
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
