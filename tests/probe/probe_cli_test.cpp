// cubexr-probe as an application: the built executable, run as a child process, over the real
// Khronos loader and the headless test runtime (tests/runtime). The child's environment holds
// nothing of the machine's OpenXR setup: XR_RUNTIME_JSON names the test runtime, and
// XR_API_LAYER_PATH and the XDG_* folders point at an empty folder, so no installed layer or
// runtime is in the chain (as tests/layer/layer_loader_test.cpp does).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <json/json.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/support/temp_dir.hpp"
#include "tests/support/time_scale.hpp"
#include "tools/child_process.hpp"

extern char** environ;

namespace {

using namespace std::chrono_literals;
using Env = std::vector<std::pair<std::string, std::string>>;

constexpr const char* kSimpleProfile = "/interaction_profiles/khr/simple_controller";
constexpr double kPoseTolerance = 1e-4;

struct RunParams {
  std::chrono::milliseconds timeout{20000};  // scaled (test::time_scale()); then SIGKILL and fail
  // Send SIGTERM once stdout holds this many sample lines (the run is under way, whatever the
  // machine's speed).
  std::optional<std::size_t> sigterm_after_samples;
  bool json_output = true;  // stdout must be JSON lines (not for --help)
};

// The sample lines ("t": ...) written so far to `path`.
std::size_t count_sample_lines(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);)
    n += line.find("\"t\":") != std::string::npos ? 1 : 0;
  return n;
}

struct ProbeRun {
  int exit_code = -1;  // -1: killed by a signal
  std::chrono::milliseconds elapsed{0};
  std::string out;
  std::string err;
  bool all_lines_parse = true;
  std::vector<Json::Value> samples;  // lines with "t"
  std::vector<Json::Value> events;   // lines with "event"
  std::size_t line_count = 0;
};

bool starts_with(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

// The child's environment: this process's, minus every variable the loader, the test runtime or
// the cubexr layer reads, plus the isolated set-up and `extra` (which wins).
std::vector<std::string> child_environment(const Env& extra) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    if (starts_with(kv, "XR_") || starts_with(kv, "XDG_") || starts_with(kv, "CUBEXR_")) continue;
    env.push_back(kv);
  }
  const std::string empty = CUBEXR_PROBE_TEST_EMPTY_DIR;
  Env base = {{"XR_RUNTIME_JSON", CUBEXR_TEST_RUNTIME_MANIFEST},
              {"XR_API_LAYER_PATH", empty},
              {"XDG_DATA_HOME", empty},
              {"XDG_DATA_DIRS", empty},
              {"XDG_CONFIG_HOME", empty},
              {"XDG_CONFIG_DIRS", empty}};
  for (const auto& [k, v] : extra) {
    bool replaced = false;
    for (auto& [bk, bv] : base) {
      if (bk == k) {
        bv = v;
        replaced = true;
      }
    }
    if (!replaced) base.emplace_back(k, v);
  }
  for (const auto& [k, v] : base) env.push_back(k + "=" + v);
  return env;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

ProbeRun run_probe(const std::vector<std::string>& args, const Env& env = {},
                   const RunParams& params = {}) {
  cubexr::testing::TempDir dir("cubexr_probe_run");
  const std::string out_path = dir.file("stdout.txt");
  const std::string err_path = dir.file("stderr.txt");

  ProbeRun run;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> argv{CUBEXR_PROBE_EXECUTABLE};
  argv.insert(argv.end(), args.begin(), args.end());
  int spawned = 0;
  const pid_t pid = cubexr::tools::spawn_with_output(std::move(argv), child_environment(env),
                                                    out_path, err_path, &spawned);
  if (spawned != 0) {
    ADD_FAILURE() << "posix_spawn " << CUBEXR_PROBE_EXECUTABLE << ": " << spawned;
    return run;
  }
  int status = 0;
  bool termed = false;
  const std::chrono::milliseconds timeout = cubexr::test::scaled(params.timeout);
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    const auto elapsed = std::chrono::steady_clock::now() - start;
    if (params.sigterm_after_samples && !termed &&
        count_sample_lines(out_path) >= *params.sigterm_after_samples) {
      kill(pid, SIGTERM);
      termed = true;
    }
    if (elapsed >= timeout) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      ADD_FAILURE() << "cubexr-probe did not finish within " << timeout.count() << " ms";
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  run.elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - start);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = read_file(out_path);
  run.err = read_file(err_path);

  if (!params.json_output) return run;
  std::istringstream lines(run.out);
  std::string line;
  Json::CharReaderBuilder reader;
  while (std::getline(lines, line)) {
    ++run.line_count;
    Json::Value v;
    std::string errors;
    std::istringstream in(line);
    if (!Json::parseFromStream(reader, in, &v, &errors) || !v.isObject()) {
      run.all_lines_parse = false;
      ADD_FAILURE() << "not a JSON object: " << line << " (" << errors << ")";
      continue;
    }
    if (v.isMember("t")) run.samples.push_back(v);
    if (v.isMember("event")) run.events.push_back(v);
  }
  return run;
}

std::string describe(const ProbeRun& r) {
  return "exit " + std::to_string(r.exit_code) + "\n--- stdout\n" + r.out.substr(0, 4000) +
         "\n--- stderr\n" + r.err.substr(0, 4000);
}

void expect_vec(const Json::Value& a, std::initializer_list<double> expected, double tol,
                const char* what) {
  ASSERT_TRUE(a.isArray()) << what << ": " << a.toStyledString();
  ASSERT_EQ(a.size(), expected.size()) << what;
  Json::ArrayIndex i = 0;
  for (double e : expected) {
    EXPECT_NEAR(a[i].asDouble(), e, tol) << what << "[" << i << "]";
    ++i;
  }
}

TEST(ProbeCli, ReportsTheRuntimesFixedRightHandPose) {
  const ProbeRun r = run_probe({"--frames", "5", "--rate", "50"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.all_lines_parse);
  ASSERT_EQ(r.samples.size(), 5u) << describe(r);
  for (const Json::Value& s : r.samples) {
    EXPECT_EQ(s["profile"].asString(), kSimpleProfile);
    expect_vec(s["pose"]["p"], {0.2, 1.2, -0.3}, kPoseTolerance, "grip p");
    expect_vec(s["pose"]["q"], {1.0, 0.0, 0.0, 0.0}, kPoseTolerance, "grip q");
    expect_vec(s["aim"]["p"], {0.2, 1.2, -0.35}, kPoseTolerance, "aim p");  // 5 cm along -z
    for (const char* f :
         {"orientation_valid", "orientation_tracked", "position_valid", "position_tracked"})
      EXPECT_TRUE(s["flags"][f].asBool()) << f;
    expect_vec(s["velocity"]["linear"], {0.0, 0.0, 0.0}, 1e-9, "linear velocity");
    expect_vec(s["velocity"]["angular"], {0.0, 0.0, 0.0}, 1e-9, "angular velocity");
    // The simple controller has no squeeze: those actions stay unbound and inactive.
    EXPECT_TRUE(s["squeeze"].isNull());
    EXPECT_TRUE(s["force"].isNull());
    EXPECT_TRUE(s["click"].isNull());
    ASSERT_TRUE(s["select"].isBool());
    EXPECT_FALSE(s["select"].asBool());
    EXPECT_TRUE(s["active"]["grip"].asBool());
    EXPECT_TRUE(s["active"]["aim"].asBool());
    EXPECT_TRUE(s["active"]["select"].asBool());
    EXPECT_FALSE(s["active"]["squeeze"].asBool());
    // With no time offset XrTime is CLOCK_MONOTONIC, and t_host_s is t converted back.
    EXPECT_NEAR(s["t_host_s"].asDouble(), static_cast<double>(s["t"].asInt64()) * 1e-9, 1e-5);
  }
  for (std::size_t i = 1; i < r.samples.size(); ++i)
    EXPECT_GT(r.samples[i]["t"].asInt64(), r.samples[i - 1]["t"].asInt64());
  ASSERT_EQ(r.events.size(), 1u) << describe(r);
  EXPECT_EQ(r.events[0]["event"].asString(), "interaction_profile_changed");
  EXPECT_EQ(r.events[0]["profile"].asString(), kSimpleProfile);
  // The runtime does not know the cube's profile: reported, not fatal.
  EXPECT_NE(r.err.find("XR_ERROR_PATH_UNSUPPORTED"), std::string::npos) << r.err;
}

TEST(ProbeCli, FramesPrintsExactlyThatManySampleLines) {
  const ProbeRun r = run_probe({"--frames", "7", "--rate", "100"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.samples.size(), 7u);
  EXPECT_EQ(r.line_count, r.samples.size() + r.events.size()) << describe(r);
}

TEST(ProbeCli, QuaternionIsWrittenScalarFirst) {
  // 180° about y: (w, x, y, z) = (0, 0, 1, 0); the aim pose is then 5 cm along world +z.
  const ProbeRun r = run_probe({"--frames", "3", "--rate", "50"},
                               {{"CUBEXR_TEST_RUNTIME_RIGHT_GRIP_POSE", "0.1 1.0 -0.5 0 0 1 0"}});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.samples.size(), 3u) << describe(r);
  for (const Json::Value& s : r.samples) {
    expect_vec(s["pose"]["p"], {0.1, 1.0, -0.5}, kPoseTolerance, "grip p");
    // q and -q are the same rotation; the runtime keeps the sign it was given.
    expect_vec(s["pose"]["q"], {0.0, 0.0, 1.0, 0.0}, kPoseTolerance, "grip q");
    expect_vec(s["aim"]["p"], {0.1, 1.0, -0.45}, kPoseTolerance, "aim p");
  }
}

TEST(ProbeCli, LocalSpaceIsStageMovedUp) {
  // LOCAL is STAGE translated 1.6 m up (tests/runtime/README.md).
  const ProbeRun r = run_probe({"--frames", "3", "--rate", "50", "--space", "LOCAL"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.samples.size(), 3u) << describe(r);
  for (const Json::Value& s : r.samples)
    expect_vec(s["pose"]["p"], {0.2, 1.2 - 1.6, -0.3}, kPoseTolerance, "grip p in LOCAL");
}

TEST(ProbeCli, LeftHandHasNoDevice) {
  const ProbeRun r = run_probe({"--frames", "3", "--rate", "50", "--hand", "left"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.samples.size(), 3u) << describe(r);
  for (const Json::Value& s : r.samples) {
    EXPECT_TRUE(s["profile"].isNull());
    EXPECT_TRUE(s["pose"].isNull());
    EXPECT_TRUE(s["select"].isNull());
    EXPECT_FALSE(s["flags"]["position_valid"].asBool());
    for (const char* k : {"grip", "aim", "squeeze", "force", "click", "select"})
      EXPECT_FALSE(s["active"][k].asBool()) << k;
  }
}

TEST(ProbeCli, SelectFollowsTheRuntimesToggle) {
  const ProbeRun r = run_probe({"--frames", "40", "--rate", "50"},
                               {{"CUBEXR_TEST_RUNTIME_SELECT_TOGGLE_MS", "100"}});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.samples.size(), 40u) << describe(r);
  int changes = 0;
  bool seen_true = false;
  bool seen_false = false;
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    ASSERT_TRUE(r.samples[i]["select"].isBool()) << i;
    const bool v = r.samples[i]["select"].asBool();
    (v ? seen_true : seen_false) = true;
    if (i > 0 && v != r.samples[i - 1]["select"].asBool()) ++changes;
  }
  EXPECT_TRUE(seen_true);
  EXPECT_TRUE(seen_false);
  // 40 lines at 50 Hz span 0.8 s: 7 or 8 toggles; allow for a slow machine. At most one toggle per
  // 100 ms of the lines' own span (which a slow machine stretches), plus the ends.
  const double span_s =
      static_cast<double>(r.samples.back()["t"].asInt64() - r.samples.front()["t"].asInt64()) *
      1e-9;
  EXPECT_GE(changes, 4) << describe(r);
  EXPECT_LE(changes, static_cast<int>(span_s / 0.100) + 2) << "span " << span_s << " s\n"
                                                           << describe(r);
}

TEST(ProbeCli, ZeroTimeRuntimeStillGivesIncreasingTime) {
  // predictedDisplayTime 0 and xrBeginFrame refused; XrTime 1000 s ahead of CLOCK_MONOTONIC, so
  // the time must come from the runtime's conversion, not from the host clock directly.
  const ProbeRun r = run_probe({"--frames", "10", "--rate", "50"},
                               {{"CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME", "1"},
                                {"CUBEXR_TEST_RUNTIME_TIME_OFFSET_NS", "1000000000000"}});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(r.samples.size(), 10u) << describe(r);
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    const Json::Value& s = r.samples[i];
    EXPECT_GT(s["t"].asInt64(), 0);
    if (i > 0) {
      EXPECT_GT(s["t"].asInt64(), r.samples[i - 1]["t"].asInt64()) << i;
    }
    EXPECT_NEAR(static_cast<double>(s["t"].asInt64()) * 1e-9 - s["t_host_s"].asDouble(), 1000.0,
                1e-5);
    expect_vec(s["pose"]["p"], {0.2, 1.2, -0.3}, kPoseTolerance, "grip p");
    EXPECT_EQ(s["profile"].asString(), kSimpleProfile);
  }
  // Paced at --rate by the probe itself: 9 intervals of 20 ms, never shorter (the probe does not
  // burst); longer only by a late frame (the margin, scaled).
  const double span_s =
      static_cast<double>(r.samples.back()["t"].asInt64() - r.samples.front()["t"].asInt64()) *
      1e-9;
  EXPECT_GT(span_s, 9 * 0.015) << describe(r);
  EXPECT_LT(span_s, 9 * (0.020 + cubexr::test::scaled(0.020))) << describe(r);
  EXPECT_NE(r.err.find("xrBeginFrame refused"), std::string::npos) << r.err;
}

TEST(ProbeCli, DurationEndsTheRun) {
  const ProbeRun r = run_probe({"--duration", "0.5", "--rate", "20"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  // 0.5 s at 20 Hz: 10 lines, at most one per period (no bursts); fewer only when frames come late.
  EXPECT_GE(r.samples.size(), 7u) << describe(r);
  EXPECT_LE(r.samples.size(), 12u) << describe(r);
  // It ran its duration, and then ended: start-up and shutdown are the margin (scaled).
  EXPECT_GE(r.elapsed, 500ms);
  EXPECT_LT(r.elapsed, cubexr::test::scaled(5000ms));
}

TEST(ProbeCli, SigtermEndsTheRunCleanly) {
  RunParams params;
  params.sigterm_after_samples = 3;
  const ProbeRun r = run_probe({"--rate", "20"}, {}, params);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_GE(r.samples.size(), 3u) << describe(r);
  EXPECT_TRUE(r.all_lines_parse);
}

TEST(ProbeCli, BadUsageExitsWith2) {
  const std::vector<std::vector<std::string>> bad = {{"--no-such-option"}, {"--hand", "middle"},
                                                     {"--space", "VIEW"},  {"--rate", "0"},
                                                     {"--frames", "-1"},   {"--frames", "many"}};
  for (const auto& args : bad) {
    const ProbeRun r = run_probe(args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << "\n" << describe(r);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(r.err.empty());
  }
}

TEST(ProbeCli, HelpDocumentsTheQuaternionOrder) {
  RunParams params;
  params.json_output = false;
  const ProbeRun r = run_probe({"--help"}, {}, params);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("w, x, y, z"), std::string::npos) << r.out;
}

TEST(ProbeCli, NoRuntimeExitsWith3AndSaysWhy) {
  const ProbeRun r =
      run_probe({"--frames", "1"}, {{"XR_RUNTIME_JSON", "/nonexistent/cubexr/no_runtime.json"}});
  EXPECT_EQ(r.exit_code, 3) << describe(r);
  EXPECT_TRUE(r.samples.empty());
  EXPECT_NE(r.err.find("XR_ERROR_"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no_runtime.json"), std::string::npos) << r.err;
}

// Debian's XR_APILAYER_LUNARG_core_validation between the probe and the runtime, in the normal
// and in the zero-time mode: nothing in its report, on stderr or on stdout.
TEST(ProbeCli, CoreValidationLayerFindsNothing) {
  const std::string manifest_dir = CUBEXR_CORE_VALIDATION_LAYER_DIR;
  if (!std::filesystem::exists(manifest_dir)) GTEST_SKIP() << "install openxr-layer-corevalidation";
  cubexr::testing::TempDir dir("cubexr_probe_validation");
  for (const char* zero_time : {"0", "1"}) {
    const std::string report = dir.file(std::string("core_validation_") + zero_time + ".txt");
    const ProbeRun r = run_probe({"--frames", "20", "--rate", "50"},
                                 {{"XR_API_LAYER_PATH", manifest_dir},
                                  {"XR_ENABLE_API_LAYERS", "XR_APILAYER_LUNARG_core_validation"},
                                  {"XR_CORE_VALIDATION_EXPORT_TYPE", "text"},
                                  {"XR_CORE_VALIDATION_FILE_NAME", report},
                                  {"CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME", zero_time}});
    ASSERT_EQ(r.exit_code, 0) << "zero time " << zero_time << "\n" << describe(r);
    EXPECT_EQ(r.samples.size(), 20u) << describe(r);
    // The layer announces itself on stderr when it loads (and writes the report file only when
    // it has something to say; tests/runtime shows that a misuse does reach such a file).
    EXPECT_NE(r.err.find("Core Validation output type: text"), std::string::npos) << r.err;
    const std::string log = std::filesystem::exists(report) ? read_file(report) : std::string();
    for (const std::string* text : {&log, &r.err, &r.out}) {
      for (const char* bad : {"VUID", "VALID_ERROR", "VALID_WARNING", "[error]"})
        EXPECT_EQ(text->find(bad), std::string::npos) << bad << " in:\n" << *text;
    }
  }
}

}  // namespace
