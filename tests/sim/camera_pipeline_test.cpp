// The webcam image pipeline: each tone curve's mapping, the exact quantiser, JPEG, sharpening's
// overshoot, gain noise, auto exposure, vignetting, seeding and the parameter checks.
#include "core/sim/camera_pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>

namespace cubexr::sim {
namespace {

cv::Mat uniform(double radiance, int width = 64, int height = 48) {
  return cv::Mat(height, width, CV_32F, cv::Scalar(radiance));
}

// Radiance 0.1 left of column `edge`, 0.8 from it on.
cv::Mat step(int edge = 32) {
  cv::Mat m = uniform(0.1);
  m.colRange(edge, m.cols).setTo(0.8);
  return m;
}

CameraPipelineParams quiet() {
  CameraPipelineParams p;
  p.read_noise = 0;
  p.shot_noise = 0;
  return p;
}

double stddev(const cv::Mat& image) {
  cv::Scalar mean, sd;
  cv::meanStdDev(image, mean, sd);
  return sd[0];
}

TEST(ToneCurve, MapsAsDefined) {
  const ToneCurve lin = ToneCurve::linear(), g22 = ToneCurve::power(2.2), srgb = ToneCurve::srgb();
  for (double x : {0.0, 0.001, 0.01, 0.2, 0.5, 1.0}) {
    EXPECT_DOUBLE_EQ(lin.encode(x), x);
    EXPECT_NEAR(g22.encode(x), std::pow(x, 1 / 2.2), 1e-12);
    for (const ToneCurve& c : {lin, g22, srgb}) EXPECT_NEAR(c.decode(c.encode(x)), x, 1e-9);
  }
  // IEC 61966-2-1: the toe's end and mid grey.
  EXPECT_NEAR(srgb.encode(0.0031308), 0.04045, 1e-5);
  EXPECT_NEAR(srgb.encode(0.001), 0.01292, 1e-9);
  EXPECT_NEAR(srgb.encode(0.5), 0.735357, 1e-5);
  EXPECT_NEAR(srgb.encode(0.18), 0.461356, 1e-5);
  // sRGB lies between gamma 2.2 and linear in the shadows (its linear toe), close to 2.2 above.
  EXPECT_GT(srgb.encode(0.002), lin.encode(0.002));
  EXPECT_LT(srgb.encode(0.002), g22.encode(0.002));
  EXPECT_NEAR(srgb.encode(0.3), g22.encode(0.3), 0.02);
  // Clamped outside [0, 1].
  EXPECT_DOUBLE_EQ(srgb.encode(1.5), 1.0);
  EXPECT_DOUBLE_EQ(g22.encode(-0.2), 0.0);
}

TEST(ToneCurve, ParsesItsNames) {
  for (const char* name : {"linear", "srgb", "gamma:2.2", "gamma:1.8"}) {
    EXPECT_EQ(ToneCurve::parse(name).name(), name);
  }
  EXPECT_EQ(ToneCurve::parse("gamma:1").kind, ToneCurve::Kind::kLinear);
  for (const char* bad : {"", "sRGB", "gamma", "gamma:", "gamma:0", "gamma:-1", "gamma:2x"}) {
    EXPECT_THROW(ToneCurve::parse(bad), std::invalid_argument) << bad;
  }
}

TEST(CameraPipeline, QuantisesEachToneCurveExactly) {
  for (const ToneCurve& curve : {ToneCurve::linear(), ToneCurve::power(2.2), ToneCurve::srgb()}) {
    CameraPipelineParams p = quiet();
    p.tone = curve;
    const CameraPipeline pipeline(p);
    // (Levels away from a rounding tie: 0.9 * 255 = 229.5 exactly.)
    for (double level : {0.0, 0.002, 0.05, 0.2, 0.5, 0.91, 1.0}) {
      const float stored = static_cast<float>(level);
      const cv::Mat out = pipeline.process(uniform(level), 1);
      ASSERT_EQ(out.type(), CV_8UC1);
      EXPECT_EQ(out.at<uchar>(10, 10), std::lround(255 * curve.encode(stored)))
          << curve.name() << " " << level;
    }
  }
}

TEST(CameraPipeline, JpegChangesTheImageMoreAtLowQuality) {
  // A textured scene: a checkerboard of 3-px cells (the 8x8 blocks must approximate it).
  cv::Mat scene = uniform(0.1, 96, 96);
  for (int y = 0; y < scene.rows; ++y) {
    for (int x = 0; x < scene.cols; ++x) {
      if (((x / 3) + (y / 3)) % 2 == 0) scene.at<float>(y, x) = 0.7f;
    }
  }
  CameraPipelineParams p = quiet();
  const cv::Mat plain = CameraPipeline(p).process(scene, 1);
  const auto error_at = [&](int quality) {
    CameraPipelineParams q = p;
    q.jpeg_quality = quality;
    const cv::Mat out = CameraPipeline(q).process(scene, 1);
    EXPECT_EQ(out.size(), plain.size());
    EXPECT_EQ(out.type(), CV_8UC1);
    return cv::norm(out, plain, cv::NORM_L2) / std::sqrt(static_cast<double>(plain.total()));
  };
  const double q30 = error_at(30), q80 = error_at(80), q100 = error_at(100);
  EXPECT_GT(q80, 1.0);  // JPEG 80 alters it, by more than a grey level RMS
  EXPECT_GT(q30, 1.5 * q80);
  EXPECT_LT(q100, q80);
}

TEST(CameraPipeline, SharpeningOvershootsAnEdge) {
  CameraPipelineParams p = quiet();
  p.tone = ToneCurve::srgb();
  const cv::Mat soft = CameraPipeline(p).process(step(), 1);
  p.sharpen_amount = 0.8;
  p.sharpen_radius_px = 1.5;
  const cv::Mat sharp = CameraPipeline(p).process(step(), 1);
  const int row = 20;
  const uchar dark = soft.at<uchar>(row, 5), bright = soft.at<uchar>(row, 60);
  // Far from the edge nothing changes...
  EXPECT_EQ(sharp.at<uchar>(row, 5), dark);
  EXPECT_EQ(sharp.at<uchar>(row, 60), bright);
  // ...next to it, a halo above the bright level and a dip below the dark one.
  double peak = 0, trough = 255;
  for (int x = 26; x < 38; ++x) {
    peak = std::max(peak, static_cast<double>(sharp.at<uchar>(row, x)));
    trough = std::min(trough, static_cast<double>(sharp.at<uchar>(row, x)));
  }
  EXPECT_GT(peak, bright + 8.0);
  EXPECT_LT(trough, dark - 8.0);
  // The plain image has no overshoot.
  for (int x = 0; x < soft.cols; ++x) {
    EXPECT_GE(soft.at<uchar>(row, x), dark);
    EXPECT_LE(soft.at<uchar>(row, x), bright);
  }
}

TEST(CameraPipeline, MoreGainMeansMoreNoise) {
  CameraPipelineParams p;
  p.read_noise = 1.0 / 255.0;
  p.shot_noise = 0.013;
  p.tone = ToneCurve::linear();
  p.reference_exposure_s = 0.010;
  const CameraPipeline pipeline(p);
  const cv::Mat scene = uniform(0.2, 160, 120);
  // The same brightness from 10 ms at gain 1 and from 2 ms at gain 5.
  const cv::Mat long_exposure = pipeline.process(scene, {0.010, 1.0}, 3);
  const cv::Mat short_exposure = pipeline.process(scene, {0.002, 5.0}, 3);
  EXPECT_NEAR(cv::mean(long_exposure)[0], cv::mean(short_exposure)[0], 1.0);
  const double sd_long = stddev(long_exposure), sd_short = stddev(short_exposure);
  // Expected: sqrt((g read)^2 + shot^2 g s) -> 1.71 and 4.9 grey levels.
  EXPECT_NEAR(sd_long, 255 * std::sqrt(std::pow(1.0 / 255, 2) + 0.013 * 0.013 * 0.2), 0.2);
  EXPECT_NEAR(sd_short, 255 * std::sqrt(std::pow(5.0 / 255, 2) + 0.013 * 0.013 * 5 * 0.2), 0.4);
  EXPECT_GT(sd_short, 2.0 * sd_long);
  // Dark current adds its shot noise, not its level (the black level is subtracted).
  CameraPipelineParams dark = p;
  dark.dark_current_per_s = 50.0;  // 0.5 of full scale in 10 ms
  const cv::Mat with_dark = CameraPipeline(dark).process(scene, {0.010, 1.0}, 3);
  EXPECT_NEAR(cv::mean(with_dark)[0], cv::mean(long_exposure)[0], 0.5);
  EXPECT_GT(stddev(with_dark), 1.2 * sd_long);
}

TEST(CameraPipeline, AutoExposureReachesItsTargetWithinItsLimits) {
  CameraPipelineParams p = quiet();
  p.auto_exposure = true;
  p.exposure_s = 0.010;
  p.reference_exposure_s = 0.020;
  p.target_mean = 0.25;
  // A dim scene: the exposure at its limit, the gain makes up the rest.
  ExposureSetting e = CameraPipeline(p).exposure_for(0.2);
  EXPECT_DOUBLE_EQ(e.exposure_s, 0.010);
  EXPECT_NEAR(e.gain, 0.25 / (0.2 * 0.5), 1e-12);
  // A shorter exposure limit: proportionally more gain (part 5's trade).
  p.exposure_s = 0.002;
  const ExposureSetting short_e = CameraPipeline(p).exposure_for(0.2);
  EXPECT_DOUBLE_EQ(short_e.exposure_s, 0.002);
  EXPECT_NEAR(short_e.gain, 5 * e.gain, 1e-9);
  // Too dark even at the maximum gain: clamped.
  EXPECT_DOUBLE_EQ(CameraPipeline(p).exposure_for(0.001).gain, p.max_gain);
  EXPECT_DOUBLE_EQ(CameraPipeline(p).exposure_for(0.0).gain, p.max_gain);
  // Too bright at the minimum gain: a shorter exposure instead.
  p.exposure_s = 0.010;
  e = CameraPipeline(p).exposure_for(2.0);
  EXPECT_DOUBLE_EQ(e.gain, p.min_gain);
  EXPECT_NEAR(e.exposure_s * 2.0 / p.reference_exposure_s, p.target_mean, 1e-12);
  // process() meters the image itself: its mean is the target.
  const cv::Mat out = CameraPipeline([&] {
                        CameraPipelineParams q = p;
                        q.tone = ToneCurve::linear();
                        return q;
                      }())
                          .process(uniform(0.1), 1);
  EXPECT_NEAR(cv::mean(out)[0], 255 * 0.25, 0.6);
  // Manual: as set, whatever the scene.
  p.auto_exposure = false;
  p.gain = 3.0;
  e = CameraPipeline(p).exposure_for(0.5);
  EXPECT_DOUBLE_EQ(e.gain, 3.0);
  EXPECT_DOUBLE_EQ(e.exposure_s, 0.010);
}

TEST(CameraPipeline, VignettingDarkensTheCorners) {
  CameraPipelineParams p = quiet();
  p.tone = ToneCurve::linear();
  p.vignetting = 0.3;
  const cv::Mat out = CameraPipeline(p).process(uniform(0.8, 101, 81), 1);
  const double centre = out.at<uchar>(40, 50);
  EXPECT_NEAR(centre, 255 * 0.8, 0.6);
  for (const cv::Point corner : {cv::Point(0, 0), cv::Point(100, 0), cv::Point(0, 80), cv::Point(100, 80)}) {
    EXPECT_NEAR(out.at<uchar>(corner), 255 * 0.8 * 0.7, 0.6);
  }
  // Half way to a corner: 1 - 0.3 / 4.
  EXPECT_NEAR(out.at<uchar>(20, 25), 255 * 0.8 * (1 - 0.3 * 0.25), 0.6);
}

TEST(CameraPipeline, NoiseIsSeeded) {
  CameraPipelineParams p;
  p.shot_noise = 0.02;
  const CameraPipeline pipeline(p);
  const cv::Mat a = pipeline.process(uniform(0.3), 5);
  EXPECT_EQ(cv::norm(a, pipeline.process(uniform(0.3), 5), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, pipeline.process(uniform(0.3), 6), cv::NORM_INF), 0.0);
}

TEST(CameraPipeline, RefusesBadParameters) {
  const auto refused = [](auto change) {
    CameraPipelineParams p;
    change(p);
    try {
      CameraPipeline{p};
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.gain = 0; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.exposure_s = -1; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.max_gain = 0.5; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.target_mean = 1.0; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.read_noise = -0.1; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.vignetting = 1.0; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.sharpen_amount = -1; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) {
    p.sharpen_amount = 1;
    p.sharpen_radius_px = 0;
  }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.jpeg_quality = 101; }));
  EXPECT_TRUE(refused([](CameraPipelineParams& p) { p.tone = {ToneCurve::Kind::kGamma, 0.0}; }));
  EXPECT_FALSE(refused([](CameraPipelineParams&) {}));
  const CameraPipeline pipeline{CameraPipelineParams{}};
  EXPECT_THROW(pipeline.process(cv::Mat(4, 4, CV_8U, cv::Scalar(1)), 1), std::invalid_argument);
  EXPECT_THROW(pipeline.process(cv::Mat(), 1), std::invalid_argument);
  EXPECT_THROW(pipeline.process(uniform(0.1), {0.01, 0.0}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim
