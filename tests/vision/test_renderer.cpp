// The synthetic camera: geometry (0.1 mm per pixel, the square in view), determinism,
// sub-window identity, and the sensor's noise statistics against its model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

TEST(Renderer, DefaultSceneFollowsThePaper) {
  const RenderConfig cfg = default_render_config();
  EXPECT_EQ(cfg.camera.image_width, 2048);
  EXPECT_NEAR(cfg.camera.fx_px * 5.5e-3, 16.0, 1e-9);  // 16 mm lens, 5.5 um pixels
  const StageCalibration st = true_stage_calibration(cfg);
  EXPECT_NEAR(mm_per_px(st), 0.100, 0.001);
  // Every LED in view, away from the edge, at the corners of the test square at any angle.
  for (double x : {-75.0, 75.0})
    for (double y : {-75.0, 75.0})
      for (double phi : {-3.14, -1.5, 0.0, 1.5, 3.0})
        for (const auto& p : marker_image_truth(cfg, {x, y, phi})) {
          EXPECT_GT(p.x(), 40);
          EXPECT_GT(p.y(), 40);
          EXPECT_LT(p.x(), 2008);
          EXPECT_LT(p.y(), 2008);
        }
  // LEDs about 1 mm across: a 1/e^2 diameter of 4 sigma of the emitter.
  EXPECT_NEAR(4 * cfg.scene.led_sigma_mm, 1.0, 1e-12);
  EXPECT_NEAR(led_sigma_px(cfg), 2.69, 0.01);
}

TEST(Renderer, SameSeedSameFrameOtherSeedOtherNoise) {
  const RenderConfig cfg = default_render_config();
  const cv::Rect roi(900, 900, 300, 300);
  const cv::Mat a = render_frame(cfg, {1, 2, 0.1}, 7, roi), b = render_frame(cfg, {1, 2, 0.1}, 7, roi);
  const cv::Mat c = render_frame(cfg, {1, 2, 0.1}, 8, roi);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(a != c), 1000);
}

TEST(Renderer, SubWindowIsIdenticalToTheFullFrame) {
  RenderConfig cfg = default_render_config();
  cfg.scene.vignetting = 1;
  cfg.scene.strays.push_back(StrayBlob{1500, 400, 3e5, 7, 2, 0.4});
  const Pose pose{12.5, -40.0, 0.3};
  const cv::Mat full = render_frame(cfg, pose, 4242);
  for (const auto& p : marker_image_truth(cfg, pose)) {
    const cv::Rect roi(int(p.x()) - 40, int(p.y()) - 40, 81, 81);
    const cv::Mat win = render_frame(cfg, pose, 4242, roi);
    EXPECT_EQ(cv::norm(win, full(roi), cv::NORM_INF), 0.0);
  }
  const cv::Rect stray(1450, 350, 100, 100);
  EXPECT_EQ(cv::norm(render_frame(cfg, pose, 4242, stray), full(stray), cv::NORM_INF), 0.0);
  cfg.sensor.bit_depth = 16;
  cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 65535;
  const cv::Rect r(1000, 1000, 64, 64);
  EXPECT_EQ(cv::norm(render_frame(cfg, pose, 5, r), render_frame(cfg, pose, 5)(r), cv::NORM_INF), 0.0);
}

TEST(Renderer, BackgroundNoiseMatchesTheSensorModel) {
  RenderConfig cfg = default_render_config();
  cfg.sensor.bit_depth = 16;
  cfg.sensor.gain_e_per_dn = 0.5;  // fine quantisation: the statistics are the electrons'
  cfg.sensor.black_level_dn = 100;
  cfg.scene.background_e = 400;
  const cv::Mat f = render_frame(cfg, {0, 0, 0}, 3, cv::Rect(0, 0, 256, 256));
  cv::Scalar mean, sd;
  cv::meanStdDev(f, mean, sd);
  // Mean: 400 e- / 0.5 + 100 = 900 DN; sd: sqrt(400 + 8^2) e- / 0.5 = 43.1 DN.
  EXPECT_NEAR(mean[0], 900.0, 0.5);
  EXPECT_NEAR(sd[0], 43.08, 0.5);
  // Full well: a spot far beyond it clips at full_well / gain + black level.
  cfg.scene.led_flux_e = 1e8;
  double mx = 0;
  const auto uv = marker_image_truth(cfg, {0, 0, 0})[0];
  cv::minMaxLoc(render_frame(cfg, {0, 0, 0}, 3, cv::Rect(int(uv.x()) - 5, int(uv.y()) - 5, 11, 11)), nullptr, &mx);
  EXPECT_NEAR(mx, 10000 / 0.5 + 100, 4 * 8 / 0.5);
}

// Frames rendered with consecutive seeds (k, k+1, ...) carry independent noise: the same
// pixel's deviation from its expected level is uncorrelated between frames k and k+1, and its
// temporal variance is the shot + read + quantisation noise of the sensor model. Tests that
// average over frames of seeds k, k+1, ... (repeatability, Cramer-Rao, photon transfer) rely on
// it. A static 16-bit scene at 0.5 e-/DN, so quantisation is negligible; seeds from three bases
// the other tests use. Measured: |r| <= 0.0022, variance / model 0.998-1.007.
TEST(Renderer, ConsecutiveSeedsGiveIndependentNoise) {
  RenderConfig cfg = default_render_config();
  cfg.sensor.bit_depth = 16;
  cfg.sensor.gain_e_per_dn = 0.5;
  cfg.sensor.black_level_dn = 100;
  const Pose pose{0, 0, 0};
  const auto uv = marker_image_truth(cfg, pose)[0];
  const cv::Rect roi(int(uv.x()) - 48, int(uv.y()) - 48, 96, 96);  // a spot and background
  const cv::Mat E = expected_electrons(cfg, pose, roi);
  const double g = cfg.sensor.gain_e_per_dn, rn = cfg.sensor.read_noise_e;
  constexpr int kFrames = 24;
  for (const std::uint64_t base : {1ull, 1000ull, 7000ull}) {
    std::vector<cv::Mat> f;
    for (int k = 0; k < kFrames; ++k) {
      cv::Mat d;
      render_frame(cfg, pose, base + std::uint64_t(k), roi).convertTo(d, CV_64F);
      f.push_back(d);
    }
    double sxy = 0, sxx = 0, syy = 0, var_ratio = 0;
    for (int j = 0; j < roi.height; ++j)
      for (int i = 0; i < roi.width; ++i) {
        const double e = E.at<double>(j, i);
        const double mu_dn = e / g + cfg.sensor.black_level_dn;
        const double var_dn2 = (e + rn * rn) / (g * g) + 1.0 / 12;
        double s = 0, ss = 0;
        for (int k = 0; k < kFrames; ++k) {
          const double x = f[size_t(k)].at<double>(j, i);
          s += x;
          ss += x * x;
          if (k + 1 < kFrames) {
            const double a = x - mu_dn, b = f[size_t(k + 1)].at<double>(j, i) - mu_dn;
            sxy += a * b;
            sxx += a * a;
            syy += b * b;
          }
        }
        var_ratio += (ss - s * s / kFrames) / (kFrames - 1) / var_dn2;
      }
    const double r = sxy / std::sqrt(sxx * syy);
    var_ratio /= roi.area();
    // 96 x 96 px x 23 pairs: the correlation's sd is 0.0014, the variance ratio's 0.0031.
    std::printf("seeds %llu..%llu: lag-1 correlation of a pixel's noise %+.4f, temporal variance / "
                "model %.4f\n", static_cast<unsigned long long>(base),
                static_cast<unsigned long long>(base + kFrames - 1), r, var_ratio);
    EXPECT_LT(std::abs(r), 0.01) << "seeds from " << base;
    EXPECT_NEAR(var_ratio, 1.0, 0.015) << "seeds from " << base;
  }
}

// The same for the LEDs' bright pixels (> 1,000 e-), where the gain's photon transfer reads
// its slope: 100 sets of 64 frames of consecutive seeds (1 + 1000 j + k). Their temporal
// variance against the model averages 1 and scatters from set to set as independent frames
// would (sqrt(2 / 63 / n_px)): frames that shared noise would make it short and widen it.
// Measured (300 sets): mean 0.9995, sd 0.0119 against 0.0111.
TEST(Renderer, ConsecutiveSeedsGiveIndependentNoiseInTheBrightPixels) {
  RenderConfig cfg = default_render_config();
  cfg.sensor.bit_depth = 16;
  cfg.sensor.gain_e_per_dn = 1;
  const double s = led_sigma_px(cfg);
  cfg.scene.led_flux_e = 0.6 * cfg.sensor.full_well_e * 2 * M_PI * s * s;  // peak 60 % of full well
  const Pose pose{0, 0, 0};
  std::vector<cv::Rect> rois;
  std::vector<cv::Mat> E;
  for (const auto& p : marker_image_truth(cfg, pose)) {
    rois.emplace_back(int(p.x()) - 12, int(p.y()) - 12, 25, 25);
    E.push_back(expected_electrons(cfg, pose, rois.back()));
  }
  constexpr int kFrames = 64, kSets = 100;
  const double rn2 = cfg.sensor.read_noise_e * cfg.sensor.read_noise_e;
  double sum = 0, sum2 = 0;
  int n_px = 0;
  for (int set = 0; set < kSets; ++set) {
    double ratio = 0;
    n_px = 0;
    for (size_t w = 0; w < rois.size(); ++w) {
      std::vector<cv::Mat> f;
      for (int k = 0; k < kFrames; ++k) f.push_back(render_frame(cfg, pose, 1 + 1000 * std::uint64_t(set) + std::uint64_t(k), rois[w]));
      for (int j = 0; j < rois[w].height; ++j)
        for (int i = 0; i < rois[w].width; ++i) {
          const double e = E[w].at<double>(j, i);
          if (e < 1000) continue;
          double sm = 0, ss = 0;
          for (const cv::Mat& fr : f) {
            const double x = fr.at<std::uint16_t>(j, i);
            sm += x;
            ss += x * x;
          }
          ratio += (ss - sm * sm / kFrames) / (kFrames - 1) / (e + rn2 + 1.0 / 12);
          ++n_px;
        }
    }
    ratio /= n_px;
    sum += ratio;
    sum2 += ratio * ratio;
  }
  const double mean = sum / kSets, sd = std::sqrt(sum2 / kSets - mean * mean);
  const double sd_independent = std::sqrt(2.0 / (kFrames - 1) / n_px);
  std::printf("bright pixels (%d px), %d sets of %d consecutive seeds: temporal variance / model mean %.4f, "
              "sd %.4f (independent frames: %.4f)\n", n_px, kSets, kFrames, mean, sd, sd_independent);
  EXPECT_NEAR(mean, 1.0, 4 * sd_independent / std::sqrt(double(kSets)));
  EXPECT_LT(sd, 1.35 * sd_independent);
}

TEST(Renderer, NoiseFreeSpotIsCentredOnTheTruth) {
  const RenderConfig cfg = default_render_config();
  const Pose pose{-60, 45, -0.2};
  for (const auto& p : marker_image_truth(cfg, pose)) {
    const cv::Rect roi(int(p.x()) - 20, int(p.y()) - 20, 41, 41);
    const cv::Mat E = expected_electrons(cfg, pose, roi) - cfg.scene.background_e;
    double s = 0, su = 0, sv = 0;
    for (int j = 0; j < E.rows; ++j)
      for (int i = 0; i < E.cols; ++i) {
        const double e = E.at<double>(j, i);
        s += e;
        su += e * (roi.x + i);
        sv += e * (roi.y + j);
      }
    EXPECT_NEAR(s, cfg.scene.led_flux_e, 1e-6 * cfg.scene.led_flux_e);
    EXPECT_NEAR(su / s, p.x(), 1e-9);
    EXPECT_NEAR(sv / s, p.y(), 1e-9);
  }
}

TEST(Renderer, HiddenMarkersAreNotDrawn) {
  RenderConfig cfg = default_render_config();
  cfg.scene.hidden_markers = {1};
  const Pose pose{0, 0, 0};
  const auto uv = marker_image_truth(cfg, pose);
  const cv::Mat E = expected_electrons(cfg, pose, cv::Rect(int(uv[1].x()) - 3, int(uv[1].y()) - 3, 7, 7));
  double mx = 0;
  cv::minMaxLoc(E, nullptr, &mx);
  EXPECT_NEAR(mx, cfg.scene.background_e, 1e-6);
}

}  // namespace
}  // namespace rrr::vision
