// A temporary home for tests that install the OpenXR layer and run applications over the real
// loader: HOME and the XDG folders inside it, the loader's other search paths at an empty folder
// (nothing installed on the machine joins the chain), the cubexr variables cleared, the test
// runtime selected. Children (install.sh, the probe) inherit the environment. Removed, and the
// environment restored, at destruction.
#pragma once

#include <stdlib.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>

#include "tests/support/scoped_env.hpp"

namespace cubexr::test {

class IsolatedXrHome {
 public:
  // Throws std::runtime_error when the temporary folder cannot be made.
  IsolatedXrHome(const std::string& name, const std::string& runtime_manifest) {
    std::string pattern =
        (std::filesystem::temp_directory_path() / (name + "-XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("mkdtemp " + pattern + " failed");
    }
    root_ = pattern;
    std::filesystem::create_directories(home());
    std::filesystem::create_directories(empty());
    env_.set("HOME", home().string());
    env_.set("XDG_DATA_HOME", data_home().string());
    env_.set("XDG_CONFIG_HOME", config_home().string());
    env_.set("XDG_DATA_DIRS", empty().string());
    env_.set("XDG_CONFIG_DIRS", empty().string());
    env_.set("XR_API_LAYER_PATH", empty().string());
    env_.set("XR_RUNTIME_JSON", runtime_manifest);
    for (const char* cleared : {"XR_ENABLE_API_LAYERS", "XR_LOADER_DEBUG", "CUBEXR_LAYER_ENABLE",
                                "CUBEXR_LAYER_DISABLE", "CUBEXR_CONFIG", "CUBEXR_LOG_LEVEL",
                                "CUBEXR_LOG_FILE"}) {
      env_.set(cleared, std::nullopt);
    }
  }
  ~IsolatedXrHome() {
    std::error_code ignored;
    std::filesystem::remove_all(root_, ignored);
  }
  IsolatedXrHome(const IsolatedXrHome&) = delete;
  IsolatedXrHome& operator=(const IsolatedXrHome&) = delete;

  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path home() const { return root_ / "home"; }
  std::filesystem::path data_home() const { return root_ / "data"; }
  std::filesystem::path config_home() const { return root_ / "config"; }
  std::filesystem::path empty() const { return root_ / "empty"; }
  ScopedEnv& env() { return env_; }

 private:
  std::filesystem::path root_;
  ScopedEnv env_;  // restored before the folder goes (declared after it)
};

}  // namespace cubexr::test
