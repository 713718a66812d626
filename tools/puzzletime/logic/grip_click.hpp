// A grip "click" from the force sensors: the cube has no button, so squeezing it is the click.
//
// The total grip force (all sensors, N) is pressed once it rises to press_n and released once it
// falls below release_n; between the two it keeps its state, so sensor noise and the tremor of a
// held squeeze do not chatter. The game (game.hpp) takes the pressed state (CubeInput::grip_click)
// and acts on its rising edge. A front end reading the cube through OpenXR uses the layer's
// squeeze/select action state instead.
#pragma once

namespace cubexr::puzzletime {

class GripClickDetector {
 public:
  struct Params {
    // Above a relaxed hold (the simulator's "constant" grip: 5 N on each of the 3 sensors, 15 N
    // in all), below a deliberate squeeze (2-15 N per contact: up to 45 N).
    double press_n = 20.0;
    double release_n = 12.0;
  };

  explicit GripClickDetector(const Params& params) : params_(params) {}
  GripClickDetector() : GripClickDetector(Params{}) {}

  // The pressed state after a sample of the total force.
  bool update(double total_force_n) {
    if (pressed_) {
      pressed_ = total_force_n >= params_.release_n;
    } else {
      pressed_ = total_force_n >= params_.press_n;
    }
    return pressed_;
  }
  bool pressed() const { return pressed_; }
  const Params& params() const { return params_; }

 private:
  Params params_;
  bool pressed_ = false;
};

}  // namespace cubexr::puzzletime
