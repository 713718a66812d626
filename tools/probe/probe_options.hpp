// The command line of cubexr-probe: which hand and reference space to report, how often, and for
// how long.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace cubexr::tools::probe {

enum class Hand { kLeft, kRight };
enum class BaseSpace { kStage, kLocal };

struct ProbeOptions {
  Hand hand = Hand::kRight;             // --hand: the subaction path of every action
  BaseSpace space = BaseSpace::kStage;  // --space: the base space poses are located in
  double rate_hz = 10.0;                // --rate: JSON lines per second
  double duration_s = 0.0;              // --duration: 0 runs until SIGINT/SIGTERM
  uint64_t frames = 0;                  // --frames: sample lines to print, 0 for no limit
  // --ahead-ms: also locate the grip this far past each sample's time ("ahead"), as an
  // application predicting its display time does; 0: not.
  double ahead_ms = 0.0;
  std::string log_level = "info";       // --log-level: spdlog level of the stderr diagnostics
  // --without-cube-layer: do not set CUBEXR_LAYER_ENABLE. By default the probe sets it (when it
  // is unset) so that the installed implicit cubexr layer loads; CUBEXR_LAYER_DISABLE still wins.
  bool without_cube_layer = false;
};

// Adds the options (and the description of the output in the help footer) to `app`, writing the
// parsed values into `options`, which must outlive the parse.
void add_probe_options(CLI::App& app, ProbeOptions& options);

// "/user/hand/left" or "/user/hand/right".
const char* hand_path(Hand hand);
// "STAGE" or "LOCAL".
const char* space_name(BaseSpace space);

}  // namespace cubexr::tools::probe
