// Semantic paths: the syntax rules of the OpenXR specification ("Well-Formed Path Strings") and the
// per-instance table that turns path strings into XrPath atoms and back.
#pragma once

#include <openxr/openxr.h>

#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace cubexr::test_runtime {

// One path component / action or action set name: non-empty, only [a-z0-9-_.], not made of
// periods only.
bool is_well_formed_name(std::string_view name);
// "/" followed by well-formed names joined by single "/", no trailing "/", shorter than
// XR_MAX_PATH_LENGTH with its terminator.
bool is_well_formed_path(std::string_view path);

// The top-level user paths the specification defines (/user/hand/left, ...).
bool is_top_level_user_path(std::string_view path);

class PathTable {
 public:
  // The atom for a well-formed path, created on first use; XR_NULL_PATH if the string is not
  // well formed.
  XrPath intern(std::string_view path);
  // The atom if the path was interned already, XR_NULL_PATH otherwise (never creates one).
  XrPath find(std::string_view path) const;
  // nullptr for XR_NULL_PATH and for atoms this instance never handed out.
  const std::string* lookup(XrPath path) const;

 private:
  std::vector<std::string> strings_;  // atom n is strings_[n - 1]; atoms are never freed
  std::unordered_map<std::string, XrPath> atoms_;
};

}  // namespace cubexr::test_runtime
