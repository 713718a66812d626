#include "core/plot/text.hpp"

#include <opencv2/imgproc.hpp>

namespace cubexr::plot {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kThickness = 1;

}  // namespace

void draw_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale,
               const cv::Scalar& colour) {
  cv::putText(image, text, origin, kFont, scale, colour, kThickness, cv::LINE_AA);
}

cv::Size text_size(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, kThickness, &baseline);
}

void draw_text(cv::Mat& image, const std::string& text, cv::Point anchor, HAlign h, VAlign v,
               double scale, const cv::Scalar& colour) {
  const cv::Size size = text_size(text, scale);
  cv::Point origin = anchor;
  if (h == HAlign::kCentre) origin.x -= size.width / 2;
  if (h == HAlign::kRight) origin.x -= size.width;
  if (v == VAlign::kMiddle) origin.y += size.height / 2;
  if (v == VAlign::kTop) origin.y += size.height;
  draw_text(image, text, origin, scale, colour);
}

void draw_text_vertical(cv::Mat& image, const std::string& text, cv::Point centre, double scale,
                        const cv::Scalar& colour) {
  if (text.empty() || image.type() != CV_8UC3) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, kThickness, &baseline);
  // Render horizontally on white, turn, then keep the darker pixel: the image's own content under
  // the text (a grid line) survives, and no mask is needed.
  cv::Mat horizontal(size.height + baseline + 2, size.width + 2, CV_8UC3,
                     cv::Scalar(255, 255, 255));
  cv::putText(horizontal, text, cv::Point(1, size.height + 1), kFont, scale, colour, kThickness,
              cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(horizontal, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect target(centre.x - turned.cols / 2, centre.y - turned.rows / 2, turned.cols,
                        turned.rows);
  const cv::Rect visible = target & cv::Rect(0, 0, image.cols, image.rows);
  if (visible.empty()) return;
  cv::Mat destination = image(visible);
  const cv::Mat source = turned(visible - target.tl());
  cv::min(destination, source, destination);
}

}  // namespace cubexr::plot
