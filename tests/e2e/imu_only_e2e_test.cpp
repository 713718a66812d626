// A cube without a camera, end to end (issue 19, bug 2): the configuration names only the cube,
// and an application (cubexr-probe through the loader and the installed layer) gets the cube's
// orientation, valid and tracked while its IMU streams, at a fixed position: the configured
// registration.position_without_camera, or its default. The truth is the simulation's.
//
// What the layer promises without a camera (docs/configuration.md, "Without a camera"): the
// tracker's world W is gravity-aligned with the heading the cube had at the start (its first
// attitude has no turn about the vertical); W's up is S's +y, W's +y is S's forward (-z). So
// the expected orientation is q_S_B(t) = R_S_W · heading(q_Wsim_B(start))⁻¹ · q_Wsim_B(t), the
// simulation's world being gravity-aligned too; the cube lies still at the start.
#include <gtest/gtest.h>
#include <json/value.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/tracker/pose_snapshot.hpp"
#include "tests/e2e/e2e_fixture.hpp"

namespace cubexr::e2e {
namespace {

// W's z is S's y and W's y is S's -z: -90° about x.
const Eigen::Quaterniond kQ_S_W(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));

struct ImuOnlyStats {
  size_t rows = 0;
  double worst_tilt_deg = 0, rms_tilt_deg = 0;
  double worst_deg = 0, rms_deg = 0;
  double worst_position_mm = 0;
};

bool cube_orientation_row(const ProbeRow& row) {
  return row.profile.value_or("") == kCubeProfile && row.has_q;
}

// Every cube row against the truth at its time; the flags are checked on the way.
ImuOnlyStats compare_with_truth(const ProbeResult& r, const tools::SimRig& sim,
                                const Eigen::Vector3d& p_S_expected) {
  ImuOnlyStats s;
  const auto first = std::find_if(r.rows.begin(), r.rows.end(), cube_orientation_row);
  if (first == r.rows.end()) return s;
  // The tracker's start is before the first row; the cube lay still then.
  EXPECT_EQ(sim.rate_rad_s(to_ns(first->t_host_s)), 0.0) << "the first row is not at rest";
  const Eigen::Quaterniond q_Wsim_B_start(sim.T_W_B(to_ns(first->t_host_s)).rotation());
  const Eigen::Quaterniond q_W_Wsim = tracker::heading_about_z(q_Wsim_B_start).conjugate();
  double sum_tilt2 = 0, sum2 = 0;
  for (auto row = first; row != r.rows.end(); ++row) {
    if (!cube_orientation_row(*row)) continue;
    EXPECT_TRUE(row->orientation_valid && row->orientation_tracked) << row->t_host_s;
    EXPECT_TRUE(row->position_valid) << row->t_host_s;
    EXPECT_FALSE(row->position_tracked) << row->t_host_s;
    const Eigen::Quaterniond q_S_B =
        Eigen::Quaterniond(row->q_wxyz[0], row->q_wxyz[1], row->q_wxyz[2], row->q_wxyz[3])
            .normalized();
    const Eigen::Quaterniond q_Wsim_B(sim.T_W_B(to_ns(row->t_host_s)).rotation());
    // Up in B: S's +y as reported, the simulation's +z as true.
    const Eigen::Vector3d up_reported = q_S_B.conjugate() * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d up_true = q_Wsim_B.conjugate() * Eigen::Vector3d::UnitZ();
    const double tilt = std::acos(std::clamp(up_reported.dot(up_true), -1.0, 1.0)) * kRadToDeg;
    const Eigen::Quaterniond q_S_B_expected = kQ_S_W * q_W_Wsim * q_Wsim_B;
    const double angle = Eigen::AngleAxisd(q_S_B_expected.conjugate() * q_S_B).angle() * kRadToDeg;
    const Eigen::Vector3d p(row->p[0], row->p[1], row->p[2]);
    s.worst_position_mm = std::max(s.worst_position_mm, (p - p_S_expected).norm() * 1e3);
    s.worst_tilt_deg = std::max(s.worst_tilt_deg, tilt);
    s.worst_deg = std::max(s.worst_deg, angle);
    sum_tilt2 += tilt * tilt;
    sum2 += angle * angle;
    ++s.rows;
  }
  s.rms_tilt_deg = std::sqrt(sum_tilt2 / static_cast<double>(s.rows));
  s.rms_deg = std::sqrt(sum2 / static_cast<double>(s.rows));
  return s;
}

class ImuOnlyE2eTest : public DriverE2eTest {
 protected:
  // The simulated cube alone (no camera server), moving slowly after 2.5 s at rest.
  tools::SimRigParams cube_only() const { return sim_params(false); }

  ImuOnlyStats run_and_compare(const tools::SimRig& sim, const Eigen::Vector3d& p_S_expected) {
    const ProbeResult r = run_probe({"--rate", "30", "--duration", "8"});
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    const ImuOnlyStats s = compare_with_truth(r, sim, p_S_expected);
    std::printf(
        "[e2e] without a camera: %zu cube rows; tilt RMS %.2f deg (max %.2f), orientation vs "
        "the start-relative truth RMS %.2f deg (max %.2f); position off by at most %.3f mm\n",
        s.rows, s.rms_tilt_deg, s.worst_tilt_deg, s.rms_deg, s.worst_deg, s.worst_position_mm);
    EXPECT_GE(s.rows, 100u) << describe(r);
    return s;
  }
};

// The configuration: {"device": {"id": ...}} and nothing else.
TEST_F(ImuOnlyE2eTest, OnlyTheDeviceGivesTheOrientationAtTheDefaultPlace) {
  tools::SimRig sim(cube_only());
  Json::Value config(Json::objectValue);
  config["device"]["id"] = sim.endpoint();
  write_config_json(config);
  const ImuOnlyStats s = run_and_compare(sim, Eigen::Vector3d(0.0, 1.0, -0.5));
  // The grip pose is the body B itself: the configured place exactly (float rounding).
  EXPECT_LT(s.worst_position_mm, 0.01);
  // No camera to keep up with: the same bounds under the sanitizers. The simulated MPU-9250 is
  // uncalibrated, with the data sheet's errors (accelerometer offset up to 0.06 g per axis,
  // 3 % scale, 2 % cross-axis), and nothing without a camera can tell an offset from a tilt:
  // the tilt is off by a few degrees, nearly constant (measured 3.1° RMS, 4.1° at most). The
  // heading relative to the start drifts with the gyro's offset until the first rest has
  // measured it (measured 5.5° at most, tilt included). A wrong axis mapping would be 90° off.
  EXPECT_LT(s.worst_tilt_deg, 7.0);
  EXPECT_LT(s.rms_tilt_deg, 5.0);
  EXPECT_LT(s.worst_deg, 9.0);
}

TEST_F(ImuOnlyE2eTest, TheConfiguredPlaceIsWhereTheCubeIs) {
  tools::SimRig sim(cube_only());
  Json::Value config(Json::objectValue);
  config["device"]["id"] = sim.endpoint();
  const Eigen::Vector3d p_S(-0.2, 1.25, -0.35);  // a left hand, raised
  for (int i = 0; i < 3; ++i) config["registration"]["position_without_camera"].append(p_S[i]);
  config["log"]["file"] = layer_log().string();
  write_config_json(config);
  const ImuOnlyStats s = run_and_compare(sim, p_S);
  EXPECT_LT(s.worst_position_mm, 0.01);
  EXPECT_LT(s.worst_tilt_deg, 7.0);
}

}  // namespace
}  // namespace cubexr::e2e
