// Which behaviour an instance gets: the cube's (configuration read, tracker hosted) or none
// (pass-through), and why. The one place the configuration reaches the layer.
#pragma once

#include <memory>
#include <string>

#include "driver/layer_activation.hpp"
#include "driver/layer_hooks.hpp"

namespace cubexr::driver {

struct HooksChoice {
  std::unique_ptr<LayerHooks> hooks;  // never null
  std::string description;            // for the log: "active: ..." or "passing through: ..."
};

// Never throws: a configuration that cannot be read is logged (its file, key and expectation)
// and the instance passes everything through.
HooksChoice make_layer_hooks(const Activation& activation) noexcept;

}  // namespace cubexr::driver
