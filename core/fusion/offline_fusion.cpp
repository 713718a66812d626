#include "core/fusion/offline_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cubexr::fusion {
namespace {

bool finite_time(double t_s) {
  return std::isfinite(t_s) && std::abs(t_s) < 9e9;
}

ImuSample to_imu_sample(const imu::ImuCsvRow& row) {
  ImuSample sample;
  sample.t_ns = seconds_to_ns(row.t_s);
  sample.gyr_rad_s = row.gyr_rad_s;
  sample.acc_m_s2 = row.acc_m_s2;
  sample.mag_uT = row.mag_uT;
  sample.has_mag = row.mag_uT.allFinite();
  return sample;
}

PoseCsvRow nan_row(double t_s) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  PoseCsvRow row;
  row.t_s = t_s;
  row.p_W_M = Eigen::Vector3d::Constant(kNaN);
  row.q_W_M = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
  return row;
}

}  // namespace

OfflineFusionResult run_offline_fusion(PoseFusion& fusion, const std::vector<imu::ImuCsvRow>& imu,
                                       const std::vector<CameraCsvRow>& camera) {
  // Deliverable frames in arrival order; stable so that equal arrivals keep file order.
  std::vector<size_t> order;
  order.reserve(camera.size());
  std::vector<int64_t> arrival_ns(camera.size(), INT64_MIN);
  for (size_t i = 0; i < camera.size(); ++i) {
    if (!finite_time(camera[i].t_s) || !finite_time(camera[i].arrival_s)) continue;
    arrival_ns[i] = seconds_to_ns(camera[i].arrival_s);
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return arrival_ns[a] < arrival_ns[b]; });

  OfflineFusionResult result;
  result.poses.reserve(imu.size());
  result.valid.reserve(imu.size());
  result.position_valid.reserve(imu.size());
  size_t next = 0;  // into `order`
  size_t delivered = 0;
  for (const imu::ImuCsvRow& row : imu) {
    if (!finite_time(row.t_s)) {
      result.poses.push_back(nan_row(row.t_s));
      result.valid.push_back(false);
      result.position_valid.push_back(false);
      continue;
    }
    const ImuSample sample = to_imu_sample(row);
    while (next < order.size() && arrival_ns[order[next]] < sample.t_ns) {
      fusion.add_camera(to_camera_pose(camera[order[next]]));
      ++next;
      ++delivered;
    }
    fusion.add_imu(sample);
    while (next < order.size() && arrival_ns[order[next]] == sample.t_ns) {
      fusion.add_camera(to_camera_pose(camera[order[next]]));
      ++next;
      ++delivered;
    }
    const FusedPose pose = fusion.pose();
    if (pose.valid) {
      PoseCsvRow out;
      out.t_s = row.t_s;
      out.p_W_M = pose.p_W_M;
      out.q_W_M = pose.q_W_M;
      result.poses.push_back(out);
    } else {
      result.poses.push_back(nan_row(row.t_s));
    }
    result.valid.push_back(pose.valid);
    result.position_valid.push_back(pose.valid && pose.position_valid);
  }
  result.stats = fusion.stats();
  result.camera_not_delivered = camera.size() - delivered;
  return result;
}

}  // namespace cubexr::fusion
