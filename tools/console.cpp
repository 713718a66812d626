// Console helpers shared by the subcommands.
#include <spdlog/sinks/ansicolor_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "core/protocol/device_client.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/sim/camera_profile.hpp"
#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {

void keep_stdout_for_data() {
  const auto logger = spdlog::default_logger();
  bool writes_to_stdout = false;
  for (const auto& sink : logger->sinks()) {
    writes_to_stdout = writes_to_stdout ||
                       dynamic_cast<spdlog::sinks::ansicolor_stdout_sink_mt*>(sink.get()) ||
                       dynamic_cast<spdlog::sinks::ansicolor_stdout_sink_st*>(sink.get()) ||
                       dynamic_cast<spdlog::sinks::stdout_sink_mt*>(sink.get()) ||
                       dynamic_cast<spdlog::sinks::stdout_sink_st*>(sink.get());
  }
  if (!writes_to_stdout) return;
  auto to_stderr = std::make_shared<spdlog::logger>(
      logger->name(), std::make_shared<spdlog::sinks::ansicolor_stderr_sink_mt>());
  to_stderr->set_level(logger->level());
  spdlog::set_default_logger(to_stderr);
}

protocol::DiscoveryTargets discovery_targets(const char* command,
                                             const std::vector<std::string>& targets,
                                             bool only_targets) {
  protocol::DiscoveryTargets result;
  if (only_targets) {
    result.interface_broadcasts = false;
    result.limited_broadcast = false;
    result.loopback_ports = false;
  }
  for (const std::string& text : targets) {
    std::string error;
    const auto endpoint = protocol::parse_endpoint(text, wire::kDefaultDevicePort, &error);
    if (!endpoint) {
      std::cerr << "cubexr " << command << ": bad --target " << error << "\n";
      throw CLI::RuntimeError(4);
    }
    result.extra.push_back(*endpoint);
  }
  return result;
}

std::unique_ptr<protocol::DeviceClient> connect_device(const char* command,
                                                       const std::string& device,
                                                       const std::vector<std::string>& targets,
                                                       bool only_targets, double timeout_s) {
  const auto fail = [command](int code, const std::string& message) {
    std::cerr << "cubexr " << command << ": " << message << "\n";
    throw CLI::RuntimeError(code);
  };
  protocol::DeviceClientParams params;
  params.device = device;
  params.targets = discovery_targets(command, targets, only_targets);
  std::unique_ptr<protocol::DeviceClient> client;
  try {
    client = std::make_unique<protocol::DeviceClient>(params);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  const protocol::ConnectResult result =
      client->connect(std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000.0)));
  if (result != protocol::ConnectResult::kConnected) {
    const protocol::DeviceClientStats stats = client->stats();
    client->stop();
    if (result == protocol::ConnectResult::kRejected) fail(3, stats.problem);
    fail(2, "device " + device + ": " + protocol::to_string(result));
  }
  return client;
}

std::vector<double> number_list(const char* command, const std::string& option,
                                const std::string& text, size_t count, const char* expected) {
  std::vector<double> values;
  size_t start = 0;
  bool ok = true;
  while (ok && start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string field = text.substr(start, comma - start);
    char* end = nullptr;
    const double v = std::strtod(field.c_str(), &end);
    ok = !field.empty() && end == field.c_str() + field.size() && std::isfinite(v);
    values.push_back(v);
    start = comma + 1;
  }
  if (!ok || values.size() != count) {
    std::cerr << "cubexr " << command << ": " << option << " '" << text << "': expected "
              << expected << "\n";
    throw CLI::RuntimeError(4);
  }
  return values;
}

std::vector<std::string> choices(const std::vector<std::string_view>& names) {
  return {names.begin(), names.end()};
}

CLI::Validator motion_check() {
  return CLI::Validator([](std::string& name) { return sim::motion_name_error(name); }, "MOTION");
}

bool display_available() {
  for (const char* name : {"DISPLAY", "WAYLAND_DISPLAY"}) {
    const char* v = std::getenv(name);
    if (v != nullptr && *v != '\0') return true;
  }
  return false;
}

CLI::Option* add_camera_profile_option(CLI::App& cmd, std::string& profile) {
  const CLI::Validator known(
      [](std::string& name) {
        try {
          (void)sim::camera_profile(name);
          return std::string();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
      },
      "PROFILE");
  return cmd
      .add_option("--camera-profile", profile,
                  "What the simulated camera renders: " + sim::camera_profile_list() +
                      " (docs/configuration.md, \"Camera profiles\")")
      ->check(known)
      ->capture_default_str();
}

void add_simulation_options(CLI::App& cmd, uint64_t& seed, std::string& grip, double& hold_s) {
  cmd.add_option("--seed", seed, "Seed of the simulation")->capture_default_str();
  cmd.add_option("--grip", grip, "Grip-force profile of the simulation")
      ->check(CLI::IsMember(choices(sim::GripProfile::names())))
      ->capture_default_str();
  cmd.add_option("--hold", hold_s, "Simulation: the cube lies still this long first (s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace cubexr::tools
