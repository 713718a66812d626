// The cube through OpenXR actions via the cubexr layer, as any OpenXR application sees it:
// cubexr-probe (a headless OpenXR application) runs as a child through the Khronos loader, a
// runtime and the cubexr layer (tools/probe/probe_process.hpp, set up the way `cubexr demo` does);
// its rows give the grip pose's orientation (in STAGE), the squeeze value and the squeeze click.
// The game takes the layer's click as its grip click (the layer config's thresholds match
// GripClickDetector's), and squeeze x full scale as the grip force.
#pragma once

#include <json/value.h>

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tools/probe/probe_process.hpp"
#include "tools/puzzletime/app/cube_input_source.hpp"
#include "tools/puzzletime/logic/grip_click.hpp"

namespace cubexr::puzzletime {

struct OpenXrInputParams {
  std::string probe;             // the cubexr-probe executable
  std::string runtime_manifest;  // XR_RUNTIME_JSON
  // The folder holding this build's layer manifest (XDG_DATA_HOME); empty: the layer the loader
  // finds installed.
  std::string layer_data_dir;
  std::string work_dir;  // the layer's config, the probe's output (created)
  // Written to work_dir/config.json and given to the layer (CUBEXR_CONFIG); nullopt: the user's
  // own configuration.
  std::optional<Json::Value> config;
  double full_scale_n = 40.0;       // the layer's force.full_scale_n (squeeze -> N)
  double rate_hz = 60.0;            // probe rows per second
  GripClickDetector::Params click;  // when a row has no click state
  // With a camera: the orientation counts as valid only once the position has been valid (the
  // first camera fix), because the layer's IMU-only orientation before it has an arbitrary
  // heading that the fusion then replaces (tracker_input.hpp). From then on the fusion keeps the
  // heading, also while the camera loses the cube.
  bool require_position = true;
};

class OpenXrInput final : public CubeInputSource {
 public:
  // Writes the config and starts the probe. Throws std::runtime_error when it cannot.
  explicit OpenXrInput(OpenXrInputParams params);
  // Ends the probe (SIGINT, then waits).
  ~OpenXrInput() override;

  void poll(double t0_s, std::vector<CubeInput>& fresh) override;
  std::string status() const override;
  bool ok() const override;
  std::string describe() const override;
  std::string failure() const override { return failure_; }

 private:
  OpenXrInputParams params_;
  std::unique_ptr<tools::probe::ProbeProcess> probe_;
  tools::probe::ProbeResult fresh_;
  tools::probe::ProbeRow last_;
  bool have_row_ = false;
  bool running_ = true;
  bool position_seen_ = false;  // a row had a valid position (the fusion has the heading)
  std::string failure_;
  GripClickDetector click_;
  double last_t_s_ = 0.0;
};

}  // namespace cubexr::puzzletime
