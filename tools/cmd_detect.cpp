// cubexr detect --intrinsics CAM.yaml --cube MODEL.json --output POSES.csv IMAGE...
// The cube's pose T_C_B in each image: markers of the cube model's family, the joint cube pose.
// One row per image: image,ok,n_markers,ids,px,py,pz,qw,qx,qy,qz,reproj_px (metres; ids
// separated by ';'; ok 0 with empty pose fields when no pose was found). A folder stands for its
// images (*.png, *.jpg, *.jpeg, *.bmp) in name order. An image that cannot be used (unreadable,
// not the intrinsics' resolution, refused by OpenCV) is named on stderr, gets an ok-0 row, and
// makes the exit code 1.
// --prior POSES.csv (header image,px,py,pz,qw,qx,qy,qz; one row per image named by its file name
// without the folder: the predicted T_C_B) runs the tracking mode on each image that has a row,
// as the live tracker does with the fusion's prediction (the others frame by frame), and adds a
// column `path`: edge_fit, markers_in_rois or full_frame (CubeDetection::path).
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/image_folder_source.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/pose_file.hpp"
#include "tools/vision_inputs.hpp"

namespace cubexr::tools {
namespace {

// Some images could not be used (unreadable, the wrong size, refused by OpenCV): their rows say
// ok 0, the others are written.
constexpr int kExitSomeImagesFailed = 1;

struct DetectOptions {
  std::string intrinsics_path;
  std::string cube_path;
  std::string output;
  std::vector<std::string> images;
  double gamma = 2.2;
  bool no_refine = false;
  std::string prior_path;
  bool no_edge_bias = false;
};

const char* path_name(vision::DetectionPath path) {
  switch (path) {
    case vision::DetectionPath::kEdgeTracking:
      return "edge_fit";
    case vision::DetectionPath::kMarkersInRois:
      return "markers_in_rois";
    case vision::DetectionPath::kFullFrame:
      break;
  }
  return "full_frame";
}

// The images named on the command line, a folder standing for its images in name order.
std::vector<std::string> expand_image_arguments(const std::vector<std::string>& arguments) {
  std::vector<std::string> images;
  for (const std::string& argument : arguments) {
    std::error_code ec;
    if (!std::filesystem::is_directory(argument, ec)) {
      images.push_back(argument);
      continue;
    }
    std::vector<std::filesystem::path> files;
    try {
      files = vision::image_files_in(argument);
    } catch (const std::exception& e) {
      fail(kExitBadInput, e.what());
    }
    if (files.empty())
      fail(kExitBadInput, argument + ": a folder without images (*.png, *.jpg, *.jpeg, *.bmp)");
    for (const std::filesystem::path& file : files) images.push_back(file.string());
  }
  return images;
}

// The image as the detector takes it, or empty with `error` naming the file and why not.
cv::Mat load_detectable_image(const std::string& path, const DetectOptions& o,
                              const vision::CameraIntrinsics& intrinsics, std::string& error) {
  cv::Mat image = vision::read_image_file(path, cv::IMREAD_GRAYSCALE, error);
  if (image.empty()) return image;
  // Intrinsics of another resolution give a wrong pose, not a failed one: refuse it.
  if (image.cols != intrinsics.width || image.rows != intrinsics.height) {
    error = path + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
            " but the intrinsics (" + o.intrinsics_path + ") are for " +
            std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height) +
            "; give the intrinsics of the camera that took it";
    return {};
  }
  return image;
}

void write_detection_row(std::ostream& out, const std::string& path, const vision::CubeDetection& d,
                         const vision::CubeModel& cube, bool with_path) {
  std::string ids;
  int on_cube = 0;
  const auto add_id = [&](int id) {
    if (cube.face_for_marker(id) == nullptr) return;
    ids += (ids.empty() ? "" : ";") + std::to_string(id);
    ++on_cube;
  };
  // The edge fit at the prediction decodes nothing: the markers whose edges it used.
  if (d.path == vision::DetectionPath::kEdgeTracking && d.markers.empty()) {
    for (const int id : d.pose.marker_ids) add_id(id);
  } else {
    for (const vision::MarkerObservation& m : d.markers) add_id(m.id);
  }
  out << path << "," << (d.pose.ok ? 1 : 0) << "," << on_cube << "," << ids;
  if (d.pose.ok) {
    Eigen::Quaterniond q = d.pose.q_C_B.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one sign for the same rotation
    const Eigen::Vector3d& p = d.pose.p_C_B;
    out << "," << p.x() << "," << p.y() << "," << p.z() << "," << q.w() << "," << q.x() << ","
        << q.y() << "," << q.z() << "," << d.pose.reprojection_rms_px;
  } else {
    out << ",,,,,,,,";
  }
  if (with_path) out << "," << path_name(d.path);
  out << "\n";
}

// --prior: the predicted T_C_B by image file name.
std::map<std::string, Eigen::Isometry3d> read_priors(const std::string& path) {
  std::map<std::string, Eigen::Isometry3d> priors;
  try {
    for (const PoseFileRow& row : read_pose_file(path, {.unique_images = true})) {
      priors.emplace(row.image, row.T_C_B);
    }
  } catch (const std::runtime_error& e) {
    fail(kExitBadInput, std::string("--prior: ") + e.what());
  }
  return priors;
}

// A full disk may show only when the last buffer is flushed, at close.
void close_output(std::ofstream& out, const std::string& path) {
  out.close();
  if (!out) {
    fail(kExitBadInput, "cannot write --output " + path + " (" + std::strerror(errno) +
                            "): the poses are not saved");
  }
}

void run_detect(const DetectOptions& o) {
  const VisionInputs inputs =
      load_vision_inputs("detect", o.intrinsics_path, o.cube_path, kExitBadInput);
  const vision::CameraIntrinsics& intrinsics = inputs.intrinsics;
  const vision::CubeModel& cube = inputs.cube;
  vision::CubeDetectorParams params;
  params.markers.gamma = o.gamma;
  params.markers.refine_edges = !o.no_refine;
  params.edge_bias.enabled = !o.no_edge_bias;
  const std::unique_ptr<vision::CubeDetector> detector =
      make_cube_detector("detect", inputs, o.cube_path, params, kExitBadInput);
  const std::vector<std::string> images = expand_image_arguments(o.images);
  const bool with_prior = !o.prior_path.empty();
  const std::map<std::string, Eigen::Isometry3d> priors =
      with_prior ? read_priors(o.prior_path) : std::map<std::string, Eigen::Isometry3d>{};

  std::ofstream out(o.output);
  if (!out) fail(kExitBadInput, "cannot write --output " + o.output);
  out << "image,ok,n_markers,ids,px,py,pz,qw,qx,qy,qz,reproj_px" << (with_prior ? ",path" : "")
      << "\n";
  out << std::setprecision(9);
  int failed = 0;
  for (const std::string& path : images) {
    std::string error;
    const cv::Mat image = load_detectable_image(path, o, intrinsics, error);
    if (!image.empty()) {
      try {
        const auto prior = priors.find(std::filesystem::path(path).filename().string());
        const std::optional<Eigen::Isometry3d> predicted =
            prior == priors.end() ? std::nullopt : std::optional<Eigen::Isometry3d>(prior->second);
        write_detection_row(out, path, detector->detect(image, predicted), cube, with_prior);
        continue;
      } catch (const std::exception& e) {
        error = path + ": the detection failed (" + e.what() + ")";
      }
    }
    std::cerr << "cubexr detect: " << error << "\n";
    ++failed;
    out << path << ",0,0,,,,,,,,," << (with_prior ? "," : "") << "\n";
  }
  close_output(out, o.output);
  // The camera's edge bias over the images (what --gamma and its sharpening did to the edges).
  const vision::EdgeBiasEstimate& bias = detector->edge_bias().running_estimate();
  if (bias.valid) {
    std::cout << "cubexr detect: edge bias " << std::showpos << std::fixed << std::setprecision(3)
              << bias.bias_px << std::noshowpos
              << " px towards white (removed; running estimate over the images, linearisation "
                 "gamma "
              << std::setprecision(2) << o.gamma << ")\n";
  }
  if (failed > 0) {
    std::cerr << "cubexr detect: " << failed << " of " << images.size()
              << " images not used (their rows say ok 0)\n";
    throw CLI::RuntimeError(kExitSomeImagesFailed);
  }
}

}  // namespace

void register_detect(CLI::App& app) {
  auto o = std::make_shared<DetectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "detect", "The cube's pose (T_C_B) in images: markers, joint PnP, one CSV row per image");
  cmd->add_option("--intrinsics", o->intrinsics_path, "Camera intrinsics (OpenCV YAML)")
      ->required();
  cmd->add_option("--cube", o->cube_path, "Cube model (JSON, e.g. manifest/cube-default.json)")
      ->required();
  cmd->add_option("--output", o->output,
                  "CSV: image,ok,n_markers,ids,px,py,pz,qw,qx,qy,qz,reproj_px")
      ->required();
  cmd->add_option("--gamma", o->gamma,
                  "The camera's display gamma, linearised before edge fitting (1: linear); a wrong "
                  "one is corrected by the measured edge bias unless --no-edge-bias")
      ->check(CLI::Range(0.2, 5.0))
      ->capture_default_str();
  cmd->add_flag("--no-refine", o->no_refine, "Skip the edge-line corner refinement");
  cmd->add_option("--prior", o->prior_path,
                  "CSV image,px,py,pz,qw,qx,qy,qz: the predicted T_C_B per image (its file name, "
                  "no folder); runs the tracking mode (an extra output column `path`)");
  cmd->add_flag("--no-edge-bias", o->no_edge_bias,
                "Keep the edges where the --gamma linearisation puts them (no correction of the "
                "tone curve's and sharpening's edge bias measured on each marker)");
  cmd->add_option("images", o->images,
                  "Images (any format OpenCV reads) or folders of images (*.png, *.jpg, *.jpeg, "
                  "*.bmp, in name order)")
      ->required();
  cmd->callback(command_callback("detect", [o] { run_detect(*o); }));
}

}  // namespace cubexr::tools
