// The webcam's image pipeline: from the scene's linear radiance (what the renderer computes, float)
// to the 8-bit image a camera delivers. In the order a sensor and its image processor apply them:
//
//   1. lens shading (vignetting): radiance falls off towards the corners, before the sensor, so
//      the corners are darker and relatively noisier;
//   2. exposure and gain: signal = radiance * (exposure / reference exposure) * gain, with shot
//      noise (Poisson on the collected charge: its std grows with sqrt(gain * signal)), read noise
//      (before the amplifier: its std grows with the gain) and optionally dark current; auto
//      exposure picks the longest exposure up to its limit and the gain that reach a target mean
//      brightness, as an indoor (light-starved) webcam does, so a short exposure means more gain
//      and more noise;
//   3. clipping at full scale, then the tone curve (linear, gamma, sRGB);
//   4. sharpening: an unsharp mask on the encoded image, as webcams apply it (it overshoots edges);
//   5. 8-bit quantisation and a JPEG round trip (cv::imencode / cv::imdecode).
//
// Radiance units: 1.0 fills the sensor's full scale at the reference exposure and unity gain.
// An exposure of 0 (an instantaneous shutter, the ideal renderer's) counts as the reference.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace cubexr::sim {

// The camera's transfer from linear light (0..1) to the encoded value (0..1).
struct ToneCurve {
  enum class Kind { kLinear, kGamma, kSrgb };
  Kind kind = Kind::kSrgb;
  double gamma = 2.2;  // kGamma only: encoded = linear^(1 / gamma)

  static ToneCurve linear() { return {Kind::kLinear, 1.0}; }
  static ToneCurve srgb() { return {Kind::kSrgb, 2.4}; }
  // A pure power law; gamma 1 is the linear curve. Throws std::invalid_argument for gamma <= 0.
  static ToneCurve power(double gamma);
  // "linear", "srgb" or "gamma:G" (e.g. "gamma:2.2"); throws std::invalid_argument otherwise.
  static ToneCurve parse(const std::string& name);
  std::string name() const;  // the inverse of parse

  // linear -> encoded and back, both on [0, 1] (clamped). sRGB: IEC 61966-2-1's piecewise curve
  // (a linear toe below 0.0031308, then 1.055 x^(1/2.4) - 0.055).
  double encode(double linear) const;
  double decode(double encoded) const;
};

// What auto exposure decided, or the manual setting.
struct ExposureSetting {
  double exposure_s = 0.0;  // 0: an instantaneous shutter at the reference brightness
  double gain = 1.0;        // analogue gain, 1 = unity
};

struct CameraPipelineParams {
  // --- exposure and gain
  bool auto_exposure = false;
  // Manual: the shutter time. Auto: its upper limit (webcams cap it near the frame time or
  // below; indoors they sit at the cap and raise the gain).
  double exposure_s = 0.0;
  double gain = 1.0;                   // manual gain; auto: chosen in [min_gain, max_gain]
  double min_gain = 1.0, max_gain = 16.0;
  // Auto exposure's target: the mean signal (linear, 0..1) over the image after exposure and gain.
  double target_mean = 0.25;
  double reference_exposure_s = 0.010;  // radiance 1 fills full scale at this exposure, gain 1

  // --- sensor noise, at unity gain, in full-scale units (linear)
  double read_noise = 2.0 / 255.0;  // std, before the amplifier (so x gain)
  double shot_noise = 0.0;          // std = shot_noise * sqrt(gain * signal); 1/sqrt(full well e-)
  double dark_current_per_s = 0.0;  // dark signal per second (mean removed: only its shot noise)

  // --- optics and processing
  // Lens shading: radiance x (1 - vignetting * rho^2), rho the distance from the image centre
  // over the half-diagonal (so the corners get 1 - vignetting). 0: none.
  double vignetting = 0.0;
  ToneCurve tone = ToneCurve::power(2.2);
  // Unsharp mask on the encoded image: out = in + amount * (in - GaussianBlur(in, sigma = radius)).
  double sharpen_amount = 0.0;
  double sharpen_radius_px = 1.5;
  int jpeg_quality = 0;  // 1..100: a JPEG round trip at that quality; 0: none
};

class CameraPipeline {
 public:
  // Throws std::invalid_argument naming the bad parameter.
  explicit CameraPipeline(CameraPipelineParams params);

  // The exposure for a scene of this mean radiance (radiance units above, as the camera's metering
  // sees it). Manual: the set exposure and gain. Auto: the longest exposure up to exposure_s with
  // the gain (within [min_gain, max_gain]) that reaches target_mean; a scene too bright even at
  // min_gain gets a shorter exposure. exposure_s 0 (no limit given): only the gain is chosen.
  ExposureSetting exposure_for(double mean_radiance) const;
  // exposure_for the mean of `radiance` (CV_32FC1) as the sensor sees it (after lens shading).
  ExposureSetting meter(const cv::Mat& radiance) const;

  // The camera's 8-bit image (CV_8UC1) of `radiance` (CV_32FC1, linear) exposed as `exposure`
  // (see exposure_for). The noise is seeded: the same seed gives the same image.
  cv::Mat process(const cv::Mat& radiance, const ExposureSetting& exposure, uint64_t seed) const;
  // The same with the exposure chosen from the image's own mean radiance (a converged auto
  // exposure; manual: the set one). Vignetting is applied before metering, as a camera sees it.
  cv::Mat process(const cv::Mat& radiance, uint64_t seed) const;

  const CameraPipelineParams& params() const { return params_; }

 private:
  cv::Mat shaded(const cv::Mat& radiance) const;  // radiance x lens shading
  cv::Mat expose(const cv::Mat& shaded_radiance, const ExposureSetting& exposure,
                 uint64_t seed) const;  // -> linear signal with noise (float)
  cv::Mat encode(const cv::Mat& signal) const;  // tone curve, sharpening, 8 bits, JPEG

  CameraPipelineParams params_;
  std::vector<float> thresholds_;  // thresholds_[k]: lowest linear signal giving output k + 1
  std::vector<uint8_t> bucket_start_;  // output at the start of each of 2^16 linear buckets
  std::vector<float> encoded_;  // with sharpening: the tone curve at each bucket's start and 1
};

}  // namespace cubexr::sim
