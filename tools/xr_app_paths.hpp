// Where a command that runs an OpenXR application of its own (`cubexr demo`, `cubexr puzzletime
// --input openxr`) finds the pieces: the headless runtime's manifest, cubexr-probe and the
// cubexr layer — this build's when the command line was built with the tests, else what is
// installed next to it and what the loader finds.
#pragma once

#include <string>

namespace cubexr::tools {

struct XrAppPaths {
  std::string runtime_manifest;  // XR_RUNTIME_JSON
  std::string probe;             // the cubexr-probe executable
  std::string layer_data_dir;    // this build's layer (XDG_DATA_HOME); empty: the installed one
};

// runtime: a manifest, or empty for this build's headless test runtime; probe: a path, or empty
// for this build's, else the one next to this executable; layer: auto | build | installed.
// Throws std::runtime_error naming what is missing and the option that gives it.
XrAppPaths resolve_xr_app_paths(const std::string& runtime, const std::string& probe,
                                const std::string& layer);

}  // namespace cubexr::tools
