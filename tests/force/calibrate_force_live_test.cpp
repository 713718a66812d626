// `cubexr calibrate force` live against a simulated cube (firmware host, loopback UDP): the
// non-interactive recording takes a stable reading of the simulated constant grip, converted
// with the divider from the device's hello.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/protocol/device_id.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::tools {
void register_calibrate(CLI::App& app);
}

namespace cubexr::force {
namespace {

TEST(CalibrateForceLive, RecordsAStableReadingFromASimulatedCube) {
  const cubexr::testing::TempDir dir("cubexr_calibrate_force_live");
  fwhost::SimulatedDeviceParams params;
  params.device_id = 0x020000000000ull | (static_cast<uint64_t>(getpid() & 0xFFFFFF) << 8) | 0x46;
  params.port = 0;
  params.imu_rate_hz = 200;
  params.cube.grip = "constant";  // 5 N on every channel
  params.cube.seed = 5;
  fwhost::SimulatedDevice device(params);
  device.start();
  const std::string id = protocol::format_device_id(params.device_id);
  std::string err;
  // The same load twice: recorded live, then the fit refuses one distinct load (exit 1).
  const int code = cubexr::testing::run_cli_command(
      tools::register_calibrate, "calibrate",
      {"force", "--device", id, "--target", "127.0.0.1:" + std::to_string(device.port()),
       "--only-targets", "--weights-n", "5,5", "--channel", "0", "--no-prompt",
       "--seconds-per-weight", "0.5", "--out", dir.file("cube.json")},
      &err);
  const double expected_v = device.cube().fsr(0).voltage_v(device.cube().grip_force_n(0, 0.0));
  device.stop();
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("at least 2"), std::string::npos) << err;
  // Two readings of channel 0 at 5 N, each the simulated divider voltage within ADC noise.
  int readings = 0;
  for (std::size_t at = err.find("channel 0, 5 N: "); at != std::string::npos;
       at = err.find("channel 0, 5 N: ", at + 1)) {
    const double v = std::stod(err.substr(at + 16));
    EXPECT_NEAR(v, expected_v, 0.01) << err;
    ++readings;
  }
  EXPECT_EQ(readings, 2) << err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("cube.json")));
}

}  // namespace
}  // namespace cubexr::force
