// Sampling an 8-bit image in linear light, for the edge measurements (corner_refinement,
// edge_tracker): a 50 % crossing or a profile match is only unbiased on a linear scale.
#pragma once

#include <opencv2/core.hpp>

namespace cubexr::vision {

// Linearised intensity at a real-valued pixel position (OpenCV convention: pixel centres at
// integers), bilinear between the four linearised neighbours: the image is an area sample of
// linear light passed through the tone curve, so it is undone per pixel before interpolating.
// `lut`: 256 linearised values. The caller keeps (x, y) inside [0, cols - 1) x [0, rows - 1).
inline float sample_linear(const cv::Mat& gray, const float* lut, double x, double y) {
  const int x0 = static_cast<int>(x);
  const int y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0);
  const float fy = static_cast<float>(y - y0);
  const uchar* row0 = gray.ptr<uchar>(y0) + x0;
  const uchar* row1 = gray.ptr<uchar>(y0 + 1) + x0;
  const float top = lut[row0[0]] + fx * (lut[row0[1]] - lut[row0[0]]);
  const float bottom = lut[row1[0]] + fx * (lut[row1[1]] - lut[row1[0]]);
  return top + fy * (bottom - top);
}

}  // namespace cubexr::vision
