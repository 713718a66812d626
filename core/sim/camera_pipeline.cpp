// The webcam's image pipeline (camera_pipeline.hpp).
#include "core/sim/camera_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/sim/rng.hpp"

namespace cubexr::sim {
namespace {

// Linear buckets of the exact quantiser (see CameraPipeline's constructor).
constexpr int kBuckets = 1 << 16;

// IEC 61966-2-1 (sRGB): the linear toe and the power segment meet at these points.
constexpr double kSrgbLinearToe = 0.0031308;
constexpr double kSrgbEncodedToe = 0.04045;

void require_pipeline(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("CameraPipeline: " + what);
}

void check_radiance(const cv::Mat& radiance) {
  require_pipeline(!radiance.empty() && radiance.type() == CV_32FC1,
          "radiance must be a non-empty CV_32FC1 image");
}

}  // namespace

ToneCurve ToneCurve::power(double gamma) {
  if (!(gamma > 0) || !std::isfinite(gamma)) {
    throw std::invalid_argument("ToneCurve: gamma " + std::to_string(gamma) + ": expected > 0");
  }
  if (gamma == 1.0) return linear();
  return {Kind::kGamma, gamma};
}

ToneCurve ToneCurve::parse(const std::string& name) {
  if (name == "linear") return linear();
  if (name == "srgb") return srgb();
  const std::string prefix = "gamma:";
  if (name.rfind(prefix, 0) == 0) {
    try {
      size_t used = 0;
      const double g = std::stod(name.substr(prefix.size()), &used);
      if (used == name.size() - prefix.size()) return power(g);
    } catch (const std::logic_error&) {
    }
  }
  throw std::invalid_argument("tone curve '" + name + "': expected linear, srgb or gamma:G");
}

std::string ToneCurve::name() const {
  switch (kind) {
    case Kind::kLinear: return "linear";
    case Kind::kSrgb: return "srgb";
    case Kind::kGamma: break;
  }
  char text[32];
  std::snprintf(text, sizeof text, "gamma:%g", gamma);
  return text;
}

double ToneCurve::encode(double linear) const {
  const double x = std::clamp(linear, 0.0, 1.0);
  switch (kind) {
    case Kind::kLinear: return x;
    case Kind::kGamma: return std::pow(x, 1.0 / gamma);
    case Kind::kSrgb:
      return x <= kSrgbLinearToe ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
  }
  return x;
}

double ToneCurve::decode(double encoded) const {
  const double e = std::clamp(encoded, 0.0, 1.0);
  switch (kind) {
    case Kind::kLinear: return e;
    case Kind::kGamma: return std::pow(e, gamma);
    case Kind::kSrgb: return e <= kSrgbEncodedToe ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
  }
  return e;
}

CameraPipeline::CameraPipeline(CameraPipelineParams params) : params_(std::move(params)) {
  const CameraPipelineParams& p = params_;
  require_pipeline(p.exposure_s >= 0 && std::isfinite(p.exposure_s), "exposure_s must be >= 0");
  require_pipeline(p.reference_exposure_s > 0, "reference_exposure_s must be > 0");
  require_pipeline(p.gain > 0 && std::isfinite(p.gain), "gain must be > 0");
  require_pipeline(p.min_gain > 0 && p.max_gain >= p.min_gain, "expected 0 < min_gain <= max_gain");
  require_pipeline(p.target_mean > 0 && p.target_mean < 1, "target_mean must be in (0, 1)");
  require_pipeline(p.read_noise >= 0, "read_noise must be >= 0");
  require_pipeline(p.shot_noise >= 0, "shot_noise must be >= 0");
  require_pipeline(p.dark_current_per_s >= 0, "dark_current_per_s must be >= 0");
  require_pipeline(p.vignetting >= 0 && p.vignetting < 1, "vignetting must be in [0, 1)");
  require_pipeline(p.sharpen_amount >= 0, "sharpen_amount must be >= 0");
  require_pipeline(p.sharpen_amount == 0 || p.sharpen_radius_px > 0, "sharpen_radius_px must be > 0");
  require_pipeline(p.jpeg_quality >= 0 && p.jpeg_quality <= 100, "jpeg_quality must be in 0..100");
  if (p.tone.kind == ToneCurve::Kind::kGamma) (void)ToneCurve::power(p.tone.gamma);

  // The exact quantiser: output k = round(255 * encode(linear)) starts at the linear threshold
  // decode((k - 0.5) / 255). A table over 2^16 buckets of the linear range gives the output at
  // each bucket's start; the few thresholds inside a bucket are stepped over (no pow per pixel).
  thresholds_.resize(256);
  for (size_t k = 0; k < 255; ++k) {
    thresholds_[k] = static_cast<float>(p.tone.decode((static_cast<double>(k) + 0.5) / 255.0));
  }
  thresholds_[255] = std::numeric_limits<float>::infinity();  // sentinel
  bucket_start_.resize(kBuckets);
  size_t k = 0;
  for (int b = 0; b < kBuckets; ++b) {
    const float start = static_cast<float>(b) / kBuckets;
    while (thresholds_[k] <= start) ++k;
    bucket_start_[static_cast<size_t>(b)] = static_cast<uint8_t>(k);
  }
  if (p.sharpen_amount > 0) {
    encoded_.resize(kBuckets + 1);
    for (int b = 0; b <= kBuckets; ++b) {
      encoded_[static_cast<size_t>(b)] = static_cast<float>(p.tone.encode(static_cast<double>(b) / kBuckets));
    }
  }
}

ExposureSetting CameraPipeline::exposure_for(double mean_radiance) const {
  const CameraPipelineParams& p = params_;
  if (!p.auto_exposure) return {p.exposure_s, p.gain};
  // Signal per unit gain at the exposure limit; the needed gain follows.
  const double limit_scale = p.exposure_s > 0 ? p.exposure_s / p.reference_exposure_s : 1.0;
  const double at_limit = std::max(mean_radiance, 0.0) * limit_scale;
  if (!(at_limit > 0)) return {p.exposure_s, p.max_gain};  // black scene: all the gain there is
  const double gain = p.target_mean / at_limit;
  if (gain >= p.min_gain || p.exposure_s == 0) {
    return {p.exposure_s, std::clamp(gain, p.min_gain, p.max_gain)};
  }
  // Too bright even at the lowest gain: a shorter exposure.
  return {p.exposure_s * gain / p.min_gain, p.min_gain};
}

cv::Mat CameraPipeline::shaded(const cv::Mat& radiance) const {
  if (params_.vignetting <= 0) return radiance;
  cv::Mat out = radiance.clone();
  const double cx = 0.5 * (out.cols - 1), cy = 0.5 * (out.rows - 1);
  const double inv_r2 = 1.0 / (cx * cx + cy * cy + 1e-12);
  for (int y = 0; y < out.rows; ++y) {
    float* row = out.ptr<float>(y);
    const double dy2 = (y - cy) * (y - cy);
    for (int x = 0; x < out.cols; ++x) {
      const double rho2 = ((x - cx) * (x - cx) + dy2) * inv_r2;
      row[x] = static_cast<float>(row[x] * (1.0 - params_.vignetting * rho2));
    }
  }
  return out;
}

ExposureSetting CameraPipeline::meter(const cv::Mat& radiance) const {
  check_radiance(radiance);
  return exposure_for(cv::mean(shaded(radiance))[0]);
}

// Signal and noise in full-scale units: with q the charge at unity gain (radiance x exposure /
// reference) and d the dark charge, the output gain * q has variance gain^2 (read^2 +
// shot^2 (q + d)) = (gain read)^2 + shot^2 gain (signal + gain d). OpenCV's RNG (a fixed
// multiply-with-carry generator and its own normal sampler) is seeded explicitly.
cv::Mat CameraPipeline::expose(const cv::Mat& shaded_radiance, const ExposureSetting& exposure,
                               uint64_t seed) const {
  const CameraPipelineParams& p = params_;
  if (!(exposure.gain > 0) || !(exposure.exposure_s >= 0)) {
    throw std::invalid_argument("CameraPipeline: exposure gain must be > 0 and exposure_s >= 0");
  }
  const double scale =
      (exposure.exposure_s > 0 ? exposure.exposure_s / p.reference_exposure_s : 1.0) *
      exposure.gain;
  cv::Mat signal;
  if (scale == 1.0) {
    signal = shaded_radiance.clone();
  } else {
    shaded_radiance.convertTo(signal, CV_32F, scale);
  }
  const double read = p.read_noise * exposure.gain;
  const double dark = exposure.gain * p.dark_current_per_s * exposure.exposure_s;
  if (read <= 0 && p.shot_noise <= 0) return signal;
  cv::Mat unit_normal(signal.size(), CV_32F);
  cv::RNG rng(mix_seed(seed, 0x5e1u) | 1u);  // cv::RNG replaces a zero state
  rng.fill(unit_normal, cv::RNG::NORMAL, 0.0, 1.0);
  if (p.shot_noise <= 0) {
    cv::scaleAdd(unit_normal, read, signal, signal);
    return signal;
  }
  const double read2 = read * read;
  const double shot2 = p.shot_noise * p.shot_noise * exposure.gain;
  for (int y = 0; y < signal.rows; ++y) {
    float* row = signal.ptr<float>(y);
    const float* n = unit_normal.ptr<float>(y);
    for (int x = 0; x < signal.cols; ++x) {
      const double sigma = std::sqrt(read2 + shot2 * (std::max(0.0f, row[x]) + dark));
      row[x] = static_cast<float>(row[x] + sigma * n[x]);
    }
  }
  return signal;
}

cv::Mat CameraPipeline::encode(const cv::Mat& signal) const {
  const CameraPipelineParams& p = params_;
  cv::Mat out(signal.size(), CV_8UC1);
  if (p.sharpen_amount <= 0) {
    // Exact rounding through the threshold table.
    cv::parallel_for_(cv::Range(0, signal.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const float* in = signal.ptr<float>(y);
        uint8_t* o = out.ptr<uint8_t>(y);
        for (int x = 0; x < signal.cols; ++x) {
          const float v = std::clamp(in[x], 0.0f, 1.0f);
          const int b = std::min(static_cast<int>(v * kBuckets), kBuckets - 1);
          size_t level = bucket_start_[static_cast<size_t>(b)];
          while (thresholds_[level] <= v) ++level;
          o[x] = static_cast<uint8_t>(level);
        }
      }
    });
  } else {
    // The processor sharpens the encoded image (at more than 8 bits), then quantises.
    cv::Mat encoded(signal.size(), CV_32F);
    cv::parallel_for_(cv::Range(0, signal.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const float* in = signal.ptr<float>(y);
        float* e = encoded.ptr<float>(y);
        for (int x = 0; x < signal.cols; ++x) {
          // The curve at kBuckets + 1 points, interpolated: within 0.01 grey levels above the
          // first bucket (the sharpened image is not the exact-rounding path anyway).
          const float v = std::clamp(in[x], 0.0f, 1.0f) * static_cast<float>(kBuckets);
          const int b = std::min(static_cast<int>(v), kBuckets - 1);
          const float f = v - static_cast<float>(b);
          e[x] = encoded_[static_cast<size_t>(b)] +
                 f * (encoded_[static_cast<size_t>(b) + 1] - encoded_[static_cast<size_t>(b)]);
        }
      }
    });
    cv::Mat blurred;
    cv::GaussianBlur(encoded, blurred, cv::Size(0, 0), p.sharpen_radius_px, p.sharpen_radius_px,
                     cv::BORDER_REPLICATE);
    cv::Mat sharpened;
    cv::addWeighted(encoded, 1.0 + p.sharpen_amount, blurred, -p.sharpen_amount, 0.0, sharpened);
    sharpened.convertTo(out, CV_8U, 255.0);  // rounds and saturates
  }
  if (p.jpeg_quality > 0) {
    std::vector<uint8_t> jpeg;
    if (!cv::imencode(".jpg", out, jpeg, {cv::IMWRITE_JPEG_QUALITY, p.jpeg_quality})) {
      throw std::runtime_error("CameraPipeline: JPEG encoding failed");
    }
    out = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  }
  return out;
}

cv::Mat CameraPipeline::process(const cv::Mat& radiance, const ExposureSetting& exposure,
                                uint64_t seed) const {
  check_radiance(radiance);
  return encode(expose(shaded(radiance), exposure, seed));
}

cv::Mat CameraPipeline::process(const cv::Mat& radiance, uint64_t seed) const {
  check_radiance(radiance);
  const cv::Mat lit = shaded(radiance);
  return encode(expose(lit, exposure_for(cv::mean(lit)[0]), seed));
}

}  // namespace cubexr::sim
