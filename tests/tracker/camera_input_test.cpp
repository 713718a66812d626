// The camera input's reopen (issue 19, bug 1): a live camera that cannot be opened, or whose
// stream ends, is opened again with backoff (the intervals doubling from retry_first_s up to
// retry_max_s), says so in the log, and delivers frames again once it is back; a recording that
// ends is not reopened; interrupt() ends a retry wait at once; a network camera that accepts the
// connection and never answers fails within its open timeout (FFmpeg's own default is 30 s),
// so a tracker whose camera is away still stops promptly.
#include "core/tracker/camera_input.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/protocol/core_log.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/tracker/tracker.hpp"
#include "core/vision/frame_source.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::tracker {
namespace {

using namespace std::chrono_literals;
using cubexr::test::scaled;

// A source that gives `frames` blank frames, then fails as a camera that went away.
class ScriptedFrames final : public vision::FrameSource {
 public:
  explicit ScriptedFrames(int frames) : left_(frames) {}
  bool read(vision::Frame& frame) override {
    if (left_ == 0) {
      error_ = "scripted: no frame (stream ended)";
      return false;
    }
    --left_;
    frame.image = cv::Mat(48, 64, CV_8UC1, cv::Scalar(128));
    frame.t_host_ns = protocol::host_now_ns();
    frame.index = index_++;
    return true;
  }
  std::string describe() const override { return "scripted 64x48"; }
  std::string error() const override { return error_; }

 private:
  int left_;
  uint64_t index_ = 0;
  std::string error_;
};

// The opener's script: per attempt, either a failure (0 frames: throws, as open_frame_source
// does for a camera that is not there) or a source with that many frames. Records when each
// attempt was made.
class ScriptedOpener {
 public:
  explicit ScriptedOpener(std::vector<int> frames_per_attempt)
      : script_(std::move(frames_per_attempt)) {}

  FrameSourceOpener opener(bool live) {
    FrameSourceOpener o;
    o.name = "scripted-camera";
    o.live = live;
    o.open = [this]() -> std::unique_ptr<vision::FrameSource> {
      std::lock_guard lock(mutex_);
      attempts_ns_.push_back(protocol::host_now_ns());
      const size_t k = attempts_ns_.size() - 1;
      const int frames = k < script_.size() ? script_[k] : 0;
      if (frames == 0)
        throw std::runtime_error("scripted-camera: cannot open (connection refused)");
      return std::make_unique<ScriptedFrames>(frames);
    };
    return o;
  }
  std::vector<int64_t> attempts_ns() const {
    std::lock_guard lock(mutex_);
    return attempts_ns_;
  }

 private:
  std::vector<int> script_;
  mutable std::mutex mutex_;
  std::vector<int64_t> attempts_ns_;
};

class NoPrediction final : public PosePredictor {
 public:
  std::optional<CameraPrediction> predict_in_camera(int64_t) const override { return std::nullopt; }
};

// The core log into a string, for the messages the user reads.
class CapturedLog {
 public:
  CapturedLog() {
    stream() = std::make_shared<std::ostringstream>();
    logger() = std::make_shared<spdlog::logger>(
        "camera-input-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(*stream()));
    logger()->set_level(spdlog::level::debug);
    logger()->set_pattern("%l %v");
    set_core_log_provider([]() noexcept -> spdlog::logger& { return *logger(); });
  }
  ~CapturedLog() { set_core_log_provider(nullptr); }
  std::string text() const {
    logger()->flush();
    return stream()->str();
  }

 private:
  static std::shared_ptr<std::ostringstream>& stream() {
    static std::shared_ptr<std::ostringstream> s;
    return s;
  }
  static std::shared_ptr<spdlog::logger>& logger() {
    static std::shared_ptr<spdlog::logger> l;
    return l;
  }
};

DetectorCameraInput::Params fast_retries(double first_s, double max_s) {
  DetectorCameraInput::Params p;
  p.retry_first_s = first_s;
  p.retry_max_s = max_s;
  return p;
}

DetectorCameraInput make_input(FrameSourceOpener opener, const DetectorCameraInput::Params& p) {
  return DetectorCameraInput(std::move(opener), vision::CubeModel::default_model(),
                             vision::CameraIntrinsics::ideal(64, 48, 60), p);
}

TEST(CameraInputRetry, DelaysDoubleFromTheFirstToTheMaximum) {
  EXPECT_DOUBLE_EQ(retry_delay_s(0.25, 1.5, 1), 0.25);
  EXPECT_DOUBLE_EQ(retry_delay_s(0.25, 1.5, 2), 0.5);
  EXPECT_DOUBLE_EQ(retry_delay_s(0.25, 1.5, 3), 1.0);
  EXPECT_DOUBLE_EQ(retry_delay_s(0.25, 1.5, 4), 1.5);
  EXPECT_DOUBLE_EQ(retry_delay_s(0.25, 1.5, 1000), 1.5);
  // The layer's defaults: the "position within 2 s of frames returning" leaves the open
  // and the first detection half a second after the longest wait.
  const DetectorCameraInput::Params defaults;
  EXPECT_DOUBLE_EQ(defaults.retry_first_s, 0.25);
  EXPECT_LE(defaults.retry_max_s, 1.5);
}

TEST(CameraInputRetry, AFailedCameraIsReopenedWithBackoffAndItsFramesReturn) {
  // Down at start (3 failed opens), then 5 frames, the stream ends, down for 4 more attempts,
  // then back with 5 frames.
  ScriptedOpener script({0, 0, 0, 5, 0, 0, 0, 0, 5});
  CapturedLog log;
  // Steps of 0.1 s: a wait's margin (scheduling, below) stays under one step, so a wait that
  // did not double would show.
  constexpr double kFirst = 0.1, kMax = 0.4;
  DetectorCameraInput input = make_input(script.opener(true), fast_retries(kFirst, kMax));
  EXPECT_EQ(input.status().state, CameraInputState::kOpening);
  NoPrediction none;
  CameraObservation o;
  std::vector<uint64_t> indices;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(input.next(none, o)) << "frame " << i;
    indices.push_back(o.frame_index);
    EXPECT_EQ(input.status().state, CameraInputState::kStreaming);
  }
  // Frame indices go on across the reopen.
  for (size_t i = 0; i < indices.size(); ++i) EXPECT_EQ(indices[i], i);

  const std::vector<int64_t> t = script.attempts_ns();
  ASSERT_EQ(t.size(), 9u);
  // The wait before each attempt: after the 1st, 2nd, 3rd failure of the first outage, then
  // (the outage over with a frame) after the 1st..4th of the second. A wait is never shorter
  // than its delay; longer only by scheduling (the margin, scaled).
  const double expected_s[] = {kFirst,     2 * kFirst, kMax,  // before attempts 1..3
                               kFirst,  // attempt 4: after the 5 frames and the stream's end
                               2 * kFirst, kMax,       kMax, kMax};
  for (size_t k = 1; k < t.size(); ++k) {
    const double gap_s = static_cast<double>(t[k] - t[k - 1]) * 1e-9;
    SCOPED_TRACE(testing::Message() << "attempt " << k << ": waited " << gap_s << " s");
    EXPECT_GE(gap_s, expected_s[k - 1] - 1e-3);
    // (Attempt 4's gap also holds the reading of the first source's frames.)
    EXPECT_LT(gap_s, expected_s[k - 1] + scaled(0.09));
  }
  const CameraInputStatus status = input.status();
  EXPECT_EQ(status.opens, 2u);
  EXPECT_EQ(status.failures, 8u);  // 7 failed opens + 1 ended stream

  // The user reads what failed, when it is tried again, and that it is back.
  const std::string text = log.text();
  EXPECT_NE(
      text.find("warning tracker: camera scripted-camera: failed (scripted-camera: cannot open "
                "(connection refused)); retrying in 0.1 s"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("warning tracker: camera scripted-camera: ended (scripted: no frame (stream "
                      "ended)); retrying in 0.1 s"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("info tracker: camera scripted-camera: back after"), std::string::npos)
      << text;
}

TEST(CameraInputRetry, ARecordingThatEndsIsNotReopened) {
  ScriptedOpener script({3, 3});
  DetectorCameraInput input = make_input(script.opener(false), fast_retries(0.01, 0.01));
  NoPrediction none;
  CameraObservation o;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(input.next(none, o));
  EXPECT_FALSE(input.next(none, o));
  EXPECT_EQ(script.attempts_ns().size(), 1u);
  EXPECT_EQ(input.status().state, CameraInputState::kEnded);
  EXPECT_NE(input.error().find("stream ended"), std::string::npos) << input.error();
}

TEST(CameraInputRetry, InterruptEndsARetryWaitAtOnce) {
  ScriptedOpener script({});  // never opens
  // A wait far longer than the test: next() can only return through interrupt().
  DetectorCameraInput input = make_input(script.opener(true), fast_retries(600.0, 600.0));
  NoPrediction none;
  auto reader = std::async(std::launch::async, [&] {
    CameraObservation o;
    return input.next(none, o);
  });
  ASSERT_TRUE(cubexr::test::eventually(
      [&] { return input.status().state == CameraInputState::kRetrying; }, 2000ms));
  EXPECT_DOUBLE_EQ(input.status().retry_delay_s, 600.0);
  input.interrupt();
  ASSERT_EQ(reader.wait_for(scaled(2000ms)), std::future_status::ready);
  EXPECT_FALSE(reader.get());
  EXPECT_EQ(script.attempts_ns().size(), 1u);
  EXPECT_EQ(input.status().state, CameraInputState::kEnded);
}

// A TCP port that completes connections (the kernel's backlog) and never sends a byte: a network
// camera that hangs.
class SilentTcpServer {
 public:
  SilentTcpServer() {
    fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        listen(fd_, 8) != 0) {
      throw std::runtime_error("SilentTcpServer: cannot listen");
    }
    socklen_t len = sizeof addr;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
  }
  ~SilentTcpServer() { close(fd_); }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/stream.mjpg"; }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
};

TEST(CameraInputRetry, ANetworkCameraThatNeverAnswersFailsWithinItsOpenTimeout) {
  SilentTcpServer server;
  vision::CameraOptions options;
  options.open_timeout_s = 0.5;
  auto opening = std::async(std::launch::async, [&] {
    try {
      vision::open_frame_source(server.url(), options);
      return std::string("opened");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
  });
  // Without the timeout, FFmpeg waits for the HTTP answer 30 s.
  ASSERT_EQ(opening.wait_for(std::chrono::milliseconds(500) + scaled(1500ms)),
            std::future_status::ready)
      << "the open did not give up after its 0.5 s timeout";
  const std::string outcome = opening.get();
  EXPECT_NE(outcome.find("cannot open"), std::string::npos) << outcome;
  EXPECT_NE(outcome.find(server.url()), std::string::npos) << outcome;
}

TEST(CameraInputRetry, ATrackerWhoseCameraHangsStopsWithinTheOpenTimeout) {
  SilentTcpServer server;
  vision::CameraOptions options;
  options.open_timeout_s = 0.5;
  TrackerSetup setup;
  setup.camera_opener.name = server.url();
  setup.camera_opener.open = [&] { return vision::open_frame_source(server.url(), options); };
  setup.intrinsics = vision::CameraIntrinsics::ideal(64, 48, 60);
  Tracker tracker(std::make_unique<InjectedSampleSource>(), std::move(setup));
  tracker.start();
  ASSERT_TRUE(tracker.camera_status().has_value());
  EXPECT_EQ(tracker.camera_name(), server.url());
  std::this_thread::sleep_for(100ms);  // the camera thread is inside the open now
  auto stopping = std::async(std::launch::async, [&] { tracker.stop(); });
  EXPECT_EQ(stopping.wait_for(std::chrono::milliseconds(500) + scaled(1500ms)),
            std::future_status::ready)
      << "stop() waited for the camera longer than its open timeout";
  stopping.wait();
  EXPECT_EQ(tracker.camera_status()->state, CameraInputState::kEnded);
}

}  // namespace
}  // namespace cubexr::tracker
