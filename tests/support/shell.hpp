// Shell commands from tests (the installer script, the command line): quoting and a run that
// captures what the command printed.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace cubexr::test {

// A word for sh: single-quoted, with embedded single quotes spelled '\''.
inline std::string sh_quote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

struct ShellResult {
  int status = -1;     // the exit status, or -1 when the command did not exit normally
  std::string output;  // stdout and stderr together
};

// Runs `command` with sh, stderr joined to stdout.
inline ShellResult run_shell(const std::string& command) {
  ShellResult result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) {
    result.output = "popen failed";
    return result;
  }
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int raw = ::pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return result;
}

}  // namespace cubexr::test
