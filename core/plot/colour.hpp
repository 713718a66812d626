// Colours of the plots: an RGB triple (as people name colours) and a small palette that stays
// distinguishable on white and for the common colour-vision deficiencies (the "tab10" hues).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace cubexr::plot {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kBlue{31, 119, 180};
constexpr Rgb kOrange{255, 127, 14};
constexpr Rgb kGreen{44, 160, 44};
constexpr Rgb kRed{214, 39, 40};
constexpr Rgb kPurple{148, 103, 189};
constexpr Rgb kBrown{140, 86, 75};
constexpr Rgb kPink{227, 119, 194};
constexpr Rgb kGrey{127, 127, 127};
constexpr Rgb kOlive{188, 189, 34};
constexpr Rgb kCyan{23, 190, 207};

// The palette above in order, for "series i gets colour i".
constexpr Rgb kPalette[] = {kBlue,  kOrange, kGreen, kRed,   kPurple,
                            kBrown, kPink,   kGrey,  kOlive, kCyan};

// OpenCV images are BGR.
inline cv::Scalar to_bgr(Rgb colour) {
  return cv::Scalar(colour.b, colour.g, colour.r);
}

}  // namespace cubexr::plot
