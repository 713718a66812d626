// Environment variables set (or unset) for the length of a test, restored afterwards: the
// loader, the layer and the test runtime are configured through the environment.
#pragma once

#include <cstdlib>
#include <map>
#include <optional>
#include <string>

namespace cubexr::test {

class ScopedEnv {
 public:
  ScopedEnv() = default;
  ~ScopedEnv() {
    for (const auto& [name, old] : saved_) {
      if (old) {
        ::setenv(name.c_str(), old->c_str(), 1);
      } else {
        ::unsetenv(name.c_str());
      }
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

  // nullopt unsets the variable.
  void set(const std::string& name, const std::optional<std::string>& value) {
    if (saved_.find(name) == saved_.end()) {
      const char* old = std::getenv(name.c_str());
      saved_[name] = old ? std::optional<std::string>(old) : std::nullopt;
    }
    if (value) {
      ::setenv(name.c_str(), value->c_str(), 1);
    } else {
      ::unsetenv(name.c_str());
    }
  }

 private:
  std::map<std::string, std::optional<std::string>> saved_;
};

// One variable set (or, with nullptr, unset) for the life of the object.
class EnvVar {
 public:
  EnvVar(const char* name, const char* value) {
    env_.set(name, value != nullptr ? std::optional<std::string>(value) : std::nullopt);
  }

 private:
  ScopedEnv env_;
};

}  // namespace cubexr::test
