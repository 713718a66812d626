// A child process (the probe, the command line) with its stdout and stderr in files: for
// `cubexr demo` and the tests, which read what the child printed while or after it runs.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/types.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace cubexr::tools {

// posix_spawn of argv[0] with `argv` and the environment `env` ("NAME=value" each). Returns the
// child's pid, or -1 with posix_spawn's error in *error.
inline pid_t spawn_with_output(std::vector<std::string> argv, std::vector<std::string> env,
                               const std::string& out_path, const std::string& err_path,
                               int* error = nullptr) {
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&files, STDERR_FILENO, err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, args[0], &files, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&files);
  if (error != nullptr) *error = spawned;
  return spawned == 0 ? pid : -1;
}

}  // namespace cubexr::tools
