// Whether the layer does anything for an instance, and why not. The layer never refuses an
// instance: without a configuration (or, once the tracker is hosted, without a device) it stays
// in the chain and passes every call through unchanged, after saying why in the log.
//
// The configuration is found at $CUBEXR_CONFIG, else $XDG_CONFIG_HOME/cubexr/config.json, else
// $HOME/.config/cubexr/config.json (CONVENTIONS.md; the file's schema is issue 6, item 3).
#pragma once

#include <string>

namespace cubexr::driver {

struct Activation {
  std::string config_path;  // where the configuration was looked for (empty: nowhere to look)
  bool config_found = false;  // something is at config_path (whether it reads is not known)
  // Why the layer passes everything through; empty when it is active.
  std::string pass_through_reason;

  bool active() const { return pass_through_reason.empty(); }
};

// Where the configuration file is expected; empty when neither CUBEXR_CONFIG, XDG_CONFIG_HOME
// nor HOME is set.
std::string config_path_from_environment();

// Looks for the configuration (does not parse it). Never throws.
Activation resolve_activation() noexcept;

}  // namespace cubexr::driver
