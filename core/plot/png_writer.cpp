#include "core/plot/png_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

namespace cubexr::plot {

void write_png(const std::string& path, const cv::Mat& image) {
  auto fail = [&](const std::string& reason) {
    throw std::runtime_error(path + ": cannot write PNG: " + reason);
  };
  if (image.empty()) fail("the image is empty");
  // Encode in memory first, then write with stdio: the encoder's failure and the file's failure
  // (with errno's reason) are then told apart, and the extension of `path` does not matter.
  std::vector<uchar> bytes;
  bool encoded = false;
  try {
    encoded = cv::imencode(".png", image, bytes);
  } catch (const cv::Exception& e) {
    fail(e.what());
  }
  if (!encoded) fail("the PNG encoder refused the image");

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) fail(std::strerror(errno));
  const std::size_t written = std::fwrite(bytes.data(), 1, bytes.size(), file);
  const int write_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (written != bytes.size()) fail(std::strerror(write_errno));
  if (!closed) fail(std::strerror(errno));
}

}  // namespace cubexr::plot
