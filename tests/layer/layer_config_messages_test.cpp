// What a user reads when the configuration goes wrong (issue 19, "Messages"): configuration
// errors are warnings, a path that is not a file says what it is, the parser's own failures name
// the file, a device id is checked when it is read, and FFmpeg's messages go to the layer's log.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/vision/frame_source.hpp"
#include "driver/hooks_factory.hpp"
#include "driver/layer_activation.hpp"
#include "driver/layer_config.hpp"
#include "driver/layer_log.hpp"
#include "tests/support/scoped_env.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/text_file.hpp"

namespace cubexr::driver {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

// The layer's log to a file at `level` for the test's length, stderr again afterwards.
class LogToFile {
 public:
  LogToFile(const std::string& path, const std::string& level) : path_(path) {
    EXPECT_TRUE(configure_log({level, path}));
  }
  ~LogToFile() { configure_log({"info", ""}); }
  std::string text() const {
    layer_log().flush();
    return test::read_text(path_);
  }

 private:
  std::string path_;
};

// The message load_layer_config gives for `path` ("" when it reads).
std::string load_error(const std::string& path) {
  try {
    load_layer_config(path);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    return e.what();
  }
  return "";
}

TEST(LayerConfigMessages, AConfigurationErrorIsAWarning) {
  const testing::TempDir dir("layer_config_messages");
  test::write_text(dir.file("config.json"), R"({"camra": {}})");
  const LogToFile log(dir.file("layer.log"), "warn");  // CUBEXR_LOG_LEVEL=warn
  Activation activation;
  activation.config_path = dir.file("config.json");
  activation.config_found = true;
  const HooksChoice choice = make_layer_hooks(activation);
  EXPECT_THAT(choice.description, HasSubstr("passing everything through"));
  const std::string text = log.text();
  EXPECT_THAT(text, HasSubstr("[warning] configuration not used: " + dir.file("config.json") +
                              ": camra: unknown key; did you mean 'camera'?"));
}

TEST(LayerConfigMessages, APathThatIsNotAFileSaysWhatItIs) {
  const testing::TempDir dir("layer_config_messages");
  fs::create_directories(dir.file("folder.json"));
  fs::create_symlink(dir.file("loop_b.json"), dir.file("loop_a.json"));
  fs::create_symlink(dir.file("loop_a.json"), dir.file("loop_b.json"));
  fs::create_symlink(dir.file("gone.json"), dir.file("dangling.json"));
  const struct {
    std::string name;
    std::string what;
  } cases[] = {
      {"folder.json", "expected a configuration file (JSON), got a directory"},
      {"loop_a.json", "expected a configuration file (JSON), got a symbolic link loop"},
      {"dangling.json", "expected a configuration file (JSON), got a dangling symbolic link to '" +
                            dir.file("gone.json") + "'"},
  };
  for (const auto& c : cases) {
    const std::string path = dir.file(c.name);
    EXPECT_THAT(load_error(path), HasSubstr(path + ": " + c.what)) << c.name;
    // Found (not "no configuration"): the reading reports it, as a configuration error.
    test::EnvVar config("CUBEXR_CONFIG", path.c_str());
    const Activation activation = resolve_activation();
    EXPECT_TRUE(activation.config_found) << c.name;
    EXPECT_TRUE(activation.active()) << c.name << ": " << activation.pass_through_reason;
    const LogToFile log(dir.file("layer.log"), "warn");
    make_layer_hooks(activation);
    EXPECT_THAT(log.text(), HasSubstr(path + ": " + c.what)) << c.name;
  }
  // Nothing there at all is still the quiet "no configuration".
  EXPECT_EQ(load_error(dir.file("missing.json")),
            dir.file("missing.json") + ": no configuration file there");
}

TEST(LayerConfigMessages, TheParsersOwnFailureNamesTheFile) {
  const testing::TempDir dir("layer_config_messages");
  // 10 MB of '[': deeper than jsoncpp's nesting limit, which it throws rather than reports.
  {
    std::ofstream out(dir.file("deep.json"), std::ios::binary);
    const std::string block(1 << 20, '[');
    for (int i = 0; i < 10; ++i) out << block;
  }
  EXPECT_THAT(load_error(dir.file("deep.json")),
              HasSubstr(dir.file("deep.json") + ": not valid JSON: Exceeded stackLimit in readValue()"));
}

TEST(LayerConfigMessages, WellFormedDeviceSelectorsRead) {
  const testing::TempDir dir("layer_config_messages");
  for (const std::string id : {"a4cf12f0e1d2", "A4:CF:12:F0:E1:D2", "a4-cf-12-f0-e1-d2",
                               "0xa4cf12f0e1d2", "10.0.0.7", "10.0.0.7:51730", "cube.local",
                               "cube-1.lan:5000", "localhost"}) {
    test::write_text(dir.file("config.json"), R"({"device": {"id": ")" + id + R"("}})");
    EXPECT_EQ(load_error(dir.file("config.json")), "") << id;
  }
}

// FFmpeg (through OpenCV's capture of a network camera) says why a camera does not open: with
// its messages routed, in the layer's log as "ffmpeg: ...", and nothing on stderr.
TEST(LayerConfigMessages, FfmpegsMessagesGoToTheLayersLog) {
  const testing::TempDir dir("layer_config_messages");
  const LogToFile log(dir.file("layer.log"), "info");
  // Port 1 on loopback: refused at once.
  const auto open_refused_camera = [] {
    ::testing::internal::CaptureStderr();
    EXPECT_ANY_THROW(vision::open_frame_source("http://127.0.0.1:1/stream.mjpg", {}));
    return ::testing::internal::GetCapturedStderr();
  };
  // Not routed (nothing in this test binary routes before): FFmpeg writes to stderr itself.
  EXPECT_THAT(open_refused_camera(), HasSubstr("Connection to tcp://127.0.0.1:1 failed"));
  ASSERT_TRUE(route_ffmpeg_log());
  const std::string stderr_text = open_refused_camera();
  EXPECT_THAT(stderr_text, Not(HasSubstr("Connection"))) << stderr_text;
  EXPECT_THAT(log.text(), HasSubstr("[error] ffmpeg: [tcp @ "));
  EXPECT_THAT(log.text(), HasSubstr("Connection to tcp://127.0.0.1:1 failed"));
}

}  // namespace
}  // namespace cubexr::driver
