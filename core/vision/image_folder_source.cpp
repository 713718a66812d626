#include "core/vision/image_folder_source.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <system_error>

#include "core/protocol/host_clock.hpp"

namespace cubexr::vision {
namespace {

bool is_image_name(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

// Grey or BGR, 8 bits per channel: what the detectors take.
cv::Mat to_8bit_grey_or_bgr(const cv::Mat& image) {
  cv::Mat converted = image;
  if (converted.channels() == 4) cv::cvtColor(converted, converted, cv::COLOR_BGRA2BGR);
  if (converted.depth() != CV_8U) {
    converted.convertTo(converted, CV_8U, converted.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  }
  return converted;
}

}  // namespace

std::vector<std::filesystem::path> image_files_in(const std::filesystem::path& folder) {
  std::error_code ec;
  std::filesystem::directory_iterator it(folder, ec);
  if (ec) {
    throw std::runtime_error("image folder '" + folder.string() + "': cannot list (" +
                             ec.message() + ")");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : it) {
    if (entry.is_regular_file(ec) && is_image_name(entry.path())) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return a.filename().string() < b.filename().string();
  });
  return files;
}

cv::Mat read_image_file(const std::filesystem::path& path, int imread_flags, std::string& error) {
  cv::Mat image;
  try {
    image = cv::imread(path.string(), imread_flags);
  } catch (const cv::Exception& e) {
    // The size limits fail as bare assertions ("pixels <= CV_IO_MAX_IMAGE_PIXELS"): say which.
    const bool too_large = e.err.find("CV_IO_MAX_IMAGE") != std::string::npos;
    error = path.string() + ": cannot decode the image (" +
            (too_large ? "too large: OpenCV decodes at most 2^30 pixels, 2^20 a side, by default; "
                       : "OpenCV refused it: ") +
            e.err + ")";
    return {};
  } catch (const std::exception& e) {
    error = path.string() + ": cannot decode the image (" + e.what() + ")";
    return {};
  }
  if (image.empty()) error = path.string() + ": cannot read the image (missing, or not an image)";
  return image;
}

ImageFolderSource::ImageFolderSource(const std::filesystem::path& folder) : folder_(folder) {
  for (const std::filesystem::path& file : image_files_in(folder_)) {
    files_.push_back(file.filename().string());
  }
  if (files_.empty()) {
    throw std::runtime_error("image folder '" + folder_.string() +
                             "': no images (*.png, *.jpg, *.jpeg, *.bmp)");
  }
  std::error_code ec;
  const std::filesystem::path csv = folder_ / "times.csv";
  if (std::filesystem::exists(csv, ec)) load_times(csv);
}

void ImageFolderSource::load_times(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  const std::string where = csv.string();
  if (!in) throw std::runtime_error(where + ": cannot read");
  std::string line;
  if (!std::getline(in, line) || trim(line) != "name,t_s") {
    throw std::runtime_error(where + ": line 1: expected the header 'name,t_s'");
  }
  std::map<std::string, int64_t> t_by_name;
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    line = trim(line);
    if (line.empty()) continue;
    const auto bad = [&](const std::string& what) {
      throw std::runtime_error(where + ": line " + std::to_string(line_no) + ": " + what);
    };
    const auto comma = line.rfind(',');
    if (comma == std::string::npos || comma == 0) bad("expected '<file name>,<seconds>'");
    const std::string name = trim(line.substr(0, comma));
    const std::string value = trim(line.substr(comma + 1));
    double t_s = 0;
    size_t used = 0;
    try {
      t_s = std::stod(value, &used);
    } catch (const std::exception&) {
      bad("t_s '" + value + "' is not a number");
    }
    if (used != value.size() || !std::isfinite(t_s)) bad("t_s '" + value + "' is not a finite number");
    if (!t_by_name.emplace(name, static_cast<int64_t>(std::llround(t_s * 1e9))).second) {
      bad("'" + name + "' is listed twice");
    }
  }
  for (const auto& [name, t_ns] : t_by_name) {
    if (!std::binary_search(files_.begin(), files_.end(), name)) {
      throw std::runtime_error(where + ": lists '" + name + "', which is not an image of the folder");
    }
  }
  times_ns_.reserve(files_.size());
  for (const std::string& name : files_) {
    const auto found = t_by_name.find(name);
    if (found == t_by_name.end()) throw std::runtime_error(where + ": no time for '" + name + "'");
    if (!times_ns_.empty() && found->second < times_ns_.back()) {
      throw std::runtime_error(where + ": time of '" + name + "' is earlier than the image before it");
    }
    times_ns_.push_back(found->second);
  }
}

bool ImageFolderSource::read(Frame& frame) {
  if (next_ >= files_.size() || !error_.empty()) return false;
  const std::string& name = files_[next_];
  const std::filesystem::path path = folder_ / name;
  const cv::Mat image = read_image_file(path, cv::IMREAD_UNCHANGED, error_);
  if (image.empty()) return false;
  try {
    frame.image = to_8bit_grey_or_bgr(image);
  } catch (const std::exception& e) {
    error_ =
        path.string() + ": cannot convert the image to 8-bit grey or colour (" + e.what() + ")";
    return false;
  }
  frame.t_host_ns = has_times() ? times_ns_[next_] : protocol::host_now_ns();
  frame.index = next_;
  frame.name = name;
  ++next_;
  return true;
}

std::string ImageFolderSource::describe() const {
  return "folder:" + folder_.string() + " (" + std::to_string(files_.size()) + " images" +
         (has_times() ? ", times.csv)" : ")");
}

}  // namespace cubexr::vision
