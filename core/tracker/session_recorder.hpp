// Records a running tracker into a session directory (session_format.hpp). As the tracker's
// TrackerTap it only copies each event into a lock-free queue on the fusion thread; its own
// writer thread formats and writes the files, so a slow disk never delays the tracker (a full
// queue drops the event and counts it in session.json's "counts"). Frames are saved by a
// FrameSource wrapper (record_frames) on the camera thread, encoded to PNG on a second writer
// thread.
//
// Lifecycle: construct (creates the directory, which must not exist or be empty, and writes a
// first session.json marked incomplete), hand tap() and record_frames() to the tracker, start
// the tracker, ... stop the tracker, then finish() (drains the queues, closes the files,
// rewrites session.json with the counts).
//
// A write error (a full disk) stops all writing at once: the file that failed is cut back to its
// last complete row, nothing more is written to any file, what was still to be written is
// counted as dropped, write_error() says why while the tracker still runs, and finish() writes
// session.json with the counts of the rows the files hold. A small reserve file (64 KiB,
// ".space-reserve" while recording) is removed before that last write, so a full disk still has
// room for session.json. The CSVs are written together, the IMU last: a replay ignores events
// after the last IMU row, so the session is consistent wherever the error cut it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/protocol/spsc_queue.hpp"
#include "core/tracker/session_format.hpp"
#include "core/tracker/tracker_tap.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::tracker {

// A file the recorder streams into, in whole rows (a CSV) or whole (a PNG).
class RecordingFile {
 public:
  virtual ~RecordingFile() = default;
  // Appends all of `bytes`; on failure returns why in the OS's words ("No space left on
  // device"), having perhaps written a part of them.
  virtual std::optional<std::string> append(std::string_view bytes) = 0;
  // Cuts the file back to its first `size` bytes (its last complete row); why not on failure.
  virtual std::optional<std::string> truncate(uint64_t size) = 0;
  // Closes it (once); why not on failure.
  virtual std::optional<std::string> close() = 0;
};

// Creates the files the recorder streams into: the operating system's (os_recording_storage),
// or a test's, which fails a write the way a full disk does.
class RecordingStorage {
 public:
  virtual ~RecordingStorage() = default;
  // Creates (or empties) `path`. Throws SessionFormatError naming it and the OS's reason.
  virtual std::unique_ptr<RecordingFile> create(const std::filesystem::path& path) = 0;
};

std::shared_ptr<RecordingStorage> os_recording_storage();

struct SessionRecorderParams {
  // Queue capacities (powers of two): at 1 kHz the IMU queue holds 16 s, far more than any
  // disk stall the writer thread sleeps through.
  size_t imu_queue = 16384;
  size_t force_queue = 4096;
  size_t detection_queue = 1024;
  size_t pose_queue = 16384;
  size_t link_queue = 64;
  // Frames waiting for the PNG encoder (each a full image, ~1 MB at 720p grey): 2 s at 30 Hz
  // of a slow disk or a busy machine; beyond this a frame is dropped (counted).
  size_t frame_queue = 64;
  // PNG compression 0..9: 1 encodes a 720p grey frame in a few ms, lossless like any level.
  int png_compression = 1;
  // The writer thread's sleep when nothing is queued.
  double writer_period_s = 0.002;
  // Where the CSVs and frames go; null: os_recording_storage().
  std::shared_ptr<RecordingStorage> storage;
};

// The truth of a simulated session at a host time (evaluated on the writer thread).
using TruthFunction = std::function<TruthRecord(int64_t host_ns)>;

// Rows written so far (a CSV is written in blocks: these lag what the tracker sent by a
// fraction of a second), and what was dropped (queues full, or after a write error).
struct RecorderProgress {
  uint64_t imu = 0, force = 0, detections = 0, detected = 0, poses = 0, frames = 0, dropped = 0;
  int64_t first_ns = 0, last_ns = 0;
  TrackingState state = TrackingState::kSearching;
};

class SessionRecorder final : public TrackerTap {
 public:
  using Params = SessionRecorderParams;

  // `info`: the static part of session.json (source, tracker params, camera, intrinsics, model,
  // simulation); the device, calibration and counts are filled in while recording. Throws
  // SessionFormatError when the directory exists and is not empty, is a file, or cannot be
  // created, and when its first files cannot be written.
  SessionRecorder(std::filesystem::path dir, SessionInfo info, const Params& params = Params{});
  ~SessionRecorder() override;
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  // Simulated sessions: truth.csv gets truth(host_ns) for every IMU sample. Before any event.
  void set_truth(TruthFunction truth);
  // Wraps the tracker's frame source so that every frame read is also saved to frames/
  // (enable_frames, then add_frame for each).
  std::unique_ptr<vision::FrameSource> record_frames(std::unique_ptr<vision::FrameSource> source);
  // Saves frames from now on (frames/ and its times.csv, a writer thread). Once; before
  // add_frame. Throws SessionFormatError when frames/ cannot be created. A recorder attached to
  // a running tracker (the studio) gets its frames this way instead of through record_frames.
  void enable_frames();
  // Any thread, after enable_frames(): queues a copy of `frame` for frames/ (dropped and counted
  // when the queue is full); ignored before enable_frames() or after finish().
  void add_frame(const vision::Frame& frame);

  // After the tracker has stopped: writes everything queued and session.json. Idempotent.
  // Throws SessionFormatError on a write error, naming the file and the OS's reason (the files
  // written so far stay, and session.json counts them: info() holds what it says).
  const SessionInfo& finish();
  // session.json's content: complete after finish().
  const SessionInfo& info() const { return info_; }

  RecorderProgress progress() const;
  // Any thread: why the recorder stopped writing ("DIR/imu.csv: cannot write: No space left on
  // device"), as soon as it did; nullopt while all is well.
  std::optional<std::string> write_error() const;
  const std::filesystem::path& dir() const { return dir_; }

  // TrackerTap (the tracker's fusion thread).
  void on_device(const protocol::DeviceInfo& info,
                 const std::optional<imu::ImuCalibration>& calibration) override;
  void on_imu(const protocol::ImuSample& raw) override;
  void on_force(const protocol::ForceSample& sample) override;
  void on_observation(const CameraObservation& observation) override;
  void on_link(int64_t t_ns, protocol::LinkState link) override;
  void on_snapshot(const PoseSnapshot& snapshot) override;

 private:
  class FrameRecorder;
  // One streamed file: rows are formatted into `buffer` and written in blocks. The counters it
  // points to are the recorder's (read by progress() on another thread).
  struct File {
    std::unique_ptr<RecordingFile> sink;
    std::string path;
    std::string buffer;
    uint64_t buffered_rows = 0;
    uint64_t written_bytes = 0;  // the file ends at a complete row here
    std::atomic<uint64_t>* written_rows = nullptr;
    std::atomic<uint64_t>* lost_rows = nullptr;  // null: not counted (truth.csv is derived)
  };

  void open(File& f, const std::filesystem::path& path, const char* header,
            std::atomic<uint64_t>& written, std::atomic<uint64_t>* lost);
  bool write_rows(File& f);  // false once writing has stopped
  void discard_rows(File& f);
  void stop_writing(std::string why);
  bool writing_stopped() const { return write_failed_.load(std::memory_order_acquire); }
  bool drain();  // writer thread: true if anything was formatted
  void write_csvs();
  void writer_loop();
  void frame_loop();
  void save_frame(const vision::Frame& frame);
  bool write_png(const std::filesystem::path& path, const vision::Frame& frame);
  void close_files();
  void fill_counts();

  std::filesystem::path dir_;
  SessionInfo info_;
  Params params_;
  TruthFunction truth_;

  protocol::SpscQueue<protocol::ImuSample> imu_q_;
  protocol::SpscQueue<ForceRecord> force_q_;
  protocol::SpscQueue<DetectionRecord> detection_q_;
  protocol::SpscQueue<PoseSnapshot> pose_q_;
  protocol::SpscQueue<LinkRecord> link_q_;
  uint64_t imu_seen_ = 0;  // fusion thread: IMU samples received (the after_imu of other events)

  std::shared_ptr<RecordingStorage> storage_;
  File imu_file_, force_file_, detection_file_, pose_file_, link_file_, truth_file_, times_file_;
  // The writer thread's record of what is in imu_file_'s and detection_file_'s buffers.
  int64_t imu_buffered_first_ns_ = 0, imu_buffered_last_ns_ = 0;
  uint64_t detected_buffered_ = 0;
  std::vector<unsigned char> png_;  // the frame thread's encoded image

  mutable std::mutex error_mutex_;  // write_error_: the writer and frame threads vs any reader
  std::string write_error_;
  std::atomic<bool> write_failed_{false};

  std::mutex truth_mutex_;   // set_truth vs the writer thread (never taken by the tracker)
  std::mutex device_mutex_;  // on_device (fusion thread, once) vs finish()
  bool has_device_ = false;
  protocol::DeviceInfo device_;
  uint64_t device_after_imu_ = 0;
  std::optional<imu::ImuCalibration> calibration_;

  // Frames: the camera thread queues copies, the frame thread encodes them.
  std::mutex frame_mutex_;
  std::condition_variable frame_cv_;
  std::deque<vision::Frame> frame_queue_;
  bool frames_enabled_ = false;
  bool frame_stop_ = false;
  std::thread frame_thread_;

  std::atomic<uint64_t> n_imu_{0}, n_force_{0}, n_detections_{0}, n_detected_{0}, n_poses_{0},
      n_link_{0}, n_frames_{0}, n_truth_{0};
  // Lost: a full queue (the tracker's threads) or rows not written after a write error.
  std::atomic<uint64_t> drop_imu_{0}, drop_force_{0}, drop_detections_{0}, drop_poses_{0},
      drop_link_{0}, drop_frames_{0};
  std::atomic<int64_t> first_ns_{0}, last_ns_{0};
  std::atomic<TrackingState> state_{TrackingState::kSearching};

  std::atomic<bool> stop_{false};
  std::thread writer_;
  bool finished_ = false;
};

}  // namespace cubexr::tracker
