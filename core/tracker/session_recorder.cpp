#include "core/tracker/session_recorder.hpp"

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <system_error>

namespace cubexr::tracker {

namespace {

// While recording: space given back before session.json is rewritten at the end, so that a disk
// filled by the recording still has room for it (session.json, with a calibration, is ~5 KiB).
constexpr const char* kSpaceReserve = ".space-reserve";
constexpr size_t kSpaceReserveBytes = 64 * 1024;
// A CSV's rows are written once any buffer holds this much (a few times a second at 1 kHz).
constexpr size_t kWriteBlockBytes = 1u << 15;

// The operating system's files, unbuffered: the recorder hands them whole blocks, and a failed
// write must be seen (and its errno read) at once, not at a later flush.
class OsRecordingFile final : public RecordingFile {
 public:
  OsRecordingFile(std::FILE* file, std::filesystem::path path)
      : file_(file), path_(std::move(path)) {
    std::setvbuf(file_, nullptr, _IONBF, 0);
  }
  ~OsRecordingFile() override { close(); }
  std::optional<std::string> append(std::string_view bytes) override {
    errno = 0;
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) == bytes.size()) return std::nullopt;
    return os_error_text(errno);
  }
  std::optional<std::string> truncate(uint64_t size) override {
    std::error_code ec;
    std::filesystem::resize_file(path_, size, ec);
    if (ec) return ec.message();
    return std::nullopt;
  }
  std::optional<std::string> close() override {
    if (!file_) return std::nullopt;
    errno = 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (closed) return std::nullopt;
    return os_error_text(errno);
  }

 private:
  std::FILE* file_;
  std::filesystem::path path_;
};

class OsRecordingStorage final : public RecordingStorage {
 public:
  std::unique_ptr<RecordingFile> create(const std::filesystem::path& path) override {
    std::FILE* file = std::fopen(path.c_str(), "w");
    if (!file) throw SessionFormatError(path.string() + ": cannot create: " + os_error_text(errno));
    return std::make_unique<OsRecordingFile>(file, path);
  }
};

// A new session directory: refuses a file, or a directory that holds anything. True when it
// did not exist.
bool create_session_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(dir, ec);
  if (std::filesystem::is_regular_file(status)) {
    throw SessionFormatError(dir.string() +
                             ": is a file (a session is a new directory: give a directory path)");
  }
  if (std::filesystem::exists(status) && !std::filesystem::is_directory(status)) {
    throw SessionFormatError(dir.string() + ": exists and is not a directory");
  }
  if (std::filesystem::exists(status) && !std::filesystem::is_empty(dir, ec)) {
    throw SessionFormatError(dir.string() +
                             ": exists and is not empty (a session needs a new directory)");
  }
  const bool existed = std::filesystem::exists(status);
  std::filesystem::create_directories(dir, ec);
  if (ec) throw SessionFormatError(dir.string() + ": cannot create: " + ec.message());
  return !existed;
}

// A recording that could not start leaves nothing that looks like a session.
void remove_session_files(const std::filesystem::path& dir, bool created) {
  std::error_code ec;
  if (created) {
    std::filesystem::remove_all(dir, ec);
    return;
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::filesystem::remove_all(entry.path(), ec);
  }
}

void reserve_space(const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary);
  const std::string filler(kSpaceReserveBytes, '\n');  // written bytes: a sparse file reserves none
  out.write(filler.data(), static_cast<std::streamsize>(filler.size()));
  out.flush();
  if (!out) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw SessionFormatError(path.parent_path().string() +
                             ": cannot write (no room for a session?): " + os_error_text(errno));
  }
}

}  // namespace

std::shared_ptr<RecordingStorage> os_recording_storage() {
  return std::make_shared<OsRecordingStorage>();
}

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
      link_q_(params.link_queue),
      storage_(params.storage ? params.storage : os_recording_storage()) {
  const bool created = create_session_directory(dir_);
  try {
    // A session from the start: a recording cut short (a full disk, a crash) still has one.
    if (info_.created_utc.empty()) info_.created_utc = utc_now_iso8601();
    info_.incomplete = "the recording has not finished (session.json is rewritten at its end)";
    write_session_info(dir_, info_);
    reserve_space(dir_ / kSpaceReserve);
    open(imu_file_, dir_ / kSessionImu, imu_csv_header(), n_imu_, &drop_imu_);
    open(force_file_, dir_ / kSessionForce, force_csv_header(), n_force_, &drop_force_);
    open(detection_file_, dir_ / kSessionDetections, detections_csv_header(), n_detections_,
         &drop_detections_);
    open(pose_file_, dir_ / kSessionPoses, poses_csv_header(), n_poses_, &drop_poses_);
    open(link_file_, dir_ / kSessionLink, link_csv_header(), n_link_, &drop_link_);
  } catch (const SessionFormatError&) {
    remove_session_files(dir_, created);
    throw;
  }
  writer_ = std::thread([this] { writer_loop(); });
}

SessionRecorder::~SessionRecorder() {
  try {
    finish();
  } catch (const std::exception&) {
    // finish() already closed what it could; a destructor must not throw.
  }
}

void SessionRecorder::open(File& f, const std::filesystem::path& path, const char* header,
                           std::atomic<uint64_t>& written, std::atomic<uint64_t>* lost) {
  f.path = path.string();
  f.sink = storage_->create(path);
  f.written_rows = &written;
  f.lost_rows = lost;
  f.buffer.reserve(2 * kWriteBlockBytes);
  // The header at once: a disk without room for it fails here, before the recording starts.
  f.buffer.append(header);
  f.buffer.push_back('\n');
  if (const std::optional<std::string> error = f.sink->append(f.buffer)) {
    throw SessionFormatError(f.path + ": cannot write: " + *error);
  }
  f.written_bytes = f.buffer.size();
  f.buffer.clear();
}

// ---- writing, and stopping at the first error ----

void SessionRecorder::stop_writing(std::string why) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  if (write_error_.empty()) write_error_ = std::move(why);
  write_failed_.store(true, std::memory_order_release);
}

std::optional<std::string> SessionRecorder::write_error() const {
  if (!writing_stopped()) return std::nullopt;
  std::lock_guard<std::mutex> lock(error_mutex_);
  return write_error_;
}

void SessionRecorder::discard_rows(File& f) {
  if (f.lost_rows) f.lost_rows->fetch_add(f.buffered_rows, std::memory_order_relaxed);
  f.buffer.clear();
  f.buffered_rows = 0;
}

bool SessionRecorder::write_rows(File& f) {
  if (!f.sink) return true;
  if (writing_stopped()) {
    discard_rows(f);
    return false;
  }
  if (f.buffer.empty()) return true;
  if (const std::optional<std::string> error = f.sink->append(f.buffer)) {
    // Part of the block may have been written: cut the file back to its last complete row.
    std::string why = f.path + ": cannot write: " + *error;
    if (const std::optional<std::string> cut = f.sink->truncate(f.written_bytes)) {
      why += " (and it could not be cut back to its last complete row: " + *cut + ")";
    }
    stop_writing(std::move(why));
    discard_rows(f);
    return false;
  }
  f.written_bytes += f.buffer.size();
  f.written_rows->fetch_add(f.buffered_rows, std::memory_order_relaxed);
  f.buffer.clear();
  f.buffered_rows = 0;
  return true;
}

void SessionRecorder::set_truth(TruthFunction truth) {
  std::lock_guard<std::mutex> lock(truth_mutex_);
  truth_ = std::move(truth);
  open(truth_file_, dir_ / kSessionTruth, truth_csv_header(), n_truth_, nullptr);
}

std::unique_ptr<vision::FrameSource> SessionRecorder::record_frames(
    std::unique_ptr<vision::FrameSource> source) {
  enable_frames();
  return std::make_unique<FrameRecorder>(*this, std::move(source));
}

void SessionRecorder::add_frame(const vision::Frame& frame) {
  std::lock_guard<std::mutex> lock(frame_mutex_);
  if (!frames_enabled_ || frame_stop_) return;
  if (frame_queue_.size() >= params_.frame_queue || writing_stopped()) {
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
  open(times_file_, dir_ / kSessionFrames / "times.csv", "name,t_s", n_frames_, &drop_frames_);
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
bool drain_into(protocol::SpscQueue<Record>& queue, std::string& buffer, uint64_t& rows,
                Append append) {
  Record record;
  bool any = false;
  while (queue.try_pop(record)) {
    any = true;
    append(buffer, record);
    ++rows;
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
    if (imu_file_.buffered_rows++ == 0) imu_buffered_first_ns_ = imu.host_time_ns;
    imu_buffered_last_ns_ = imu.host_time_ns;
    if (truth_file_.sink && truth_) {
      append_truth_row(truth_file_.buffer, truth_(imu.host_time_ns));
      ++truth_file_.buffered_rows;
    }
  }
  any =
      drain_into(force_q_, force_file_.buffer, force_file_.buffered_rows, append_force_row) || any;
  any = drain_into(detection_q_, detection_file_.buffer, detection_file_.buffered_rows,
                   [this](std::string& out, const DetectionRecord& d) {
                     append_detection_row(out, d);
                     if (d.observation.ok) ++detected_buffered_;
                   }) ||
        any;
  any = drain_into(link_q_, link_file_.buffer, link_file_.buffered_rows, append_link_row) || any;
  any = drain_into(pose_q_, pose_file_.buffer, pose_file_.buffered_rows, append_pose_row) || any;
  for (const File* f :
       {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_, &truth_file_}) {
    if (f->buffer.size() >= kWriteBlockBytes) {
      write_csvs();
      break;
    }
  }
  return any;
}

// All the CSVs at once, imu.csv last: an error anywhere stops the rest, and the events past the
// last IMU row written are ones a replay does not reach, so the files agree wherever they end.
void SessionRecorder::write_csvs() {
  const uint64_t detected = detected_buffered_;
  detected_buffered_ = 0;
  write_rows(force_file_);
  if (write_rows(detection_file_)) n_detected_.fetch_add(detected, std::memory_order_relaxed);
  write_rows(link_file_);
  write_rows(pose_file_);
  write_rows(truth_file_);
  const bool first = n_imu_.load(std::memory_order_relaxed) == 0;
  const bool any_imu = imu_file_.buffered_rows > 0;
  if (write_rows(imu_file_) && any_imu) {
    if (first) first_ns_.store(imu_buffered_first_ns_, std::memory_order_relaxed);
    last_ns_.store(imu_buffered_last_ns_, std::memory_order_relaxed);
  }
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
  write_csvs();
}

bool SessionRecorder::write_png(const std::filesystem::path& path, const vision::Frame& frame) {
  try {
    if (!cv::imencode(".png", frame.image, png_,
                      {cv::IMWRITE_PNG_COMPRESSION, params_.png_compression})) {
      return false;  // an image PNG cannot hold: this frame only
    }
  } catch (const cv::Exception&) {
    return false;
  }
  std::optional<std::string> error;
  try {
    std::unique_ptr<RecordingFile> file = storage_->create(path);
    error = file->append(std::string_view(reinterpret_cast<const char*>(png_.data()), png_.size()));
    if (const std::optional<std::string> closed = file->close(); !error) error = closed;
  } catch (const SessionFormatError& e) {
    stop_writing(e.what());
    return false;
  }
  if (!error) return true;
  std::error_code ec;
  std::filesystem::remove(path, ec);  // no cut image that looks like a frame
  stop_writing(path.string() + ": cannot write: " + *error);
  return false;
}

void SessionRecorder::save_frame(const vision::Frame& frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%08" PRIu64 ".png", frame.index);
  const std::filesystem::path path = dir_ / kSessionFrames / name;
  if (writing_stopped() || !write_png(path, frame)) {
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
  ++times_file_.buffered_rows;
  if (!write_rows(times_file_)) {
    std::error_code ec;
    std::filesystem::remove(path, ec);  // a frame times.csv does not list is no frame
  }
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

void SessionRecorder::close_files() {
  for (File* f : {&imu_file_, &force_file_, &detection_file_, &pose_file_, &link_file_,
                  &truth_file_, &times_file_}) {
    if (!f->sink) continue;
    if (const std::optional<std::string> error = f->sink->close()) {
      stop_writing(f->path + ": cannot write: " + *error);
    }
    f->sink.reset();
  }
}

void SessionRecorder::fill_counts() {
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
  close_files();
  fill_counts();
  std::string error = write_error().value_or("");
  info_.incomplete = error.empty() ? "" : "stopped by a write error: " + error;
  std::error_code ec;
  std::filesystem::remove(dir_ / kSpaceReserve, ec);  // room for session.json on a full disk
  try {
    write_session_json(dir_, info_);
  } catch (const SessionFormatError& e) {
    throw SessionFormatError(error.empty() ? std::string(e.what()) : error + "; " + e.what());
  }
  if (!error.empty()) {
    throw SessionFormatError(error +
                             "; the recording stopped there (session.json counts what the "
                             "files hold)");
  }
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
