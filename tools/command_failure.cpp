#include "tools/command_failure.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <utility>

#include "tools/commands.hpp"

namespace cubexr::tools {

void fail(int exit_code, const std::string& why) {
  throw CommandFailure(exit_code, why);
}

void fail(const std::string& why) {
  throw CommandFailure(kExitBadInput, why);
}

std::function<void()> command_callback(std::string name, std::function<void()> body) {
  return [name = std::move(name), body = std::move(body)] {
    try {
      body();
    } catch (const CommandFailure& failure) {
      std::cerr << "cubexr " << name << ": " << failure.what() << "\n";
      throw CLI::RuntimeError(failure.exit_code());
    }
  };
}

}  // namespace cubexr::tools
