// What the layer records about the handles the application creates through it (pass-through
// bookkeeping: the behaviour reads it to answer the cube's profile and the emulated ones).
#pragma once

#include <openxr/openxr.h>

#include <string>
#include <vector>

namespace cubexr::driver {

struct ActionSetRecord {
  XrActionSet handle = XR_NULL_HANDLE;
  std::string name;
  std::string localized_name;
  uint32_t priority = 0;
};

struct ActionRecord {
  XrAction handle = XR_NULL_HANDLE;
  XrActionSet action_set = XR_NULL_HANDLE;
  std::string name;
  std::string localized_name;
  XrActionType type = XR_ACTION_TYPE_BOOLEAN_INPUT;
  std::vector<XrPath> subaction_paths;
};

struct SpaceRecord {
  enum class Kind { kReference, kAction };
  XrSpace handle = XR_NULL_HANDLE;
  XrSession session = XR_NULL_HANDLE;
  Kind kind = Kind::kReference;
  XrReferenceSpaceType reference_type = XR_REFERENCE_SPACE_TYPE_LOCAL;  // kReference
  XrAction action = XR_NULL_HANDLE;                                     // kAction
  XrPath subaction_path = XR_NULL_PATH;                                 // kAction
  // poseInReferenceSpace or poseInActionSpace.
  XrPosef pose{{0.0f, 0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}};
};

struct SessionRecord {
  XrSession handle = XR_NULL_HANDLE;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  std::vector<XrActionSet> attached_action_sets;  // empty until xrAttachSessionActionSets
  std::vector<XrSpace> spaces;
};

}  // namespace cubexr::driver
