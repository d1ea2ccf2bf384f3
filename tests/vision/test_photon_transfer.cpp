// The gain from photon transfer against the renderer's, over gains and bit depths; the stage
// calibration measuring it from its home frames; 12-bit frames through the detector.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rrr/vision/calibration.hpp"
#include "rrr/vision/photon_transfer.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

// The default scene with the LEDs' peak at 60 % of what the sensor holds (full well or full
// scale, whichever comes first), so the line spans background to bright without clipping.
RenderConfig scene(int bits, double gain_e_per_dn) {
  RenderConfig cfg = default_render_config();
  cfg.sensor.bit_depth = bits;
  cfg.sensor.gain_e_per_dn = gain_e_per_dn;
  const double s = led_sigma_px(cfg);
  const double hold_e = std::min(cfg.sensor.full_well_e, gain_e_per_dn * (std::ldexp(1.0, bits) - 1));
  cfg.scene.led_flux_e = std::min(cfg.scene.led_flux_e, 0.6 * hold_e * 2 * M_PI * s * s);
  return cfg;
}

// The three LEDs at home and background around them: 600 x 600 px of the 2048 x 2048 frame.
const cv::Rect kRoi(727, 720, 600, 600);
const Pose kHome{0, 0, 0};

// Frames of seeds seed0, seed0 + 1, ...: independent noise (Renderer.ConsecutiveSeedsGiveIndependentNoise).
std::vector<cv::Mat> static_frames(const RenderConfig& cfg, int n, std::uint64_t seed0) {
  std::vector<cv::Mat> f;
  for (int k = 0; k < n; ++k) f.push_back(render_frame(cfg, kHome, seed0 + std::uint64_t(k), kRoi));
  return f;
}

TEST(PhotonTransfer, GainWithinFivePercentOfTheRenderersOverGainsAndBitDepths) {
  struct Case {
    int bits;
    double gain;
  };
  const Case cases[] = {{16, 0.5}, {16, 1}, {16, 2}, {16, 4}, {12, 0.5}, {12, 1},
                        {12, 2},   {12, 4}, {8, 38},  {8, 20}};
  for (const Case& c : cases) {
    const RenderConfig cfg = scene(c.bits, c.gain);
    // Frames enough for a 1-sigma well inside 5 %. 12 and 16 bits: 1.1-1.4 % from 32 frames
    // (scatter over 20 seed sets; 2 % at 12 bits and 0.5 e-/DN, where full scale holds only
    // 2,047 e-), so 64. 8-bit at 20-38 e-/DN has only the ~70 px per LED whose noise exceeds
    // 1 DN (below it the quantisation bends the line): 3.8-4.7 % from 32 frames, so 256.
    // Every case shares seeds 100, 101, ...: one noise draw, so the errors move together.
    // It sits high (+1.7..+3.6 %): the first 32 frames' bright pixels have a temporal
    // variance 2.7 sigma below the model's (0.970). Over 20 other sets the 16-bit estimate
    // averages -0.29 % (sd 1.25 %), and over 300 sets that variance averages 0.9995.
    const int frames = c.bits == 8 ? 256 : 64;
    const GainEstimate g = estimate_gain_photon_transfer(static_frames(cfg, frames, 100), c.bits);
    ASSERT_TRUE(g.ok) << c.bits << " bits, gain " << c.gain << ": " << g.reason;
    std::printf("%2d bits, gain %5.2f e-/DN: estimate %7.4f (%+5.2f %%, fit sigma %.2f %%), %d px, means %.1f..%.1f DN\n",
                c.bits, c.gain, g.gain_e_per_dn, 100 * (g.gain_e_per_dn / c.gain - 1), 100 * g.gain_rel_sigma,
                g.pixels, g.mean_min_dn, g.mean_max_dn);
    EXPECT_NEAR(g.gain_e_per_dn / c.gain, 1.0, 0.05) << c.bits << " bits, gain " << c.gain;
    // The fit's own uncertainty says whether to trust it: 5 % is 3 of them or more.
    EXPECT_LT(g.gain_rel_sigma, 0.025) << c.bits << " bits, gain " << c.gain;
  }
}

TEST(PhotonTransfer, RefusesWhatCannotGiveALine) {
  const RenderConfig cfg = scene(16, 1);
  EXPECT_FALSE(estimate_gain_photon_transfer(static_frames(cfg, 1, 5)).ok);
  RenderConfig dark = cfg;
  dark.scene.led_flux_e = 0;  // LEDs off: one level only
  const GainEstimate g = estimate_gain_photon_transfer(static_frames(dark, 4, 5));
  EXPECT_FALSE(g.ok);
  EXPECT_NE(g.reason.find("no spread of levels"), std::string::npos) << g.reason;
  std::vector<cv::Mat> mixed = static_frames(cfg, 2, 5);
  mixed.push_back(cv::Mat(kRoi.size(), CV_8U, cv::Scalar(3)));
  EXPECT_FALSE(estimate_gain_photon_transfer(mixed).ok);
}

// A 12-bit sensor in 16-bit images: with sensor_bits the automatic threshold's contrast floor
// is 20 x 4095 / 255 counts, not 20 x 257 (above full scale: nothing would be found), and a
// pixel at 4095 is saturated.
TEST(PhotonTransfer, TwelveBitFramesThroughTheDetector) {
  RenderConfig cfg = scene(12, 2.5);
  const Pose pose{12.0, -8.0, 0.05};
  const cv::Mat frame = render_frame(cfg, pose, 77);
  VisionModel model{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  EXPECT_EQ(model.camera.sensor_bits, 12);
  model.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  MeasureState st;
  EXPECT_NE(measure_frame(frame, model, st).status, MeasureStatus::ok);  // read as 16-bit
  model.config.detector.sensor_bits = model.camera.sensor_bits;
  const Measurement m = measure_frame(frame, model, st);
  ASSERT_EQ(m.status, MeasureStatus::ok) << m.status_text();
  EXPECT_NEAR(m.X_stage_platform.x_mm, pose.x_mm, 3e-3);
  EXPECT_NEAR(m.X_stage_platform.y_mm, pose.y_mm, 3e-3);
  EXPECT_NEAR(m.threshold_dn - m.background_dn, 20 * 4095.0 / 255, 1e-9);
  // Saturated at 4095, not at 65535.
  DetectScratch scratch;
  Detection det;
  detect_blobs(cv::Mat(2048, 2048, CV_16U, cv::Scalar(4095)), model.config.detector, scratch, det);
  EXPECT_EQ(det.check, FrameCheck::saturated);
}

// The stage calibration, given no gain, measures it from its home frames and hands it on in
// the camera it returns (`rrr calibrate stage` writes it into --out-camera). 24 home frames:
// 12 and 16 bits' 1-sigma is about 1.5 %, inside 5 %; 8 bits' about 4 % (the fit's own figure),
// so there the estimate is held to 3 of its sigmas (docs/vision.md: take 100 or more home
// frames of an 8-bit camera).
TEST(PhotonTransfer, StageCalibrationMeasuresTheGainFromItsHomeFrames) {
  for (int bits : {8, 12, 16}) {
    const RenderConfig cfg = bits == 8 ? default_render_config() : scene(bits, bits == 12 ? 2.5 : 0.16);
    std::vector<cv::Mat> plate{render_dot_plate(cfg, DotPlate{}, 900)}, home;
    for (int k = 0; k < 24; ++k) home.push_back(render_frame(cfg, kHome, 910 + std::uint64_t(k)));
    CameraCalibration cam = true_camera_calibration(cfg);
    cam.gain_e_per_dn = 0;  // unknown
    const StageCalibrationResult r = calibrate_stage(cam, PlateSpec{}, plate, home, {}, DetectorConfig{}, false);
    ASSERT_TRUE(r.gain.ok) << bits << " bits: " << r.gain.reason;
    std::printf("%2d bits: home frames give %.4f e-/DN, renderer %.4f (%+.2f %%, fit sigma %.2f %%)\n", bits,
                r.camera.gain_e_per_dn, cfg.sensor.gain_e_per_dn,
                100 * (r.camera.gain_e_per_dn / cfg.sensor.gain_e_per_dn - 1), 100 * r.gain.gain_rel_sigma);
    EXPECT_NEAR(r.camera.gain_e_per_dn / cfg.sensor.gain_e_per_dn, 1.0, bits == 8 ? 3 * r.gain.gain_rel_sigma : 0.05)
        << bits << " bits";
    EXPECT_LT(r.gain.gain_rel_sigma, bits == 8 ? 0.07 : 0.02) << bits << " bits";
    EXPECT_EQ(r.camera.sensor_bits, bits == 12 ? 12 : 0);  // 8 and 16: the image's depth
    EXPECT_NEAR(r.home_mm.x(), kHome.x_mm, 1e-3);
    EXPECT_NEAR(r.home_mm.y(), kHome.y_mm, 1e-3);
  }
}

}  // namespace
}  // namespace rrr::vision
