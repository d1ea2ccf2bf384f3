// Frames the measurement must refuse or flag, each with its documented status
// (docs/vision.md, "Statuses"): empty, wrong type or size, saturated, all dark, noise only,
// extra bright blobs, markers hidden.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

VisionModel model_of(const RenderConfig& cfg) {
  VisionModel m{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  m.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  return m;
}

Measurement measure(const cv::Mat& f, const RenderConfig& cfg) {
  MeasureState st;
  return measure_frame(f, model_of(cfg), st);
}

TEST(BadFrames, EmptyWrongTypeWrongSize) {
  const RenderConfig cfg = default_render_config();
  EXPECT_EQ(measure(cv::Mat(), cfg).status_text(), "no_pose: empty frame");
  EXPECT_EQ(measure(cv::Mat(2048, 2048, CV_8UC3, cv::Scalar(0)), cfg).status_text(),
            "no_pose: not a mono 8- or 16-bit image");
  EXPECT_EQ(measure(cv::Mat(2048, 2048, CV_32F, cv::Scalar(0)), cfg).status_text(),
            "no_pose: not a mono 8- or 16-bit image");
  EXPECT_EQ(measure(cv::Mat(1024, 2048, CV_8U, cv::Scalar(0)), cfg).status_text(),
            "no_pose: image is 2048x1024, camera calibration is 2048x2048");
}

TEST(BadFrames, SaturatedFrame) {
  const RenderConfig cfg = default_render_config();
  EXPECT_EQ(measure(cv::Mat(2048, 2048, CV_8U, cv::Scalar(255)), cfg).status_text(),
            "no_pose: saturated frame");
  EXPECT_EQ(measure(cv::Mat(2048, 2048, CV_16U, cv::Scalar(65535)), cfg).status_text(),
            "no_pose: saturated frame");
  // Overexposed scene: the stage background itself at full scale.
  RenderConfig bright = cfg;
  bright.scene.background_e = 2 * cfg.sensor.full_well_e;
  EXPECT_EQ(measure(render_frame(bright, {0, 0, 0}, 1), cfg).status_text(), "no_pose: saturated frame");
}

TEST(BadFrames, AllDark) {
  const RenderConfig cfg = default_render_config();
  EXPECT_EQ(measure(cv::Mat(2048, 2048, CV_8U, cv::Scalar(0)), cfg).status_text(),
            "no_pose: no blobs above threshold");
  // LEDs off: the sensor's own noise only.
  RenderConfig off = cfg;
  off.scene.led_flux_e = 0;
  EXPECT_EQ(measure(render_frame(off, {0, 0, 0}, 2), cfg).status_text(), "no_pose: no blobs above threshold");
}

TEST(BadFrames, NoiseOnly) {
  const RenderConfig cfg = default_render_config();
  cv::Mat f(2048, 2048, CV_8U);
  cv::RNG rng(5);
  rng.fill(f, cv::RNG::UNIFORM, 0, 256);
  const Measurement a = measure(f, cfg);
  EXPECT_EQ(a.status, MeasureStatus::no_pose);
  EXPECT_EQ(a.status_text(), "no_pose: no blobs above threshold");
  // Gaussian noise around a mid-grey: isolated hot pixels pass the threshold, none is a marker.
  rng.fill(f, cv::RNG::NORMAL, 100, 12);
  const Measurement b = measure(f, cfg);
  EXPECT_EQ(b.status, MeasureStatus::no_pose);
  EXPECT_TRUE(b.status_text() == "no_pose: no blobs above threshold" ||
              b.status_text().rfind("no_pose: no marker-like blobs", 0) == 0)
      << b.status_text();
}

TEST(BadFrames, StrayBlobsAreRejectedWhenThePlateIsUnique) {
  RenderConfig cfg = default_render_config();
  const Pose pose{20, -30, 0.15};
  // A reflection (elongated), a round stray the size of an LED, and a small glint.
  cfg.scene.strays = {StrayBlob{300, 300, 3e5, 7, 2, 0.5}, StrayBlob{1700, 1500, 3.2e5, 2.7, 2.7, 0},
                      StrayBlob{600, 1600, 4e4, 1.0, 1.0, 0}};
  const Measurement m = measure(render_frame(cfg, pose, 3), cfg);
  ASSERT_EQ(m.status_text(), "ok");
  EXPECT_EQ(m.markers, 3);
  EXPECT_EQ(m.rejected, 3);
  EXPECT_LT(std::hypot(m.X_stage_platform.x_mm - pose.x_mm, m.X_stage_platform.y_mm - pose.y_mm), 2e-3);
}

TEST(BadFrames, FourOrMoreBlobsThatAreNotThePlate) {
  RenderConfig cfg = default_render_config();
  cfg.scene.led_flux_e = 0;
  cfg.scene.strays = {StrayBlob{300, 300, 3.2e5, 2.7, 2.7, 0}, StrayBlob{900, 500, 3.2e5, 2.7, 2.7, 0},
                      StrayBlob{1500, 900, 3.2e5, 2.7, 2.7, 0}, StrayBlob{400, 1700, 3.2e5, 2.7, 2.7, 0}};
  EXPECT_EQ(measure(render_frame(cfg, {0, 0, 0}, 4), cfg).status_text(), "no_pose: no layout match (4 blobs)");
}

TEST(BadFrames, TwoPlatesInViewAreAmbiguous) {
  RenderConfig cfg = default_render_config();
  const Pose a{-40, 0, 0}, b{40, 10, 0.3};
  for (const auto& p : marker_image_truth(cfg, b))
    cfg.scene.strays.push_back(StrayBlob{p.x(), p.y(), cfg.scene.led_flux_e, led_sigma_px(cfg), led_sigma_px(cfg), 0});
  EXPECT_EQ(measure(render_frame(cfg, a, 5), cfg).status_text(), "no_pose: ambiguous (2 layout matches)");
}

// Three LEDs 120 deg apart on a circle: the layout matches in three rotations.
RenderConfig equilateral_config() {
  RenderConfig cfg = default_render_config();
  cfg.scene.marker_layout_mm = {{0, 15}, {-15 * std::sqrt(3.0) / 2, -7.5}, {15 * std::sqrt(3.0) / 2, -7.5}};
  return cfg;
}

Measurement measure_in_range(const cv::Mat& f, const RenderConfig& cfg, double phi_min_deg, double phi_max_deg) {
  VisionModel model = model_of(cfg);
  model.stage.phi_min_deg = phi_min_deg;
  model.stage.phi_max_deg = phi_max_deg;
  MeasureState st;
  return measure_frame(f, model, st);
}

// What stays ambiguous is what the range cannot settle: with no range (a stage file without
// phi_range_deg: the whole turn) all three rotations; with -90 .. 90 deg the two inside it.
// Within -10 .. 10 deg one is left, even of a two-marker view (six pair matches 60 deg apart).
TEST(BadFrames, SymmetricPlateIsAmbiguousOnlyWhereTheRangeHoldsMoreThanOneRotation) {
  RenderConfig cfg = equilateral_config();
  const double deg = 3.14159265358979323846 / 180;
  const Pose home_ish{5, -3, 2 * deg}, sixty{5, -3, 60 * deg};
  EXPECT_EQ(measure(render_frame(cfg, home_ish, 11), cfg).status_text(), "no_pose: ambiguous (3 layout matches)");
  EXPECT_EQ(measure_in_range(render_frame(cfg, sixty, 12), cfg, -90, 90).status_text(),
            "no_pose: ambiguous (2 layout matches)");
  EXPECT_EQ(measure_in_range(render_frame(cfg, home_ish, 13), cfg, -90, 90).status_text(), "ok");
  const Measurement in = measure_in_range(render_frame(cfg, home_ish, 14), cfg, -10, 10);
  ASSERT_EQ(in.status_text(), "ok");
  EXPECT_NEAR(in.X_stage_platform.phi_rad, home_ish.phi_rad, 1e-4);
  // Outside the range, plus its margin, no rotation is the plate's.
  EXPECT_EQ(measure_in_range(render_frame(cfg, sixty, 15), cfg, -10, 10).status_text(),
            "no_pose: no layout match in the rotation range (3 outside phi -10..10 deg)");
  cfg.scene.hidden_markers = {1};
  const Measurement two = measure_in_range(render_frame(cfg, home_ish, 16), cfg, -10, 10);
  ASSERT_EQ(two.status_text(), "two_markers");
  EXPECT_FALSE(two.marker[1].found);
  const auto uv = marker_image_truth(cfg, home_ish);
  for (size_t k : {size_t(0), size_t(2)}) EXPECT_LT((two.marker[k].p_image_px - uv[k]).norm(), 0.05) << k;
  EXPECT_NEAR(two.X_stage_platform.phi_rad, home_ish.phi_rad, 1e-3);
  EXPECT_EQ(measure(render_frame(cfg, home_ish, 16), cfg).status_text(), "no_pose: ambiguous (3 marker pairs match)");
}

// The range breaks ties only: a plate whose sides differ is identified by the layout alone,
// outside the range too (its pose is reported, not hidden).
TEST(BadFrames, UniqueLayoutMatchOutsideTheRangeIsStillReported) {
  const RenderConfig cfg = default_render_config();
  const Pose pose{-20, 15, 0.4};
  const Measurement m = measure_in_range(render_frame(cfg, pose, 17), cfg, -10, 10);
  ASSERT_EQ(m.status_text(), "ok");
  EXPECT_NEAR(m.X_stage_platform.phi_rad, 0.4, 1e-4);
}

TEST(BadFrames, OneMarkerHiddenGivesATwoMarkerPose) {
  for (int hidden = 0; hidden < 3; ++hidden) {
    RenderConfig cfg = default_render_config();
    cfg.scene.hidden_markers = {hidden};
    const Pose pose{-55, 35, -0.12};
    const Measurement m = measure(render_frame(cfg, pose, 6), cfg);
    ASSERT_EQ(m.status_text(), "two_markers") << "hidden " << hidden;
    EXPECT_EQ(m.markers, 2);
    EXPECT_FALSE(m.marker[size_t(hidden)].found);
    EXPECT_LT(std::hypot(m.X_stage_platform.x_mm - pose.x_mm, m.X_stage_platform.y_mm - pose.y_mm), 3e-3);
    EXPECT_NEAR(m.X_stage_platform.phi_rad, pose.phi_rad, 1e-4);
    EXPECT_GT(m.sigma_x_mm(), 0.0);
  }
}

TEST(BadFrames, TwoMarkersHiddenGivesNoPose) {
  RenderConfig cfg = default_render_config();
  cfg.scene.hidden_markers = {0, 2};
  EXPECT_EQ(measure(render_frame(cfg, {10, 10, 0}, 7), cfg).status_text(), "no_pose: fewer than two markers");
  cfg.scene.hidden_markers = {0, 1, 2};
  EXPECT_EQ(measure(render_frame(cfg, {10, 10, 0}, 7), cfg).status_text(), "no_pose: no blobs above threshold");
}

TEST(BadFrames, MarkerOffTheEdgeIsRejectedNotBiased) {
  RenderConfig cfg = default_render_config();
  // Platform pushed so far that marker 3 sits on the frame edge.
  const auto uv = marker_image_truth(cfg, {0, 0, 0});
  const double shift_mm = (2047 - uv[2].x()) * 0.1;
  const Measurement m = measure(render_frame(cfg, {shift_mm, 0, 0}, 8), cfg);
  EXPECT_EQ(m.status_text(), "two_markers");
  EXPECT_FALSE(m.marker[2].found);
}

}  // namespace
}  // namespace rrr::vision

namespace rrr::vision {
namespace {

// The coarse scan reads every scan_stride_rows-th row: any bright region at least that many
// rows tall is found wherever it sits; the default LED spot is ~10 rows tall.
TEST(CoarseScan, FindsEveryBlobAtLeastStrideRowsTallAtEveryRowPhase) {
  DetectorConfig cfg;
  cfg.min_area_px = 12;
  cfg.max_elongation = 3;
  cfg.max_candidates = 100;
  ASSERT_EQ(cfg.scan_stride_rows, 4);
  for (int phase = 0; phase < 8; ++phase) {
    cv::Mat f(2048, 2048, CV_8U, cv::Scalar(5));
    // 4 rows x 5 columns of 200 counts: 20 px, as short as the guarantee allows.
    int n = 0;
    for (int y = 100 + phase; y < 1900; y += 297)
      for (int x = 50; x < 2000; x += 311) {
        f(cv::Rect(x, y, 5, 4)).setTo(200);
        ++n;
      }
    DetectScratch s;
    Detection d;
    detect_blobs(f, cfg, s, d);
    EXPECT_EQ(d.bright_regions, n) << "phase " << phase;
    EXPECT_FALSE(d.too_many);
    // 3 rows tall: not guaranteed, and indeed missed at some phase (the guarantee is tight).
    cv::Mat g(2048, 2048, CV_8U, cv::Scalar(5));
    g(cv::Rect(500, 500 + phase, 8, 3)).setTo(200);
    detect_blobs(g, cfg, s, d);
    if (phase % 4 == 3) {
      EXPECT_EQ(d.bright_regions, 0) << "phase " << phase;  // rows 3..5 mod 4 miss scan rows 2 mod 4
    }
  }
}

TEST(Tracking, FallsBackToTheWholeFrameWhenTheMarkersMove) {
  const RenderConfig cfg = default_render_config();
  const VisionModel model = model_of(cfg);
  MeasureState st;
  const Measurement a = measure_frame(render_frame(cfg, {0, 0, 0}, 1), model, st, true);
  const Measurement b = measure_frame(render_frame(cfg, {0.5, 0, 0}, 2), model, st, true);
  const Measurement c = measure_frame(render_frame(cfg, {40, -30, 0.2}, 3), model, st, true);
  ASSERT_EQ(a.status_text(), "ok");
  ASSERT_EQ(b.status_text(), "ok");
  ASSERT_EQ(c.status_text(), "ok");
  EXPECT_FALSE(a.tracked);
  EXPECT_TRUE(b.tracked);   // 5 px: well inside the +-32 px windows
  EXPECT_FALSE(c.tracked);  // 500 px away: windows empty, whole frame searched
  EXPECT_NEAR(c.X_stage_platform.x_mm, 40, 2e-3);
  EXPECT_NEAR(c.X_stage_platform.y_mm, -30, 2e-3);
}

// A tracked result reads nothing outside the windows: garbage there changes nothing.
TEST(Tracking, ReadsNoPixelOutsideItsWindows) {
  const RenderConfig cfg = default_render_config();
  const VisionModel model = model_of(cfg);
  MeasureState st;
  ASSERT_EQ(measure_frame(render_frame(cfg, {10, 20, 0.1}, 1), model, st, true).status_text(), "ok");
  for (double dx : {0.0, 0.9, -1.5}) {  // 0, 9, 15 px of motion since the last frame
    const Pose pose{10 + dx, 20 - dx, 0.1};
    const cv::Mat clean = render_frame(cfg, pose, 2);
    // Recompute the windows the next tracked measurement will use, then spoil everything else.
    MeasureState probe = st;
    const Measurement ref = measure_frame(clean, model, probe, true);
    cv::Mat dirty(clean.size(), CV_8U);
    cv::RNG(3).fill(dirty, cv::RNG::UNIFORM, 0, 256);
    for (const auto& w : probe.windows) clean(w).copyTo(dirty(w));
    MeasureState probe2 = st;
    const Measurement got = measure_frame(dirty, model, probe2, true);
    ASSERT_TRUE(ref.tracked) << dx;
    ASSERT_TRUE(got.tracked) << dx;
    for (size_t k = 0; k < 3; ++k) EXPECT_EQ(got.marker[k].p_image_px, ref.marker[k].p_image_px) << dx;
    EXPECT_NEAR(got.X_stage_platform.x_mm, pose.x_mm, 2e-3);
  }
  // 25 px of motion: the spot still lies in its window, but its fit and background ring would
  // reach past the edge, so tracking declines and the whole frame is searched instead.
  const Pose far{12.5, 20, 0.1};
  const cv::Mat clean = render_frame(cfg, far, 4);
  MeasureState probe = st;
  const Measurement m = measure_frame(clean, model, probe, true);
  EXPECT_EQ(m.status_text(), "ok");
  EXPECT_FALSE(m.tracked);
  EXPECT_NEAR(m.X_stage_platform.x_mm, far.x_mm, 2e-3);
}

}  // namespace
}  // namespace rrr::vision
