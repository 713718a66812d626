// The accelerometer-bias buffer of the seed's fusion (seed §2.3, Fig. 2.14): gravity-free
// accelerations in I, collected while the camera sees no motion, whose mean is the bias once the
// buffer is full.
//
// A fixed-capacity circular buffer: the storage is allocated once, in the constructor, so push()
// never allocates (it runs on the fusion's hot path). Pushing onto a full buffer overwrites the
// oldest sample (a sliding window); the seed's fusion instead takes the mean when the buffer
// fills and then clear()s it, so that every bias update uses fresh samples ("starts over").
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace cubexr::fusion {

class AccelBiasBuffer {
 public:
  // Throws std::invalid_argument for a capacity of 0.
  explicit AccelBiasBuffer(std::size_t capacity);

  // Adds one acceleration (m/s², in I). A non-finite sample is ignored (nothing changes).
  // Returns whether the buffer is full after the call.
  bool push(const Eigen::Vector3d& acc_m_s2);

  // The mean of the samples held (m/s²); zero when empty.
  Eigen::Vector3d mean() const;

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return samples_.size(); }
  bool full() const { return size_ == samples_.size(); }
  bool empty() const { return size_ == 0; }
  // Forgets the samples (the capacity stays).
  void clear();

 private:
  std::vector<Eigen::Vector3d> samples_;  // sized once; never resized
  std::size_t size_ = 0;
  std::size_t next_ = 0;  // where the next sample goes (the oldest one when full)
};

}  // namespace cubexr::fusion
