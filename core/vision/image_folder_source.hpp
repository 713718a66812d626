// Frames from a folder of images (*.png, *.jpg, *.jpeg, *.bmp; case-insensitive), read in name
// order (plain byte-wise string order, so number files with leading zeros).
//
// Timestamps: if the folder holds `times.csv`, its rows give each image's time on the host clock
// in seconds: a header line `name,t_s`, then one `<file name>,<seconds>` per image
// (t_host_ns = round(t_s * 1e9)). Every image of the folder must be listed and the times must
// not decrease in name order; files listed but missing are an error. Without times.csv a frame
// is stamped with the host clock when it is read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/vision/frame_source.hpp"

namespace cubexr::vision {

// The image files (*.png, *.jpg, *.jpeg, *.bmp; case-insensitive) directly in `folder`, as full
// paths in name order. Throws std::runtime_error naming the folder when it cannot be listed.
std::vector<std::filesystem::path> image_files_in(const std::filesystem::path& folder);

// cv::imread that never throws: OpenCV throws (not returns empty) for an image beyond its size
// limits (more than 2^30 pixels, or a side over 2^20) or memory. Empty on failure, with `error`
// naming the file and the reason.
cv::Mat read_image_file(const std::filesystem::path& path, int imread_flags, std::string& error);

class ImageFolderSource final : public FrameSource {
 public:
  // Throws std::runtime_error naming the folder (or times.csv and its line) when the folder
  // holds no image or times.csv is malformed.
  explicit ImageFolderSource(const std::filesystem::path& folder);

  // false after the last image, or when an image cannot be decoded (error() names it).
  bool read(Frame& frame) override;
  std::string describe() const override;
  std::string error() const override { return error_; }

  size_t size() const { return files_.size(); }
  bool has_times() const { return !times_ns_.empty(); }

 private:
  void load_times(const std::filesystem::path& csv);

  std::filesystem::path folder_;
  std::vector<std::string> files_;  // names within folder_, sorted
  std::vector<int64_t> times_ns_;   // per file when times.csv exists
  size_t next_ = 0;
  std::string error_;
};

}  // namespace cubexr::vision
