#include "core/fusion/pose_fusion.hpp"

#include <stdexcept>

#include "core/fusion/eskf_fusion.hpp"
#include "core/fusion/seed_fusion.hpp"

namespace cubexr::fusion {

const std::vector<std::string>& fusion_mode_names() {
  static const std::vector<std::string> names{"eskf", "seed"};
  return names;
}

std::unique_ptr<PoseFusion> make_pose_fusion(std::string_view mode, const FusionSetup& setup) {
  if (mode == "eskf") return std::make_unique<EskfFusion>(setup);
  if (mode == "seed") return std::make_unique<SeedFusion>(setup);
  throw std::invalid_argument("unknown fusion mode '" + std::string(mode) +
                              "' (expected eskf or seed)");
}

}  // namespace cubexr::fusion
