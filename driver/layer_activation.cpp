#include "driver/layer_activation.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace cubexr::driver {

namespace {

const char* non_empty_env(const char* name) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? value : nullptr;
}

}  // namespace

std::string config_path_from_environment() {
  if (const char* explicit_path = non_empty_env("CUBEXR_CONFIG")) return explicit_path;
  if (const char* xdg = non_empty_env("XDG_CONFIG_HOME")) {
    return (std::filesystem::path(xdg) / "cubexr" / "config.json").string();
  }
  if (const char* home = non_empty_env("HOME")) {
    return (std::filesystem::path(home) / ".config" / "cubexr" / "config.json").string();
  }
  return {};
}

Activation resolve_activation() noexcept {
  Activation activation;
  try {
    activation.config_path = config_path_from_environment();
    if (activation.config_path.empty()) {
      activation.pass_through_reason =
          "no configuration: none of CUBEXR_CONFIG, XDG_CONFIG_HOME, HOME is set";
      return activation;
    }
    // Anything at the path (a directory, a dangling or looping link) is the configuration the
    // user meant: reading it reports what it is, as a configuration error (hooks_factory.hpp).
    std::error_code error;
    activation.config_found =
        std::filesystem::symlink_status(activation.config_path, error).type() !=
        std::filesystem::file_type::not_found;
    if (!activation.config_found) {
      activation.pass_through_reason = "no configuration at '" + activation.config_path + "'";
      return activation;
    }
    // The configuration exists: reading it is the behaviour's (hooks_factory.hpp), which
    // passes through after logging what is wrong with it.
  } catch (const std::exception& e) {
    activation.pass_through_reason = std::string("cannot resolve the configuration: ") + e.what();
  } catch (...) {
    activation.pass_through_reason = "cannot resolve the configuration";
  }
  return activation;
}

}  // namespace cubexr::driver
