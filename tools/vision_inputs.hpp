// The camera intrinsics, the cube model and the detector the vision commands (detect, view)
// start from.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::tools {

struct VisionInputs {
  vision::CameraIntrinsics intrinsics;
  vision::CubeModel cube;
};

// Loads both files. A missing or malformed one prints "cubexr <command>: <the loader's message,
// which names the file and key>" to stderr and throws CLI::RuntimeError(exit_code).
VisionInputs load_vision_inputs(std::string_view command, const std::string& intrinsics_path,
                                const std::string& cube_path, int exit_code);

// The cube detector for them. A model the detector cannot use (OpenCV refuses its marker family
// or size) prints "cubexr <command>: <cube_path>: <why>" and throws CLI::RuntimeError(exit_code).
std::unique_ptr<vision::CubeDetector> make_cube_detector(std::string_view command,
                                                         const VisionInputs& inputs,
                                                         const std::string& cube_path,
                                                         const vision::CubeDetectorParams& params,
                                                         int exit_code);

}  // namespace cubexr::tools
