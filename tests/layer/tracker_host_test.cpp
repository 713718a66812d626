// The layer's tracker host (issue 19): a configured camera that is not there never keeps the
// tracker from starting (it is retried on the tracker's camera thread), and while the cube is
// absent the log says what the layer waits for, once per report period (not every frame); the
// report's words; a cube without an IMU is recognised from its Hello.
#include "driver/tracker_host.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "core/protocol/endpoint.hpp"
#include "core/protocol/udp_socket.hpp"
#include "driver/layer_log.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::driver {
namespace {

using namespace std::chrono_literals;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A configuration whose cube (an id) is looked for only at a port where nobody answers, with a
// network camera nobody serves (port 9, discard: the connection is refused).
LayerConfig absent_cube_config(const fw::Endpoint& nobody) {
  LayerConfig config;
  config.device.device = "0000adf0000f";
  config.device.targets.interface_broadcasts = false;
  config.device.targets.limited_broadcast = false;
  config.device.targets.loopback_ports = false;
  config.device.targets.extra = {nobody};
  config.device.bind = fw::Endpoint{protocol::kLoopbackIp, 0};
  config.camera_source = "http://127.0.0.1:9/stream.mjpg";
  config.intrinsics = vision::CameraIntrinsics::ideal(640, 360, 450);
  return config;
}

TEST(TrackerHost, StartsWithAnAbsentCameraAndReportsWhatItWaitsForEveryPeriod) {
  cubexr::testing::TempDir dir("cubexr_tracker_host");
  const std::string log_path = dir.file("layer.log");
  ASSERT_TRUE(configure_log({"info", log_path}));
  protocol::UdpSocket nobody(
      protocol::UdpSocketParams{fw::Endpoint{protocol::kLoopbackIp, 0}, false, true, 0});
  const LayerConfig config = absent_cube_config(nobody.local_endpoint());
  constexpr double kPeriodS = 0.3;
  std::optional<tracker::CameraInputStatus> camera;
  {
    TrackerHost host([&config] { return make_tracker(config); }, kPeriodS);
    ASSERT_TRUE(test::eventually([&] { return host.settled(); }, 2000ms));
    // Before: make_tracker opened the camera and threw; the cube stayed absent for good.
    ASSERT_NE(host.tracker(), nullptr) << read_file(log_path);
    // The first report after one period of absence, then one per period.
    std::this_thread::sleep_for(std::chrono::duration<double>(4.5 * kPeriodS));
    camera = host.tracker()->camera_status();
  }
  ASSERT_TRUE(configure_log({}));
  ASSERT_TRUE(camera.has_value());
  EXPECT_GE(camera->failures, 1u);
  const std::string log = read_file(log_path);
  const size_t reports = count_of(log, "waiting for cube 0000adf0000f");
  // At most one per period (the watch looks twice a second: a report may come up to 0.5 s late).
  EXPECT_GE(reports, 1u) << log;
  EXPECT_LE(reports, 4u) << log;
  EXPECT_NE(
      log.find("not found yet (discovery: " + protocol::to_string(nobody.local_endpoint()) + ")"),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("camera http://127.0.0.1:9/stream.mjpg"), std::string::npos) << log;
  EXPECT_NE(log.find("tracker started"), std::string::npos) << log;
}

TEST(TrackerHost, TheAbsenceReportNamesTheDeviceItsAddressAndTheCamera) {
  protocol::DiscoveryTargets targets;
  targets.interface_broadcasts = false;
  protocol::DeviceClientStats link;
  link.state = protocol::LinkState::kLost;
  link.device.known = true;
  link.device.id = "0000adf00002";
  link.device.endpoint = fw::Endpoint{protocol::kLoopbackIp, 51737};
  link.problem = "device 0000adf00003 answers at 127.0.0.1:51737, where device 0000adf00002 was";
  tracker::CameraInputStatus camera;
  camera.state = tracker::CameraInputState::kRetrying;
  camera.problem = "network source 'http://x': cannot open";
  EXPECT_EQ(absence_report("0000adf00002", targets, link, "http://x", camera, 12.4),
            "waiting for cube 0000adf00002 (12 s): link lost, device 0000adf00002 last at "
            "127.0.0.1:51737: device 0000adf00003 answers at 127.0.0.1:51737, where device "
            "0000adf00002 was; camera http://x retrying (network source 'http://x': cannot open)");
  protocol::DeviceClientStats searching;
  searching.state = protocol::LinkState::kDiscovering;
  EXPECT_EQ(absence_report("", targets, searching, "", std::nullopt, 5),
            "waiting for the first free cube (5 s): link discovering, not found yet (discovery: "
            "255.255.255.255:51730, 127.0.0.1:51730-51745); no camera (orientation only)");
  EXPECT_EQ(absence_report("10.0.0.7:51730", targets, searching, "", std::nullopt, 5)
                .rfind("waiting for the cube at 10.0.0.7:51730 (5 s)", 0),
            0u);
}

TEST(TrackerHost, ACubeWithoutAnImuIsRecognisedFromItsHello) {
  wire::Hello hello;
  hello.capabilities = wire::kCapAccel | wire::kCapGyro | wire::kCapMag | wire::kCapForce;
  EXPECT_FALSE(unusable_device_reason(hello).has_value());
  hello.faults = wire::kFaultImuMissing;
  EXPECT_EQ(unusable_device_reason(hello).value_or(""), "reports no IMU (fault: IMU missing)");
  hello.faults = 0;
  hello.capabilities = wire::kCapForce;
  EXPECT_EQ(unusable_device_reason(hello).value_or(""),
            "reports no accelerometer and gyroscope (capabilities 0x8)");
}

}  // namespace
}  // namespace cubexr::driver
