#include "core/vision/detection_overlay.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace cubexr::vision {

void draw_markers(cv::Mat& out, const CubeDetection& detection, const CubeModel& model) {
  const cv::Scalar green(0, 220, 0), red(0, 0, 255), yellow(0, 220, 255);
  for (const MarkerObservation& m : detection.markers) {
    std::vector<cv::Point> poly;
    for (const cv::Point2d& c : m.corners_px)
      poly.emplace_back(cv::Point(cvRound(c.x), cvRound(c.y)));
    const bool on_cube = model.face_for_marker(m.id) != nullptr;
    cv::polylines(out, poly, true, on_cube ? green : yellow, 1, cv::LINE_AA);
    cv::circle(out, poly[0], 3, red, cv::FILLED, cv::LINE_AA);  // corner 0
    cv::putText(out, std::to_string(m.id), poly[0] + cv::Point(4, -4), cv::FONT_HERSHEY_SIMPLEX,
                0.5, on_cube ? green : yellow, 1, cv::LINE_AA);
  }
}

void draw_cube_pose(cv::Mat& out, const Eigen::Isometry3d& T_C_B, const CubeModel& model,
                    const CameraIntrinsics& intrinsics, const cv::Scalar& colour, int thickness,
                    bool axes) {
  // Behind the camera (or on its plane) the projection is meaningless.
  const double h = 0.5 * model.edge_m;
  std::vector<cv::Point3d> corners_C;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_B((i & 1) ? h : -h, (i & 2) ? h : -h, (i & 4) ? h : -h);
    const Eigen::Vector3d p_C = T_C_B * p_B;
    if (p_C.z() <= 1e-3) return;
    corners_C.emplace_back(p_C.x(), p_C.y(), p_C.z());
  }
  std::vector<cv::Point2d> px;
  project_points(intrinsics, corners_C, px);
  // The 12 edges: corner pairs that differ in one coordinate.
  for (int a = 0; a < 8; ++a) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      const int b = a | bit;
      if (b == a) continue;
      cv::line(out, px[static_cast<size_t>(a)], px[static_cast<size_t>(b)], colour, thickness,
               cv::LINE_AA);
    }
  }
  if (!axes) return;
  const Eigen::Matrix3d R = T_C_B.linear();
  const cv::Matx33d R_cv(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1),
                         R(2, 2));
  cv::Vec3d rvec;
  cv::Rodrigues(R_cv, rvec);
  const Eigen::Vector3d t = T_C_B.translation();
  cv::drawFrameAxes(out, intrinsics.camera_matrix, intrinsics.distortion, rvec,
                    cv::Vec3d(t.x(), t.y(), t.z()), static_cast<float>(model.edge_m), 2);
}

cv::Mat draw_detection(const cv::Mat& image, const CubeDetection& detection, const CubeModel& model,
                       const CameraIntrinsics& intrinsics, const std::string& status) {
  cv::Mat out;
  if (image.channels() == 1) {
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.clone();
  }
  draw_markers(out, detection, model);
  if (detection.pose.ok) {
    draw_cube_pose(out, detection.pose.T_C_B(), model, intrinsics, cv::Scalar(255, 160, 0), 1,
                   true);
  }
  char line[200];
  if (detection.pose.ok) {
    const Eigen::Vector3d& p = detection.pose.p_C_B;
    std::snprintf(
        line, sizeof line, "cube at (%.3f, %.3f, %.3f) m, %zu markers, %.2f px rms%s", p.x(), p.y(),
        p.z(), detection.pose.marker_ids.size(), detection.pose.reprojection_rms_px,
        detection.searched_rois ? (detection.fell_back_to_full_frame ? ", ROI failed" : ", ROI")
                                : "");
  } else {
    std::snprintf(line, sizeof line, "no cube pose (%zu markers)", detection.markers.size());
  }
  std::string text = line;
  if (!status.empty()) text = status + "  " + text;
  cv::putText(out, text, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 3,
              cv::LINE_AA);
  cv::putText(out, text, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return out;
}

}  // namespace cubexr::vision
