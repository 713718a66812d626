// cubexr-probe as the application: a child process with this process's environment plus a few
// variables, its stdout (one JSON object per line) and stderr captured in files, parsed with
// jsoncpp (while it runs with poll(), when it ends with wait()). Started and waited for
// separately, so that `cubexr demo` prints a live table and a test can change the simulated cube
// while the probe runs.
#pragma once

#include <json/value.h>
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cubexr::tools::probe {

// One sample line of the probe, in the fields its readers use (cubexr-probe --help).
struct ProbeRow {
  double t_host_s = 0.0;  // the instant the row is located at, CLOCK_MONOTONIC seconds
  std::optional<std::string> profile;
  bool has_p = false, has_q = false;
  double p[3] = {0, 0, 0};
  double q_wxyz[4] = {1, 0, 0, 0};
  bool orientation_valid = false, orientation_tracked = false;
  bool position_valid = false, position_tracked = false;
  std::optional<double> squeeze;
  std::optional<double> force;
  std::optional<bool> click;
  // Every action (grip, aim, squeeze, force, click, select) active / none active.
  bool all_active = false;
  bool none_active = true;
};

struct ProbeResult {
  int exit_code = -1;  // -1: killed by a signal or never started
  std::string out, err;
  std::vector<ProbeRow> rows;
  std::vector<Json::Value> events;  // {"event": ...} lines
  std::vector<std::string> bad_lines;
};

class ProbeProcess {
 public:
  using Env = std::vector<std::pair<std::string, std::optional<std::string>>>;

  // Spawns the probe executable `probe` with `args`; `env` is applied on top of this process's
  // environment (nullopt unsets). Output goes to files in `dir`.
  ProbeProcess(const std::string& probe, const std::vector<std::string>& args, const Env& env,
               const std::string& dir);
  // Kills a child still running (a failed test must not leave it behind).
  ~ProbeProcess();
  ProbeProcess(const ProbeProcess&) = delete;
  ProbeProcess& operator=(const ProbeProcess&) = delete;

  // The child's memory map (/proc/PID/maps) while it runs: which libraries the loader loaded.
  std::string memory_map() const;

  bool started() const { return pid_ > 0 || exited_; }
  // While it runs: the lines completed since the last poll() (rows, events, bad lines; `out`,
  // `err` and `exit_code` stay empty / -1). Returns false once the child has exited (the last
  // lines are then in wait()).
  bool poll(ProbeResult& fresh);
  // Sends SIGINT (the probe ends its session cleanly and exits).
  void interrupt();

  // Waits for the child to exit (SIGKILL after `timeout`) and parses its output: every line,
  // including those poll() returned.
  ProbeResult wait(std::chrono::milliseconds timeout);

 private:
  std::string probe_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string out_path_, err_path_;
  size_t polled_bytes_ = 0;  // of stdout, up to the last complete line poll() parsed
};

// Parses probe output lines (complete lines only) into `into`.
void parse_probe_lines(const std::string& text, ProbeResult& into);

// The text of a run for a failure message: exit code, stderr, the first lines of stdout.
std::string describe(const ProbeResult& result);

}  // namespace cubexr::tools::probe
