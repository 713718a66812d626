#include "tools/studio/studio_app.hpp"

#include <chrono>
#include <ctime>
#include <stdexcept>

#include "core/force/fsr_divider.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::tools::studio {
namespace {

std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%d-%H%M%S", &tm);
  return text;
}

// The camera frames to the recording's frames/.
class RecorderFrames final : public FrameSink {
 public:
  explicit RecorderFrames(tracker::SessionRecorder& recorder) : recorder_(recorder) {}
  void add_frame(const vision::Frame& frame) override { recorder_.add_frame(frame); }

 private:
  tracker::SessionRecorder& recorder_;
};

// The raw samples to the calibration in progress.
class GuideSink final : public StudioState::RawSink {
 public:
  explicit GuideSink(CalibrationGuide* guide) : guide_(guide) {}
  void imu(const protocol::ImuSample& raw) override {
    if (guide_ != nullptr && !guide_->finished()) guide_->add_imu(raw);
  }
  void force(const protocol::ForceSample& sample) override {
    if (guide_ != nullptr && !guide_->finished()) guide_->add_force(sample);
  }

 private:
  CalibrationGuide* guide_;
};

}  // namespace

StudioApp::StudioApp(const StudioAppParams& params)
    : params_(params),
      mode_(params.mode),
      model_(vision::load_cube_model(params.cube_path)),
      state_(model_) {
  std::unique_ptr<vision::FrameSource> frames;
  protocol::DeviceClientParams device;
  if (params.simulate) {
    SimRigParams sp = *params.simulate;
    sp.camera_params.cube_path = params.cube_path;
    rig_ = std::make_unique<SimRig>(sp);
    device.device = rig_->endpoint();
    source_ = "simulated cube " + rig_->device_id_string() + " at " + rig_->endpoint() +
              " (motion " + sp.motion + ", grip " + sp.grip + ")";
    if (sp.camera) {
      intrinsics_ = vision::load_intrinsics(sp.camera_params.intrinsics_path);
      frames = vision::open_frame_source(rig_->camera_url());
      source_ += ", camera " + rig_->camera_url();
    }
    const SimRig* rig = rig_.get();
    state_.set_truth([rig](int64_t t_ns) {
      Truth t;
      t.T_Wsim_B = rig->T_W_B(t_ns);
      t.T_C_B = rig->T_C_W() * t.T_Wsim_B;
      t.grip_force_n = rig->grip_force_n(t_ns);
      return t;
    });
  } else {
    device.device = params.device;
    source_ = params.device.empty() ? "the first free cube" : "cube " + params.device;
    if (!params.camera.empty()) {
      if (params.intrinsics_path.empty()) {
        throw std::invalid_argument("--camera needs --intrinsics CAM.yaml");
      }
      intrinsics_ = vision::load_intrinsics(params.intrinsics_path);
      frames = vision::open_frame_source(params.camera);
      source_ += ", camera " + params.camera;
    }
  }
  tracker::TrackerSetup setup;
  setup.model = model_;
  setup.tap = &feed_;
  if (frames) {
    tracker::DetectorCameraInput::Params camera_params;
    camera_params.observer = &feed_;
    setup.intrinsics = intrinsics_;
    setup.camera = std::make_unique<tracker::DetectorCameraInput>(std::move(frames), model_,
                                                                  *intrinsics_, camera_params);
  }
  tracker_ = std::make_unique<tracker::Tracker>(device, std::move(setup), params.tracker);
  tracker_->start();
}

StudioApp::~StudioApp() {
  if (recorder_) stop_recording();
  calibration_.reset();
  tracker_->stop();
}

void StudioApp::step() {
  GuideSink sink(calibration_.get());
  state_.update(feed_, &sink);
  if (feed_.take_frame(frame_) && camera_calibration_) {
    camera_calibration_->add_frame(frame_.image, 1e-9 * static_cast<double>(frame_.t_exposure_ns));
  }
  if (recorder_) {
    const tracker::RecorderProgress p = recorder_->progress();
    recording_.seconds = p.imu > 1 ? 1e-9 * static_cast<double>(p.last_ns - p.first_ns) : 0.0;
    recording_.imu = p.imu;
    recording_.frames = p.detections;
    recording_.poses = p.poses;
    recording_.dropped = p.dropped;
  }
}

cv::Mat StudioApp::render(int width_px, int height_px) const {
  StudioViewInputs in;
  in.mode = mode_;
  in.state = &state_;
  in.frame = frame_.image.empty() ? nullptr : &frame_;
  in.model = &model_;
  in.intrinsics = intrinsics_ ? &*intrinsics_ : nullptr;
  in.stats = tracker_->stats();
  in.source = source_;
  in.recording = recording_;
  if (calibration_) in.calibration = calibration_->panel();
  if (camera_calibration_) {
    in.calibration = camera_calibration_->panel();
    in.board = &camera_calibration_->last_detection();
  }
  in.width_px = width_px;
  in.height_px = height_px;
  return render_studio(in);
}

bool StudioApp::handle_key(int key) {
  switch (key) {
    case '1':
      set_mode(Mode::kMarker);
      return true;
    case '2':
      set_mode(Mode::kImu);
      return true;
    case '3':
      set_mode(Mode::kFused);
      return true;
    case '4':
      set_mode(Mode::kGrip);
      return true;
    case 'r':
      if (recording()) {
        stop_recording();
      } else {
        start_recording();
      }
      return true;
    case 'a':
      state_.realign_imu_to_camera();
      return true;
    case 'g':
      start_calibration(CalibrationKind::kGyro);
      return true;
    case 'c':
      start_calibration(CalibrationKind::kAccel);
      return true;
    case 'm':
      start_calibration(CalibrationKind::kMag);
      return true;
    case 'f':
      start_calibration(CalibrationKind::kForce);
      return true;
    case 'i':
      start_camera_calibration();
      return true;
    case ' ':
      if (calibration_) calibration_->confirm();
      if (camera_calibration_) camera_calibration_->calibrate_now();
      return calibration_ != nullptr || camera_calibration_ != nullptr;
    case 'x':
      cancel_calibration();
      return true;
    default:
      return false;
  }
}

std::filesystem::path StudioApp::start_recording() {
  if (recorder_) return recorder_->dir();
  std::filesystem::path dir = params_.record_root / ("studio-" + utc_stamp());
  for (int n = 2; std::filesystem::exists(dir); ++n) {
    dir = params_.record_root / ("studio-" + utc_stamp() + "-" + std::to_string(n));
  }
  tracker::SessionInfo info;
  info.source = rig_ ? "simulation" : "device";
  info.tracker = params_.tracker;
  info.has_camera = intrinsics_.has_value();
  info.camera_source = rig_ ? (rig_->camera_url().empty() ? "" : "synthetic") : params_.camera;
  info.intrinsics = intrinsics_;
  info.model = model_;
  if (rig_) {
    tracker::SessionSimulation s;
    s.motion = params_.simulate->motion;
    s.seed = params_.simulate->seed;
    s.grip = params_.simulate->grip;
    s.T_C_W = rig_->T_C_W();
    info.simulation = s;
  }
  try {
    recorder_ = std::make_unique<tracker::SessionRecorder>(dir, info);
    if (intrinsics_) {
      recorder_->enable_frames();
      recorder_frames_ = std::make_unique<RecorderFrames>(*recorder_);
    }
  } catch (const std::exception& e) {
    recording_.last_message = std::string("cannot record: ") + e.what();
    return {};
  }
  if (rig_) {
    const SimRig* rig = rig_.get();
    recorder_->set_truth([rig](int64_t t_ns) {
      tracker::TruthRecord r;
      r.t_ns = t_ns;
      r.T_W_B = rig->T_W_B(t_ns);
      r.T_C_B = rig->T_C_W() * r.T_W_B;
      for (int c = 0; c < 3; ++c) {
        r.channel_force_n[static_cast<size_t>(c)] = rig->channel_force_n(t_ns, c);
        r.grip_force_n += r.channel_force_n[static_cast<size_t>(c)];
      }
      return r;
    });
  }
  feed_.attach(recorder_.get(), recorder_frames_.get());
  recording_ = RecordingStatus{};
  recording_.active = true;
  recording_.dir = dir.string();
  return dir;
}

void StudioApp::stop_recording() {
  if (!recorder_) return;
  feed_.detach();
  try {
    const tracker::SessionInfo& written = recorder_->finish();
    char text[320];
    std::snprintf(text, sizeof text, "saved %s: %.1f s, %llu IMU samples, %llu frames, %llu poses",
                  recorder_->dir().c_str(), written.duration_s,
                  static_cast<unsigned long long>(written.counts.imu),
                  static_cast<unsigned long long>(written.counts.frames),
                  static_cast<unsigned long long>(written.counts.poses));
    recording_.last_message = text;
  } catch (const std::exception& e) {
    recording_.last_message = std::string("recording failed: ") + e.what();
  }
  recording_.active = false;
  recorder_frames_.reset();
  recorder_.reset();
}

void StudioApp::start_calibration(CalibrationKind kind) {
  protocol::DeviceInfo info;
  std::optional<imu::ImuCalibration> calibration;
  CalibrationGuideParams p;
  if (feed_.device(info, calibration)) {
    p.device_id = info.id;
    p.divider = force::divider_params_from_hello(info.hello.supply_mv, info.hello.divider_ohm);
  }
  if (p.device_id.empty()) {
    recording_.last_message = std::string(calibration_name(kind)) +
                              " calibration: the device is not known yet (no hello received)";
    return;
  }
  camera_calibration_.reset();
  calibration_ = std::make_unique<CalibrationGuide>(kind, p);
}

void StudioApp::start_camera_calibration() {
  if (!intrinsics_) {
    recording_.last_message = "camera calibration: there is no camera (--camera)";
    return;
  }
  CameraCalibrationGuideParams p;
  p.board = params_.board;
  p.out = params_.record_root / ("camera-" + utc_stamp() + ".yaml");
  try {
    calibration_.reset();
    camera_calibration_ = std::make_unique<CameraCalibrationGuide>(p);
  } catch (const std::exception& e) {
    recording_.last_message = std::string("camera calibration: ") + e.what();
  }
}

void StudioApp::cancel_calibration() {
  calibration_.reset();
  camera_calibration_.reset();
}

}  // namespace cubexr::tools::studio
