#include "core/vision/aruco_detector.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

#include "core/vision/aruco_dictionary.hpp"
#include "core/vision/library_quad_check.hpp"
#include "core/vision/roi_search.hpp"

namespace cubexr::vision {
namespace {

// A clipped region smaller than this is not searched: detectMarkers' thresholds need room.
constexpr int kMinRegionPx = 8;

}  // namespace

struct ArucoMarkerDetector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> parameters;
  // Reused between calls: detectMarkers' outputs.
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<std::vector<cv::Point2f>> rejected;
  std::vector<int> ids;
  std::vector<cv::Point2f> subpix;
  std::vector<MarkerObservation> found;
};

ArucoMarkerDetector::ArucoMarkerDetector(std::string_view dictionary, const DetectorParams& params,
                                         const CameraIntrinsics* intrinsics)
    : name_("aruco:" + std::string(dictionary)),
      params_(params),
      intrinsics_(intrinsics),
      cells_(0),
      impl_(std::make_unique<Impl>()) {
  if (!(params.min_marker_px >= 4.0) || !(params.gamma > 0) || !std::isfinite(params.gamma)) {
    throw std::invalid_argument(
        "ArucoMarkerDetector: expected DetectorParams.min_marker_px >= 4 and gamma > 0");
  }
  impl_->dictionary = predefined_aruco_dictionary(dictionary);
  if (impl_->dictionary.empty()) {
    throw std::invalid_argument("ArucoMarkerDetector: unknown dictionary '" +
                                std::string(dictionary) +
                                "': expected an OpenCV predefined dictionary such as DICT_4X4_50");
  }
  cells_ = impl_->dictionary->markerSize + 2;
  linear_lut_ = make_linearisation_lut(params.gamma);

  cv::Ptr<cv::aruco::DetectorParameters> p = cv::aruco::DetectorParameters::create();
  // One adaptive-threshold window instead of the default three (3, 13, 23): each scale costs a
  // threshold, a contour pass and the candidate checks, and the 3-px window mostly turns noise
  // into contours. A 7-px window still outlines markers of every size the cube shows (from
  // ~14 px up to 200+ px: on wide black borders it keeps a band along the edge, whose outer
  // contour is the same quad), about twice as fast as the default on 720p.
  p->adaptiveThreshWinSizeMin = 7;
  p->adaptiveThreshWinSizeMax = 7;
  p->adaptiveThreshWinSizeStep = 10;
  // Bits are read from a finer canonical image, sampling only the middle 40 % of each cell:
  // with the default (4 px per cell, 13 % margin) blur mixes neighbouring cells and a third
  // of the 20-px markers fail to decode.
  p->perspectiveRemovePixelPerCell = 8;
  p->perspectiveRemoveIgnoredMarginPerCell = 0.3;
  // The library's corners are only a starting point for the edge fit; CORNER_REFINE_SUBPIX's
  // window is one absolute size for every marker in 4.6 (it locks onto the inner bits of
  // small markers), so the sub-pixel step is done here per marker instead.
  p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  // Exact codes only: a corrected read can be a mirrored or damaged marker taken for another id
  // (DICT_4X4_50 corrects at most one bit anyway, which the default rate already rounds away).
  p->errorCorrectionRate = 0.0;
  impl_->parameters = p;
}

ArucoMarkerDetector::~ArucoMarkerDetector() = default;

void ArucoMarkerDetector::detect_in(const cv::Mat& gray, const cv::Rect& region,
                                    std::vector<MarkerObservation>& out) {
  Impl& im = *impl_;
  const cv::Mat view = gray(region);
  // Perimeter limits are relative to the larger side of the searched image.
  const double max_dim = std::max(region.width, region.height);
  im.parameters->minMarkerPerimeterRate = std::min(1.0, 4.0 * params_.min_marker_px / max_dim);
  im.parameters->maxMarkerPerimeterRate = 4.0;
  im.corners.clear();
  im.rejected.clear();
  im.ids.clear();
  try {
    cv::aruco::detectMarkers(view, im.dictionary, im.corners, im.ids, im.parameters, im.rejected);
  } catch (const cv::Exception&) {
    return;  // never fail on image content; a region too small for the thresholds finds nothing
  }
  const cv::Point2d offset(region.x, region.y);
  for (size_t m = 0; m < im.ids.size(); ++m) {
    MarkerObservation obs;
    obs.id = im.ids[m];
    for (size_t i = 0; i < 4; ++i) {
      obs.corners_px[i] = cv::Point2d(im.corners[m][i]) + offset;
    }
    const double side = min_side_px(obs.corners_px);
    if (side < params_.min_marker_px) continue;
    const double cell_px = side / cells_;

    if (!params_.refine_edges) {
      // Corner windows only: within half a cell of the corner only the border is seen, so the
      // window keeps the inner bits out (CORNER_REFINE_SUBPIX's one absolute window does not).
      im.subpix.assign(im.corners[m].begin(), im.corners[m].end());
      for (cv::Point2f& p : im.subpix) p += cv::Point2f(offset);
      const int half_win = std::clamp(static_cast<int>(0.5 * cell_px), 2, 8);
      cv::cornerSubPix(gray, im.subpix, cv::Size(half_win, half_win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01));
      bool subpix_ok = true;
      for (size_t i = 0; i < 4; ++i) {
        const cv::Point2d d = cv::Point2d(im.subpix[i]) - obs.corners_px[i];
        if (!(std::hypot(d.x, d.y) <= 0.5 * cell_px + 1.0)) subpix_ok = false;
      }
      if (subpix_ok) {
        for (size_t i = 0; i < 4; ++i) obs.corners_px[i] = cv::Point2d(im.subpix[i]);
      }
    }
    obs.corner_sigma_px = kUnrefinedCornerSigmaPx;
    if (check_library_quad(gray, cells_, intrinsics_, linear_lut_,
                           LibraryQuadCheckParams{.refine_edges = params_.refine_edges}, obs)) {
      out.push_back(obs);
    }
  }
}

void ArucoMarkerDetector::detect(const cv::Mat& gray, std::vector<MarkerObservation>& out,
                                 std::span<const cv::Rect> rois) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument(
        "ArucoMarkerDetector::detect: expected a non-empty 8-bit single-channel (CV_8UC1) image");
  }
  search_regions(
      gray.size(), rois, RoiSearchParams{.min_region_px = kMinRegionPx},
      [&](const cv::Rect& region, std::vector<MarkerObservation>& sink) {
        detect_in(gray, region, sink);
      },
      impl_->found, out);
}

}  // namespace cubexr::vision
