#include "tools/probe/probe_process.hpp"

#include <fcntl.h>
#include <json/reader.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "tools/child_process.hpp"

extern char** environ;

namespace cubexr::tools::probe {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool array_of(const Json::Value& v, Json::ArrayIndex n) {
  return v.isArray() && v.size() == n;
}

ProbeRow to_row(const Json::Value& v) {
  ProbeRow r;
  r.t_host_s = v["t_host_s"].asDouble();
  if (v["profile"].isString()) r.profile = v["profile"].asString();
  const Json::Value& pose = v["pose"];
  if (pose.isObject()) {
    if (array_of(pose["p"], 3)) {
      r.has_p = true;
      for (Json::ArrayIndex i = 0; i < 3; ++i) r.p[i] = pose["p"][i].asDouble();
    }
    if (array_of(pose["q"], 4)) {
      r.has_q = true;
      for (Json::ArrayIndex i = 0; i < 4; ++i) r.q_wxyz[i] = pose["q"][i].asDouble();
    }
  }
  const Json::Value& flags = v["flags"];
  r.orientation_valid = flags["orientation_valid"].asBool();
  r.orientation_tracked = flags["orientation_tracked"].asBool();
  r.position_valid = flags["position_valid"].asBool();
  r.position_tracked = flags["position_tracked"].asBool();
  if (v["squeeze"].isNumeric()) r.squeeze = v["squeeze"].asDouble();
  if (v["force"].isNumeric()) r.force = v["force"].asDouble();
  if (v["click"].isBool()) r.click = v["click"].asBool();
  const Json::Value& active = v["active"];
  r.all_active = true;
  r.none_active = true;
  for (const char* a : {"grip", "aim", "squeeze", "force", "click", "select"}) {
    r.all_active = r.all_active && active[a].asBool();
    r.none_active = r.none_active && !active[a].asBool();
  }
  return r;
}

}  // namespace

ProbeProcess::ProbeProcess(const std::string& probe, const std::vector<std::string>& args,
                           const Env& env, const std::string& dir)
    : probe_(probe), out_path_(dir + "/probe_stdout.txt"), err_path_(dir + "/probe_stderr.txt") {
  std::map<std::string, std::string> vars;
  for (char** e = environ; *e != nullptr; ++e) {
    const char* eq = std::strchr(*e, '=');
    if (eq != nullptr) vars[std::string(*e, static_cast<size_t>(eq - *e))] = eq + 1;
  }
  for (const auto& [name, value] : env) {
    if (value) {
      vars[name] = *value;
    } else {
      vars.erase(name);
    }
  }
  std::vector<std::string> env_s;
  for (const auto& [k, v] : vars) env_s.push_back(k + "=" + v);
  std::vector<std::string> argv{probe_};
  argv.insert(argv.end(), args.begin(), args.end());
  pid_ = spawn_with_output(std::move(argv), std::move(env_s), out_path_, err_path_);
}

ProbeProcess::~ProbeProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
}

std::string ProbeProcess::memory_map() const {
  return pid_ > 0 ? slurp("/proc/" + std::to_string(pid_) + "/maps") : std::string();
}

bool ProbeProcess::poll(ProbeResult& fresh) {
  if (pid_ > 0 && waitpid(pid_, &status_, WNOHANG) == pid_) {
    pid_ = -1;
    exited_ = true;
  }
  std::ifstream in(out_path_, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(polled_bytes_));
  std::ostringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  const size_t end = text.rfind('\n');
  if (end != std::string::npos) {
    parse_probe_lines(text.substr(0, end + 1), fresh);
    polled_bytes_ += end + 1;
  }
  return pid_ > 0;
}

void ProbeProcess::interrupt() {
  if (pid_ > 0) kill(pid_, SIGINT);
}

ProbeResult ProbeProcess::wait(std::chrono::milliseconds timeout) {
  ProbeResult result;
  if (pid_ <= 0 && !exited_) {
    result.err = "posix_spawn " + probe_ + " failed";
    return result;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (pid_ > 0) {
    if (waitpid(pid_, &status_, WNOHANG) == pid_) break;
    if (std::chrono::steady_clock::now() >= deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
      result.err = "(killed after " + std::to_string(timeout.count()) + " ms)\n";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pid_ = -1;
  exited_ = true;
  result.exit_code = WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  result.out = slurp(out_path_);
  result.err += slurp(err_path_);
  parse_probe_lines(result.out, result);
  return result;
}

void parse_probe_lines(const std::string& text, ProbeResult& result) {
  Json::CharReaderBuilder builder;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    Json::Value v;
    std::string errors;
    std::istringstream in(line);
    if (!Json::parseFromStream(builder, in, &v, &errors) || !v.isObject()) {
      result.bad_lines.push_back(line);
    } else if (v.isMember("event")) {
      result.events.push_back(v);
    } else if (v.isMember("t_host_s")) {
      result.rows.push_back(to_row(v));
    }
  }
}

std::string describe(const ProbeResult& r) {
  return "probe exit " + std::to_string(r.exit_code) + ", " + std::to_string(r.rows.size()) +
         " rows\n--- probe stderr\n" + r.err.substr(0, 6000) + "\n--- probe stdout (start)\n" +
         r.out.substr(0, 3000);
}

}  // namespace cubexr::tools::probe
