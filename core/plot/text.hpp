// Text on plots: OpenCV's Hershey simplex font, anti-aliased, with the alignments plots need
// (tick labels right-aligned or centred on their tick, a y-axis label written bottom to top).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace cubexr::plot {

constexpr double kTextScale = 0.45;  // ~10 px high capitals: readable, and a tick label stays short

enum class HAlign { kLeft, kCentre, kRight };  // where anchor.x is on the text
enum class VAlign {
  kBaseline,
  kMiddle,
  kTop
};  // where anchor.y is (kMiddle: half the capital height)

// Text whose baseline starts at `origin` (cv::putText's convention).
void draw_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale = kTextScale,
               const cv::Scalar& colour = cv::Scalar(0, 0, 0));

// Text placed relative to `anchor`.
void draw_text(cv::Mat& image, const std::string& text, cv::Point anchor, HAlign h, VAlign v,
               double scale = kTextScale, const cv::Scalar& colour = cv::Scalar(0, 0, 0));

// Width and capital height of `text` in pixels (without the descenders).
cv::Size text_size(const std::string& text, double scale = kTextScale);

// Text turned 90 degrees counter-clockwise (read bottom to top), centred on `centre`. Drawn as the
// darker of text and image, so it suits light backgrounds (which plots have).
void draw_text_vertical(cv::Mat& image, const std::string& text, cv::Point centre,
                        double scale = kTextScale, const cv::Scalar& colour = cv::Scalar(0, 0, 0));

}  // namespace cubexr::plot
