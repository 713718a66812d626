#include "core/tracker/session_recorder.hpp"

#include <chrono>
#include <cinttypes>
#include <opencv2/imgcodecs.hpp>
#include <system_error>

namespace cubexr::tracker {

// Passes frames through to the tracker and queues a copy for frames/ (the camera thread is no
// hot path: a copy of the image per frame is cheap next to the detection).
class SessionRecorder::FrameRecorder final : public vision::FrameSource {
 public:
  FrameRecorder(SessionRecorder& recorder, std::unique_ptr<vision::FrameSource> source)
      : recorder_(recorder), source_(std::move(source)) {}
  bool read(vision::Frame& frame) override {
    if (!source_->read(frame)) return false;
    recorder_.add_frame(frame);
    return true;
  }
  std::string describe() const override { return source_->describe(); }
  std::string error() const override { return source_->error(); }

 private:
  SessionRecorder& recorder_;
  std::unique_ptr<vision::FrameSource> source_;
};

SessionRecorder::SessionRecorder(std::filesystem::path dir, SessionInfo info, const Params& params)
    : dir_(std::move(dir)),
      info_(std::move(info)),
      params_(params),
      imu_q_(params.imu_queue),
      force_q_(params.force_queue),
      detection_q_(params.detection_queue),
      pose_q_(params.pose_queue),
      link_q_(params.link_queue) {
  std::error_code ec;
  if (std::filesystem::exists(dir_, ec) && !std::filesystem::is_empty(dir_, ec)) {
    throw SessionFormatError(dir_.string() +
                             ": exists and is not empty (a session needs a new directory)");
  }
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw SessionFormatError(dir_.string() + ": cannot create: " + ec.message());
  open(imu_file_, kSessionImu, imu_csv_header());
  open(force_file_, kSessionForce, force_csv_header());
  open(detection_file_, kSessionDetections, detections_csv_header());
  open(pose_file_, kSessionPoses, poses_csv_header());
  open(link_file_, kSessionLink, link_csv_header());
  writer_ = std::thread([this] { writer_loop(); });
}

SessionRecorder::~SessionRecorder() {
  try {
    finish();
  } catch (const std::exception&) {
    // finish() already closed what it could; a destructor must not throw.
  }
  for (File* f : {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_,
                  &truth_file_, &times_file_}) {
    if (f->file) std::fclose(f->file);
    f->file = nullptr;
  }
}

void SessionRecorder::open(File& f, const char* name, const char* header) {
  f.path = (dir_ / name).string();
  f.file = std::fopen(f.path.c_str(), "w");
  if (!f.file) throw SessionFormatError(f.path + ": cannot create");
  f.buffer.reserve(1 << 16);
  f.buffer.append(header);
  f.buffer.push_back('\n');
}

void SessionRecorder::flush(File& f) {
  if (!f.file || f.buffer.empty()) return;
  if (std::fwrite(f.buffer.data(), 1, f.buffer.size(), f.file) != f.buffer.size() &&
      write_error_.empty()) {
    write_error_ = f.path + ": write failed (disk full?)";
  }
  f.buffer.clear();
}

void SessionRecorder::set_truth(TruthFunction truth) {
  std::lock_guard<std::mutex> lock(truth_mutex_);
  truth_ = std::move(truth);
  open(truth_file_, kSessionTruth, truth_csv_header());
}

std::unique_ptr<vision::FrameSource> SessionRecorder::record_frames(
    std::unique_ptr<vision::FrameSource> source) {
  enable_frames();
  return std::make_unique<FrameRecorder>(*this, std::move(source));
}

void SessionRecorder::add_frame(const vision::Frame& frame) {
  std::lock_guard<std::mutex> lock(frame_mutex_);
  if (!frames_enabled_ || frame_stop_) return;
  if (frame_queue_.size() >= params_.frame_queue) {
    drop_frames_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  vision::Frame copy;
  copy.image = frame.image.clone();
  copy.t_host_ns = frame.t_host_ns;
  copy.index = frame.index;
  frame_queue_.push_back(std::move(copy));
  frame_cv_.notify_one();
}

void SessionRecorder::enable_frames() {
  if (frames_enabled_) return;
  std::error_code ec;
  std::filesystem::create_directories(dir_ / kSessionFrames, ec);
  if (ec)
    throw SessionFormatError((dir_ / kSessionFrames).string() + ": cannot create: " + ec.message());
  times_file_.path = (dir_ / kSessionFrames / "times.csv").string();
  times_file_.file = std::fopen(times_file_.path.c_str(), "w");
  if (!times_file_.file) throw SessionFormatError(times_file_.path + ": cannot create");
  times_file_.buffer = "name,t_s\n";
  {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    frames_enabled_ = true;
  }
  frame_thread_ = std::thread([this] { frame_loop(); });
}

// ---- TrackerTap (fusion thread) ----

void SessionRecorder::on_device(const protocol::DeviceInfo& info,
                                const std::optional<imu::ImuCalibration>& calibration) {
  std::lock_guard<std::mutex> lock(device_mutex_);
  has_device_ = true;
  device_ = info;
  device_after_imu_ = imu_seen_;
  calibration_ = calibration;
}

void SessionRecorder::on_imu(const protocol::ImuSample& raw) {
  ++imu_seen_;
  if (!imu_q_.try_push(raw)) drop_imu_.fetch_add(1, std::memory_order_relaxed);
}

void SessionRecorder::on_force(const protocol::ForceSample& sample) {
  if (!force_q_.try_push(ForceRecord{sample, imu_seen_}))
    drop_force_.fetch_add(1, std::memory_order_relaxed);
}

void SessionRecorder::on_observation(const CameraObservation& observation) {
  if (!detection_q_.try_push(DetectionRecord{observation, imu_seen_})) {
    drop_detections_.fetch_add(1, std::memory_order_relaxed);
  }
}

void SessionRecorder::on_link(int64_t t_ns, protocol::LinkState link) {
  if (!link_q_.try_push(LinkRecord{t_ns, link, imu_seen_}))
    drop_link_.fetch_add(1, std::memory_order_relaxed);
}

void SessionRecorder::on_snapshot(const PoseSnapshot& snapshot) {
  state_.store(snapshot.state, std::memory_order_relaxed);
  if (!pose_q_.try_push(snapshot)) drop_poses_.fetch_add(1, std::memory_order_relaxed);
}

// ---- writer threads ----

namespace {
// Every queued record formatted into the file's buffer; true if there was any.
template <typename Record, typename Append>
bool drain_into(protocol::SpscQueue<Record>& queue, std::string& buffer,
                std::atomic<uint64_t>& count, Append append) {
  Record record;
  bool any = false;
  while (queue.try_pop(record)) {
    any = true;
    append(buffer, record);
    count.fetch_add(1, std::memory_order_relaxed);
  }
  return any;
}
}  // namespace

bool SessionRecorder::drain() {
  bool any = false;
  protocol::ImuSample imu;
  while (imu_q_.try_pop(imu)) {
    any = true;
    append_imu_row(imu_file_.buffer, imu);
    if (n_imu_.fetch_add(1, std::memory_order_relaxed) == 0) {
      first_ns_.store(imu.host_time_ns, std::memory_order_relaxed);
    }
    last_ns_.store(imu.host_time_ns, std::memory_order_relaxed);
    if (truth_file_.file && truth_) {
      append_truth_row(truth_file_.buffer, truth_(imu.host_time_ns));
      n_truth_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  any = drain_into(force_q_, force_file_.buffer, n_force_, append_force_row) || any;
  any = drain_into(detection_q_, detection_file_.buffer, n_detections_,
                   [this](std::string& out, const DetectionRecord& d) {
                     append_detection_row(out, d);
                     if (d.observation.ok) n_detected_.fetch_add(1, std::memory_order_relaxed);
                   }) ||
        any;
  any = drain_into(link_q_, link_file_.buffer, n_link_, append_link_row) || any;
  any = drain_into(pose_q_, pose_file_.buffer, n_poses_, append_pose_row) || any;
  for (File* f :
       {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_, &truth_file_}) {
    if (f->buffer.size() >= (1u << 15)) flush(*f);
  }
  return any;
}

void SessionRecorder::writer_loop() {
  const auto period = std::chrono::duration<double>(params_.writer_period_s);
  while (!stop_.load(std::memory_order_acquire)) {
    bool any = false;
    {
      std::lock_guard<std::mutex> lock(truth_mutex_);  // truth_ / truth_file_ set by set_truth
      any = drain();
    }
    if (!any) std::this_thread::sleep_for(period);
  }
  std::lock_guard<std::mutex> lock(truth_mutex_);
  while (drain()) {
  }
  for (File* f :
       {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_, &truth_file_}) {
    flush(*f);
  }
}

void SessionRecorder::save_frame(const vision::Frame& frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%08" PRIu64 ".png", frame.index);
  const std::filesystem::path path = dir_ / kSessionFrames / name;
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), frame.image,
                     {cv::IMWRITE_PNG_COMPRESSION, params_.png_compression});
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) {
    drop_frames_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  times_file_.buffer.append(name);
  times_file_.buffer.push_back(',');
  char t[40];
  const int n = std::snprintf(t, sizeof t, "%lld.%09lld\n",
                              static_cast<long long>(frame.t_host_ns / 1'000'000'000),
                              static_cast<long long>(frame.t_host_ns % 1'000'000'000));
  times_file_.buffer.append(t, static_cast<size_t>(n));
  flush(times_file_);
  n_frames_.fetch_add(1, std::memory_order_relaxed);
}

void SessionRecorder::frame_loop() {
  for (;;) {
    vision::Frame frame;
    {
      std::unique_lock<std::mutex> lock(frame_mutex_);
      frame_cv_.wait(lock, [this] { return frame_stop_ || !frame_queue_.empty(); });
      if (frame_queue_.empty()) return;  // stopped and drained
      frame = std::move(frame_queue_.front());
      frame_queue_.pop_front();
    }
    save_frame(frame);
  }
}

const SessionInfo& SessionRecorder::finish() {
  if (finished_) return info_;
  finished_ = true;
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  if (frame_thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(frame_mutex_);
      frame_stop_ = true;
    }
    frame_cv_.notify_all();
    frame_thread_.join();
  }
  std::string error = write_error_;
  for (File* f : {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_,
                  &truth_file_, &times_file_}) {
    if (f->file && std::fclose(f->file) != 0 && error.empty()) error = f->path + ": write failed";
    f->file = nullptr;
  }
  {
    std::lock_guard<std::mutex> lock(device_mutex_);
    info_.has_device = has_device_;
    if (has_device_) info_.device = device_;
    info_.device_after_imu = device_after_imu_;
    if (calibration_) info_.calibration = calibration_;
  }
  info_.has_frames = frames_enabled_;
  SessionCounts& c = info_.counts;
  c.imu = n_imu_.load();
  c.force = n_force_.load();
  c.detections = n_detections_.load();
  c.link = n_link_.load();
  c.poses = n_poses_.load();
  c.frames = n_frames_.load();
  c.truth = n_truth_.load();
  c.dropped_imu = drop_imu_.load();
  c.dropped_force = drop_force_.load();
  c.dropped_detections = drop_detections_.load() + drop_link_.load();
  c.dropped_poses = drop_poses_.load();
  c.dropped_frames = drop_frames_.load();
  info_.duration_s =
      c.imu > 1 ? static_cast<double>(last_ns_.load() - first_ns_.load()) * 1e-9 : 0.0;
  write_session_info(dir_, info_);
  if (!error.empty()) throw SessionFormatError(error);
  return info_;
}

RecorderProgress SessionRecorder::progress() const {
  RecorderProgress p;
  p.imu = n_imu_.load(std::memory_order_relaxed);
  p.force = n_force_.load(std::memory_order_relaxed);
  p.detections = n_detections_.load(std::memory_order_relaxed);
  p.detected = n_detected_.load(std::memory_order_relaxed);
  p.poses = n_poses_.load(std::memory_order_relaxed);
  p.frames = n_frames_.load(std::memory_order_relaxed);
  p.dropped = drop_imu_.load() + drop_force_.load() + drop_detections_.load() + drop_poses_.load() +
              drop_link_.load() + drop_frames_.load();
  p.first_ns = first_ns_.load(std::memory_order_relaxed);
  p.last_ns = last_ns_.load(std::memory_order_relaxed);
  p.state = state_.load(std::memory_order_relaxed);
  return p;
}

}  // namespace cubexr::tracker
