#include "core/vision/apriltag_detector.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/vision/library_quad_check.hpp"
#include "core/vision/roi_search.hpp"

namespace cubexr::vision {
namespace {

constexpr int kCells = 8;  // 36h11's black border square: 1 + 6 data + 1 cells

}  // namespace

struct AprilTagMarkerDetector::Impl {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  ~Impl() {
    if (detector != nullptr) apriltag_detector_destroy(detector);
    if (family != nullptr) tag36h11_destroy(family);
  }
};

AprilTagMarkerDetector::AprilTagMarkerDetector(std::string_view family,
                                               const DetectorParams& params,
                                               const CameraIntrinsics* intrinsics,
                                               const AprilTagParams& tag_params)
    : params_(params), intrinsics_(intrinsics), impl_(std::make_unique<Impl>()) {
  if (family != "36h11") {
    throw std::invalid_argument("AprilTagMarkerDetector: unsupported family '" +
                                std::string(family) + "': expected 36h11");
  }
  if (!(params.min_marker_px >= 4.0) || !(params.gamma > 0) || !std::isfinite(params.gamma)) {
    throw std::invalid_argument(
        "AprilTagMarkerDetector: expected DetectorParams.min_marker_px >= 4 and gamma > 0");
  }
  if (!(tag_params.quad_decimate >= 1.0f) || tag_params.bits_corrected < 0 ||
      tag_params.bits_corrected > 3 || tag_params.threads < 1 || tag_params.quad_sigma < 0) {
    throw std::invalid_argument(
        "AprilTagMarkerDetector: expected quad_decimate >= 1, bits_corrected in 0..3, "
        "threads >= 1 and quad_sigma >= 0");
  }
  linear_lut_ = make_linearisation_lut(params.gamma);
  impl_->family = tag36h11_create();
  impl_->detector = apriltag_detector_create();
  if (impl_->family == nullptr || impl_->detector == nullptr) {
    throw std::runtime_error("AprilTagMarkerDetector: libapriltag could not be initialised");
  }
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, tag_params.bits_corrected);
  impl_->detector->quad_decimate = tag_params.quad_decimate;
  impl_->detector->quad_sigma = tag_params.quad_sigma;
  impl_->detector->nthreads = tag_params.threads;
  impl_->detector->refine_edges = true;
  impl_->detector->qtp.min_white_black_diff = tag_params.min_white_black_diff;
}

AprilTagMarkerDetector::~AprilTagMarkerDetector() = default;

void AprilTagMarkerDetector::detect_in(const cv::Mat& gray, const cv::Rect& region,
                                       std::vector<MarkerObservation>& out) {
  // libapriltag crashes on images only a few (decimated) pixels high; no tag fits there anyway.
  const double min_side =
      std::max({16.0, params_.min_marker_px, 4.0 * impl_->detector->quad_decimate});
  if (region.width < min_side || region.height < min_side) return;
  // libapriltag reads the pixels in place (it does not write them).
  const cv::Mat view = gray(region);
  image_u8_t image{view.cols, view.rows, static_cast<int32_t>(view.step[0]),
                   const_cast<uint8_t*>(view.ptr<uint8_t>())};
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &image);
  if (detections == nullptr) return;
  const cv::Point2d offset(region.x, region.y);
  for (int k = 0; k < zarray_size(detections); ++k) {
    apriltag_detection_t* det = nullptr;
    zarray_get(detections, k, &det);
    MarkerObservation obs;
    obs.id = det->id;
    // libapriltag's corners go bottom-left, bottom-right, top-right, top-left of the tag as it
    // draws it (apriltag_to_image, = marker_image()), and its pixel centres sit at +0.5.
    for (size_t i = 0; i < 4; ++i) {
      obs.corners_px[i] = cv::Point2d(det->p[3 - i][0] - 0.5, det->p[3 - i][1] - 0.5) + offset;
    }
    const double side = min_side_px(obs.corners_px);
    if (!(side >= params_.min_marker_px)) continue;
    obs.corner_sigma_px = kUnrefinedCornerSigmaPx;
    if (check_library_quad(gray, kCells, intrinsics_, linear_lut_,
                           LibraryQuadCheckParams{.refine_edges = params_.refine_edges}, obs)) {
      out.push_back(obs);
    }
  }
  apriltag_detections_destroy(detections);
}

void AprilTagMarkerDetector::detect(const cv::Mat& gray, std::vector<MarkerObservation>& out,
                                    std::span<const cv::Rect> rois) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument(
        "AprilTagMarkerDetector::detect: expected a non-empty 8-bit single-channel (CV_8UC1) "
        "image");
  }
  // detect_in skips regions too small for libapriltag itself; only empty ones are dropped here.
  search_regions(
      gray.size(), rois, RoiSearchParams{.min_region_px = 1},
      [&](const cv::Rect& region, std::vector<MarkerObservation>& sink) {
        detect_in(gray, region, sink);
      },
      found_, out);
}

}  // namespace cubexr::vision
