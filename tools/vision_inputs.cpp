#include "tools/vision_inputs.hpp"

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

namespace cubexr::tools {

VisionInputs load_vision_inputs(std::string_view command, const std::string& intrinsics_path,
                                const std::string& cube_path, int exit_code) {
  VisionInputs inputs;
  try {
    inputs.intrinsics = vision::load_intrinsics(intrinsics_path);
    inputs.cube = vision::load_cube_model(cube_path);
  } catch (const std::exception& e) {
    std::cerr << "cubexr " << command << ": " << e.what() << "\n";
    throw CLI::RuntimeError(exit_code);
  }
  return inputs;
}

std::unique_ptr<vision::CubeDetector> make_cube_detector(std::string_view command,
                                                         const VisionInputs& inputs,
                                                         const std::string& cube_path,
                                                         const vision::CubeDetectorParams& params,
                                                         int exit_code) {
  try {
    return std::make_unique<vision::CubeDetector>(inputs.cube, inputs.intrinsics, params);
  } catch (const std::exception& e) {
    std::cerr << "cubexr " << command << ": " << cube_path << ": " << e.what() << "\n";
    throw CLI::RuntimeError(exit_code);
  }
}

}  // namespace cubexr::tools
