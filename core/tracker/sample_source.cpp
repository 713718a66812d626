#include "core/tracker/sample_source.hpp"

#include <utility>

namespace cubexr::tracker {

DeviceSampleSource::DeviceSampleSource(protocol::DeviceClientParams params,
                                       protocol::StreamMode mode)
    : client_(std::move(params)), mode_(mode) {}

bool DeviceSampleSource::device_info(protocol::DeviceInfo& info) const {
  const protocol::DeviceClientStats stats = client_.stats();
  if (!stats.device.known) return false;
  info = stats.device;
  return true;
}

InjectedSampleSource::InjectedSampleSource(size_t imu_capacity, size_t force_capacity)
    : imu_(imu_capacity), force_(force_capacity) {}

void InjectedSampleSource::set_device_info(const protocol::DeviceInfo& info) {
  info_ = info;
  has_info_ = true;
}

bool InjectedSampleSource::device_info(protocol::DeviceInfo& info) const {
  if (!has_info_) return false;
  info = info_;
  return true;
}

}  // namespace cubexr::tracker
