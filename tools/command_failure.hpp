// How a subcommand fails. Deep inside a command, fail() throws a CommandFailure carrying the exit
// code (tools/commands.hpp) and the reason; the subcommand's callback, made by command_callback(),
// prints "cubexr <command>: <reason>" on stderr and turns it into CLI::RuntimeError(code), which
// CLI11_PARSE makes the process's exit code. The command's name is written once, where the
// subcommand is registered.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace cubexr::tools {

class CommandFailure : public std::runtime_error {
 public:
  CommandFailure(int exit_code, const std::string& why)
      : std::runtime_error(why), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

[[noreturn]] void fail(int exit_code, const std::string& why);
// Bad input: kExitBadInput.
[[noreturn]] void fail(const std::string& why);

// The callback of the subcommand `name` ("detect", "calibrate camera"): runs `body` and reports a
// CommandFailure as above.
std::function<void()> command_callback(std::string name, std::function<void()> body);

}  // namespace cubexr::tools
