// Faults a user meets (issue 19), end to end: cubexr-probe through the real loader and the
// installed layer, the simulated cube and its network camera hosted in this process so that a
// test kills and returns them while the application runs.
//
//   * the camera server killed and restarted twice, then the cube's whole simulator (cube and
//     camera) killed and restarted, all in one application run: position tracked again within
//     the camera's longest retry interval plus a margin of each return (bug 1);
//   * another cube started at the configured cube's address: not bound, and said; the
//     configured cube bound again when it returns (bug 3);
//   * a configured cube that is absent, with a camera that is not there: the layer says what it
//     waits for, every few seconds; a cube without an IMU is said not to be used (messages).
#include <gtest/gtest.h>
#include <json/value.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/host_clock.hpp"
#include "core/tracker/camera_input.hpp"
#include "tests/e2e/e2e_fixture.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::e2e {
namespace {

using namespace std::chrono_literals;

// Under the sanitizers the probe measures a few frames a second, too few for the world
// alignment at rest (driver_e2e_test.cpp): the camera's return cannot be judged there.
using cubexr::test::kSanitized;

// A row's t_host_s is the display time xrWaitFrame predicted, one 90 Hz frame after the read.
constexpr double kFramePeriodS = 1.0 / 90.0;
double read_s(const ProbeRow& row) {
  return row.t_host_s - kFramePeriodS;
}
double now_s() {
  return static_cast<double>(protocol::host_now_ns()) * 1e-9;
}

bool cube_tracked(const ProbeRow& row) {
  return row.profile.value_or("") == kCubeProfile && row.position_tracked;
}

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

struct Outage {
  const char* what;
  double stop_s = 0, back_s = 0;
};

TEST_F(DriverE2eTest, PositionReturnsAfterEachCameraRestartAndTheCubesRestart) {
  if (kSanitized) GTEST_SKIP() << "the world alignment needs real-time camera frames";
  tools::SimRigParams params = sim_params(true);
  params.device_id = 0x0000ADF00002ull;
  params.start_hold_s = 3.0;
  auto sim = std::make_unique<tools::SimRig>(params);
  // Restarts come back where they were, as `cubexr sim --port P --camera-port Q` would.
  params.port = sim->port();
  params.camera_params.port = sim->camera_port();
  write_config(*sim, default_T_S_C());
  Json::Value config = read_config();
  config["device"]["id"] = sim->device_id_string();  // the configuration: the cube's id
  write_config_json(config);
  const std::string camera_url = sim->camera_url();

  auto probe = start_probe({"--rate", "30", "--duration", "21"});
  std::vector<Outage> outages;
  std::this_thread::sleep_for(5s);
  for (int i = 0; i < 2; ++i) {
    Outage o{i == 0 ? "camera restart 1" : "camera restart 2"};
    o.stop_s = static_cast<double>(sim->stop_camera()) * 1e-9;
    std::this_thread::sleep_for(2s);
    o.back_s = static_cast<double>(sim->start_camera(params.camera_params)) * 1e-9;
    outages.push_back(o);
    std::this_thread::sleep_for(3s);
  }
  {
    // The simulator killed (cube and camera) and started again 3 s later: a new boot.
    Outage o{"cube simulator restart"};
    o.stop_s = static_cast<double>(sim->stop_device()) * 1e-9;
    sim.reset();
    std::this_thread::sleep_for(3s);
    o.back_s = now_s();  // before: the new cube and camera may answer while it is being built
    sim = std::make_unique<tools::SimRig>(params);
    outages.push_back(o);
  }
  const ProbeResult r = probe->wait(40s);
  ASSERT_EQ(r.exit_code, 0) << describe(r);

  // Tracked before the first fault: the faults are what the test is about.
  const size_t tracked_before =
      static_cast<size_t>(std::count_if(r.rows.begin(), r.rows.end(), [&](const ProbeRow& row) {
        return cube_tracked(row) && read_s(row) < outages[0].stop_s;
      }));
  ASSERT_GE(tracked_before, 10u) << describe(r);

  // The camera's longest wait between two attempts, then its open and the first detection (the
  // margin, scaled): the "within 2 s of frames returning" at the layer's defaults.
  const double retry_max_s = tracker::DetectorCameraInput::Params{}.retry_max_s;
  const double bound_s = retry_max_s + test::scaled(0.5);
  for (const Outage& o : outages) {
    SCOPED_TRACE(o.what);
    std::optional<double> tracked_again;
    size_t tracked_while_away = 0;
    for (const ProbeRow& row : r.rows) {
      const double t = read_s(row);
      // Away: from the tracking timeout (0.2 s) after the stop (the margin, scaled) until back.
      if (t > o.stop_s + 0.2 + test::scaled(0.3) && t < o.back_s && cube_tracked(row)) {
        ++tracked_while_away;
      }
      if (t >= o.back_s && !tracked_again && cube_tracked(row)) tracked_again = t;
    }
    EXPECT_EQ(tracked_while_away, 0u) << "the fault did not take the camera away";
    ASSERT_TRUE(tracked_again.has_value()) << "position never tracked again\n" << describe(r);
    const double delay_s = *tracked_again - o.back_s;
    std::printf("[e2e] %s: down %.1f s; position tracked again %.0f ms after the return\n", o.what,
                o.back_s - o.stop_s, delay_s * 1e3);
    EXPECT_LE(delay_s, bound_s);
  }
  // The log says it: the camera's end, its retries, its return.
  const std::string log = read_text(layer_log());
  EXPECT_GE(count_of(log, "camera " + camera_url + ": ended ("), 2u) << log;
  EXPECT_NE(log.find("; retrying in 0.25 s"), std::string::npos) << log;
  EXPECT_GE(count_of(log, "camera " + camera_url + ": back after"), 3u) << log;
}

TEST_F(DriverE2eTest, AnotherCubeAtTheConfiguredCubesAddressIsNotBound) {
  tools::SimRigParams params = sim_params(false);
  params.device_id = 0x0000ADF00002ull;
  params.start_hold_s = 0.5;
  auto sim = std::make_unique<tools::SimRig>(params);
  params.port = sim->port();
  write_config(*sim, default_T_S_C());
  Json::Value config = read_config();
  config["device"]["id"] = sim->device_id_string();
  write_config_json(config);
  const std::string address = sim->endpoint();

  // 10 s: 3 s bound, 3 s with the other cube, then the configured cube again for as long again
  // as a sanitizer's slower re-bind takes (the margin below), scaled.
  const std::string duration_s = std::to_string(8.0 + test::scaled(2.0));
  auto probe = start_probe({"--rate", "20", "--duration", duration_s});
  std::this_thread::sleep_for(3s);
  // Its simulator killed; another cube's started at its address.
  sim->stop_device();
  sim.reset();
  tools::SimRigParams other = params;
  other.device_id = 0x0000ADF00003ull;
  sim = std::make_unique<tools::SimRig>(other);
  const double t_other = now_s();
  std::this_thread::sleep_for(3s);
  const wire::SessionState other_state = sim->device_state();
  // The configured cube again.
  sim.reset();
  const double t_back = now_s();  // before: the cube may be bound while the rig is being built
  sim = std::make_unique<tools::SimRig>(params);
  const ProbeResult r =
      probe->wait(40s + std::chrono::seconds(static_cast<int>(test::scaled(10.0))));
  ASSERT_EQ(r.exit_code, 0) << describe(r);

  EXPECT_EQ(other_state, wire::SessionState::kUnbound) << "the layer bound the other cube";
  size_t active_with_other = 0, active_again = 0;
  for (const ProbeRow& row : r.rows) {
    const double t = read_s(row);
    if (t > t_other + test::scaled(0.3) && t < t_back && !row.none_active) ++active_with_other;
    if (t > t_back + 1.0 + test::scaled(0.5) && row.all_active) ++active_again;
  }
  EXPECT_EQ(active_with_other, 0u) << describe(r);
  EXPECT_GE(active_again, 20u) << "the configured cube was not bound again\n" << describe(r);
  const std::string log = read_text(layer_log());
  EXPECT_NE(log.find("device 0000adf00003 answers at " + address +
                     ", where device 0000adf00002 was: not binding it"),
            std::string::npos)
      << log;
}

TEST_F(DriverE2eTest, AnAbsentCubeIsReportedAndOneWithoutAnImuIsNotUsed) {
  // The configured cube is off, the configured camera is not there.
  tools::SimRigParams params = sim_params(false);
  params.device_id = 0x0000ADF0000Eull;
  params.imu_missing = true;
  {
    tools::SimRig placeholder(params);  // only for write_config's endpoints
    write_config(placeholder, default_T_S_C());
  }
  Json::Value config = read_config();
  config["device"]["id"] = "0000adf0000e";
  const std::string camera_url = "http://127.0.0.1:9/stream.mjpg";  // discard: nobody serves
  config["camera"]["source"] = camera_url;
  config["camera"]["intrinsics"] = source_file("manifest/camera-640x360.yaml");
  write_config_json(config);

  constexpr double kAbsentS = 7.0;
  auto probe = start_probe({"--rate", "10", "--duration", "10"});
  std::this_thread::sleep_for(std::chrono::duration<double>(kAbsentS));
  // The cube comes, without its IMU.
  tools::SimRig sim(params);
  const ProbeResult r = probe->wait(40s);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const ProbeRow& row : r.rows) EXPECT_NE(row.profile.value_or(""), kCubeProfile);

  const std::string log = read_text(layer_log());
  // Every 5 s at most (TrackerHost::kAbsenceReportPeriodS), the first after 5 s of absence.
  const size_t reports = count_of(log, "waiting for cube 0000adf0000e");
  EXPECT_GE(reports, 1u) << log;
  EXPECT_LE(reports, 2u) << log;
  EXPECT_NE(log.find("camera " + camera_url + " retrying"), std::string::npos) << log;
  EXPECT_NE(log.find("device 0000adf0000e at " + sim.endpoint() +
                     " reports no IMU (fault: IMU missing): the layer will not use it"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace cubexr::e2e
