#include "tools/xr_app_paths.hpp"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>

namespace cubexr::tools {
namespace {

namespace fs = std::filesystem;

// The build tree's pieces (top-level CMakeLists.txt defines them when the tests are built).
std::string build_tree_path([[maybe_unused]] const char* which) {
#if defined(CUBEXR_DEMO_RUNTIME_MANIFEST)
  const std::string w = which;
  if (w == "runtime") return CUBEXR_DEMO_RUNTIME_MANIFEST;
  if (w == "probe") return CUBEXR_DEMO_PROBE;
  if (w == "layer") return CUBEXR_DEMO_LAYER_DATA_DIR;
#endif
  return {};
}

std::string self_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : self.parent_path().string();
}

}  // namespace

XrAppPaths resolve_xr_app_paths(const std::string& runtime, const std::string& probe,
                                const std::string& layer) {
  XrAppPaths p;
  p.runtime_manifest = runtime.empty() ? build_tree_path("runtime") : runtime;
  if (p.runtime_manifest.empty() || !fs::exists(p.runtime_manifest)) {
    throw std::runtime_error(
        "no headless OpenXR runtime" +
        (p.runtime_manifest.empty() ? std::string() : " at " + p.runtime_manifest) +
        ": build the tests (the headless test runtime, tests/runtime) or pass --runtime "
        "MANIFEST.json of a runtime that offers XR_MND_headless");
  }
  if (!probe.empty()) {
    p.probe = probe;
  } else {
    p.probe = build_tree_path("probe");
    if (p.probe.empty() || !fs::exists(p.probe)) p.probe = self_dir() + "/cubexr-probe";
  }
  if (::access(p.probe.c_str(), X_OK) != 0) {
    throw std::runtime_error("cubexr-probe not found or not executable at " + p.probe +
                             " (pass --probe PATH)");
  }
  const std::string build_layer = build_tree_path("layer");
  const bool have_build_layer = !build_layer.empty() && fs::exists(build_layer);
  if (layer == "build" && !have_build_layer) {
    throw std::runtime_error("--layer build: this build has no layer manifest" +
                             (build_layer.empty() ? std::string() : " at " + build_layer));
  }
  if (layer == "build" || (layer == "auto" && have_build_layer)) p.layer_data_dir = build_layer;
  return p;
}

}  // namespace cubexr::tools
