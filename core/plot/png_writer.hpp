// Writing an image as PNG, with an error that names the file (cv::imwrite only returns false).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace cubexr::plot {

// Encodes `image` (8-bit grey, BGR or BGRA) as PNG and writes it to `path`, whatever the path's
// extension. Throws std::runtime_error "<path>: cannot write PNG: <reason>" on failure (empty
// image, encoder error, folder missing or not writable, disk full).
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace cubexr::plot
