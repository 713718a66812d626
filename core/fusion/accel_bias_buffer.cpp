#include "core/fusion/accel_bias_buffer.hpp"

#include <stdexcept>

namespace cubexr::fusion {

AccelBiasBuffer::AccelBiasBuffer(std::size_t capacity) {
  if (capacity == 0) {
    throw std::invalid_argument("AccelBiasBuffer: capacity must be at least 1 sample, got 0");
  }
  samples_.assign(capacity, Eigen::Vector3d::Zero());
}

bool AccelBiasBuffer::push(const Eigen::Vector3d& acc_m_s2) {
  if (!acc_m_s2.allFinite()) return full();
  samples_[next_] = acc_m_s2;
  next_ = (next_ + 1) % samples_.size();
  if (size_ < samples_.size()) ++size_;
  return full();
}

Eigen::Vector3d AccelBiasBuffer::mean() const {
  if (size_ == 0) return Eigen::Vector3d::Zero();
  // Until the buffer wraps, the samples are samples_[0, size_); once full, all of them.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < size_; ++i) sum += samples_[i];
  return sum / static_cast<double>(size_);
}

void AccelBiasBuffer::clear() {
  size_ = 0;
  next_ = 0;
}

}  // namespace cubexr::fusion
