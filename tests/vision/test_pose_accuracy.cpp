// Accuracy of the measurement on the default synthetic scene (the "must show"):
// repeatability over 1,000 static frames, centroid error beside the Cramer-Rao bound, and the
// error against the true pose over the test square, lens distortion on and corrected.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rrr/vision/photon_transfer.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "windowed_frames.hpp"

namespace rrr::vision {
namespace {

using test::Stats;
using test::WindowedFrames;

VisionModel true_model(const RenderConfig& cfg) {
  VisionModel m{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  m.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  return m;
}

TEST(PoseAccuracy, ThousandStaticFramesRepeatabilityAndCentroidVsCramerRao) {
  const RenderConfig cfg = default_render_config();
  const Pose truth{31.4, -22.7, 0.0523};
  const VisionModel model = true_model(cfg);
  WindowedFrames wf(cfg, truth, true);
  MeasureState st;
  const auto uv_true = marker_image_truth(cfg, truth);
  Stats x, y, phi, eu[3], ev[3], mom[3], pred_x, pred_y, pred_phi;
  for (int k = 0; k < 1000; ++k) {
    const Measurement m = measure_frame(wf.render(truth, 1000 + std::uint64_t(k)), model, st, true);
    ASSERT_EQ(m.status, MeasureStatus::ok) << "frame " << k << ": " << m.status_text();
    ASSERT_TRUE(k == 0 || m.tracked) << "frame " << k;
    x.add(m.X_stage_platform.x_mm - truth.x_mm);
    y.add(m.X_stage_platform.y_mm - truth.y_mm);
    phi.add(m.X_stage_platform.phi_rad - truth.phi_rad);
    pred_x.add(m.sigma_x_mm());
    pred_y.add(m.sigma_y_mm());
    pred_phi.add(m.sigma_phi_rad());
    for (int i = 0; i < 3; ++i) {
      eu[i].add(m.marker[size_t(i)].p_image_px.x() - uv_true[size_t(i)].x());
      ev[i].add(m.marker[size_t(i)].p_image_px.y() - uv_true[size_t(i)].y());
      // Tracking keeps window k = marker k: the plain moment centroid of the same blob.
      if (m.tracked) mom[i].add(st.detection.blobs[size_t(i)].p_moment_px.x() - uv_true[size_t(i)].x());
    }
  }
  std::printf("pose repeatability 1-sigma: x %.3f um, y %.3f um, phi %.3f urad\n", x.sd() * 1e3,
              y.sd() * 1e3, phi.sd() * 1e6);
  std::printf("pose mean error: x %.3f um, y %.3f um, phi %.3f urad\n", x.mean() * 1e3,
              y.mean() * 1e3, phi.mean() * 1e6);
  // The reported uncertainty is the observed scatter (within 15 %).
  std::printf("reported 1-sigma: x %.3f um, y %.3f um, phi %.3f urad\n", pred_x.mean() * 1e3,
              pred_y.mean() * 1e3, pred_phi.mean() * 1e6);
  EXPECT_NEAR(pred_x.mean() / x.sd(), 1.0, 0.15);
  EXPECT_NEAR(pred_y.mean() / y.sd(), 1.0, 0.15);
  EXPECT_NEAR(pred_phi.mean() / phi.sd(), 1.0, 0.15);
  EXPECT_LE(x.sd() * 1e3, 0.5);
  EXPECT_LE(y.sd() * 1e3, 0.5);
  EXPECT_LE(std::abs(x.mean()) * 1e3, 1.0);
  EXPECT_LE(std::abs(y.mean()) * 1e3, 1.0);
  for (int i = 0; i < 3; ++i) {
    const double crb = centroid_crb_px(cfg, truth, i);
    std::printf("marker %d: centroid sd u %.5f px, v %.5f px, bias u %+.5f v %+.5f; CRB %.5f px; "
                "ratio u %.3f v %.3f; plain moment centroid sd u %.5f px = %.2f x CRB\n",
                i + 1, eu[i].sd(), ev[i].sd(), eu[i].mean(), ev[i].mean(), crb, eu[i].sd() / crb,
                ev[i].sd() / crb, mom[i].sd(), mom[i].sd() / crb);
    EXPECT_LE(eu[i].sd(), 1.2 * crb);
    EXPECT_LE(ev[i].sd(), 1.2 * crb);
    EXPECT_LE(std::abs(eu[i].mean()), 0.002);
    EXPECT_LE(std::abs(ev[i].mean()), 0.002);
  }
}

// Without the sensor gain the weights assume background-limited noise, which is not this
// scene's (the spot's own shot noise dominates): the centroid then loses up to 1.4 x the bound.
// The 1.2 x figure needs gain_e_per_dn, which `rrr render` writes into the camera file.
TEST(PoseAccuracy, CentroidNearCramerRaoWithoutKnownGain) {
  const RenderConfig cfg = default_render_config();
  const Pose truth{-50.0, 60.0, -0.1};
  VisionModel model = true_model(cfg);
  model.config.detector.gain_e_per_dn = 0;
  WindowedFrames wf(cfg, truth, false);
  MeasureState st;
  const auto uv_true = marker_image_truth(cfg, truth);
  Stats eu, ev;
  for (int k = 0; k < 300; ++k) {
    const Measurement m = measure_frame(wf.render(truth, 7000 + std::uint64_t(k)), model, st, true);
    ASSERT_EQ(m.status, MeasureStatus::ok) << m.status_text();
    eu.add(m.marker[0].p_image_px.x() - uv_true[0].x());
    ev.add(m.marker[0].p_image_px.y() - uv_true[0].y());
  }
  const double crb = centroid_crb_px(cfg, truth, 0);
  std::printf("gain unknown: centroid sd u %.5f v %.5f px, CRB %.5f px, ratio %.3f %.3f\n", eu.sd(),
              ev.sd(), crb, eu.sd() / crb, ev.sd() / crb);
  EXPECT_LE(eu.sd(), 1.4 * crb);
  EXPECT_LE(ev.sd(), 1.4 * crb);
}

// The gain not given but measured by photon transfer from 128 frames of the static scene (what
// calibrate_stage does with its home frames; 8 bits need that many for a 1-sigma under 2 %):
// the centroid is back at the bound. The centroid hardly depends on the gain's last few %:
// the figures with the renderer's own gain are printed beside.
TEST(PoseAccuracy, CentroidNearCramerRaoWithTheGainMeasuredByPhotonTransfer) {
  const RenderConfig cfg = default_render_config();
  const Pose truth{-50.0, 60.0, -0.1};
  const auto uv_true = marker_image_truth(cfg, truth);
  cv::Rect around;  // the three LEDs and background about them
  for (const auto& p : uv_true) {
    const cv::Rect r(int(p.x()) - 60, int(p.y()) - 60, 121, 121);
    around = around.area() ? (around | r) : r;
  }
  std::vector<cv::Mat> still;
  for (int k = 0; k < 128; ++k) still.push_back(render_frame(cfg, truth, 500 + std::uint64_t(k), around));
  const GainEstimate g = estimate_gain_photon_transfer(still);
  ASSERT_TRUE(g.ok) << g.reason;
  std::printf("photon transfer, 128 frames: gain %.3f e-/DN (renderer %.1f, %+.2f %%, fit sigma %.2f %%)\n", g.gain_e_per_dn,
              cfg.sensor.gain_e_per_dn, 100 * (g.gain_e_per_dn / cfg.sensor.gain_e_per_dn - 1), 100 * g.gain_rel_sigma);
  EXPECT_NEAR(g.gain_e_per_dn / cfg.sensor.gain_e_per_dn, 1.0, 0.05);
  // The same 1,000 frames (consecutive seeds, independent noise) with the measured gain and,
  // beside it, the renderer's.
  for (const double gain : {g.gain_e_per_dn, cfg.sensor.gain_e_per_dn}) {
    VisionModel model = true_model(cfg);
    model.config.detector.gain_e_per_dn = gain;
    WindowedFrames wf(cfg, truth, false);
    MeasureState st;
    Stats eu[3], ev[3];
    for (int k = 0; k < 1000; ++k) {
      const Measurement m = measure_frame(wf.render(truth, 20000 + std::uint64_t(k)), model, st, true);
      ASSERT_EQ(m.status, MeasureStatus::ok) << m.status_text();
      for (size_t i = 0; i < 3; ++i) {
        eu[i].add(m.marker[i].p_image_px.x() - uv_true[i].x());
        ev[i].add(m.marker[i].p_image_px.y() - uv_true[i].y());
      }
    }
    const bool measured = gain == g.gain_e_per_dn;
    for (int i = 0; i < 3; ++i) {
      const double crb = centroid_crb_px(cfg, truth, i);
      std::printf("gain %s (%.3f): marker %d centroid sd u %.5f v %.5f px, CRB %.5f px, ratio %.3f %.3f\n",
                  measured ? "measured" : "given", gain, i + 1, eu[i].sd(), ev[i].sd(), crb, eu[i].sd() / crb,
                  ev[i].sd() / crb);
      if (!measured) continue;
      EXPECT_LE(eu[i].sd(), 1.1 * crb);
      EXPECT_LE(ev[i].sd(), 1.1 * crb);
    }
  }
}

// The error against the true pose anywhere on the 150 mm test square, lens distortion on and
// corrected: a 7 x 7 grid over [-75, 75]^2 at three orientations, 12 frames averaged per point
// (noise of the mean ~0.1 um) so the figure is the systematic error; the worst single frame is
// reported too.
TEST(PoseAccuracy, ErrorAgainstTruthOverTheTestSquare) {
  const RenderConfig cfg = default_render_config();
  const VisionModel model = true_model(cfg);
  double worst_mean_um = 0, worst_single_um = 0, worst_phi_urad = 0;
  int points = 0;
  for (double phi : {-0.08, 0.0, 0.11})
    for (int i = 0; i < 7; ++i)
      for (int j = 0; j < 7; ++j) {
        const Pose truth{-75.0 + 25.0 * i, -75.0 + 25.0 * j, phi};
        WindowedFrames wf(cfg, truth, false);
        MeasureState st;
        Stats ex, ey, ep;
        for (int k = 0; k < 12; ++k) {
          const Measurement m = measure_frame(wf.render(truth, 50 + std::uint64_t(k)), model, st, true);
          ASSERT_EQ(m.status, MeasureStatus::ok) << m.status_text();
          const double dx = m.X_stage_platform.x_mm - truth.x_mm, dy = m.X_stage_platform.y_mm - truth.y_mm;
          ex.add(dx);
          ey.add(dy);
          ep.add(m.X_stage_platform.phi_rad - truth.phi_rad);
          worst_single_um = std::max(worst_single_um, std::hypot(dx, dy) * 1e3);
        }
        const double e = std::hypot(ex.mean(), ey.mean()) * 1e3;
        EXPECT_LE(e, 1.0) << "at " << truth.x_mm << ", " << truth.y_mm << ", " << phi;
        worst_mean_um = std::max(worst_mean_um, e);
        worst_phi_urad = std::max(worst_phi_urad, std::abs(ep.mean()) * 1e6);
        ++points;
      }
  std::printf("test square, %d poses: worst mean error %.3f um, worst single frame %.3f um, "
              "worst mean phi error %.2f urad\n", points, worst_mean_um, worst_single_um, worst_phi_urad);
}

// The plate one would build first: three LEDs 120 deg apart on a circle of radius 15 mm. Its
// layout matches the blobs in three rotations, 120 deg apart.
RenderConfig equilateral_render_config() {
  RenderConfig cfg = default_render_config();
  const double r_mm = 15, deg = 3.14159265358979323846 / 180;
  cfg.scene.marker_layout_mm.clear();
  for (double a_deg : {90.0, 210.0, 330.0})
    cfg.scene.marker_layout_mm.emplace_back(r_mm * std::cos(a_deg * deg), r_mm * std::sin(a_deg * deg));
  return cfg;
}

// The "must show" for symmetric plates: on the equilateral plate with the stage's
// rotation range (phi -10 .. 10 deg) in its stage calibration, over the test square (7 x 7 grid
// over [-75, 75]^2) at five orientations from -10 to 10 deg, in whole-frame and in tracking
// mode: every frame identified (each marker within 0.05 px of its own LED's true image), the
// mean of 12 frames within 1 um of the truth, and the repeatability (1-sigma of x and y over
// the 12 frames, pooled over the poses) at most 0.5 um.
TEST(PoseAccuracy, EquilateralPlateOverTheTestSquareInTheRotationRange) {
  const RenderConfig cfg = equilateral_render_config();
  VisionModel model = true_model(cfg);
  model.stage.phi_min_deg = -10;
  model.stage.phi_max_deg = 10;
  for (const bool track : {false, true}) {
    double worst_mean_um = 0, worst_single_um = 0, var_x = 0, var_y = 0, worst_sd_um = 0;
    int points = 0, frames = 0, tracked = 0;
    for (double phi_deg : {-10.0, -5.0, 0.0, 5.0, 10.0})
      for (int i = 0; i < 7; ++i)
        for (int j = 0; j < 7; ++j) {
          const Pose truth{-75.0 + 25.0 * i, -75.0 + 25.0 * j, phi_deg * 3.14159265358979323846 / 180};
          const auto uv = marker_image_truth(cfg, truth);
          WindowedFrames wf(cfg, truth, false);
          MeasureState st;
          Stats ex, ey;
          for (int k = 0; k < 12; ++k) {
            const Measurement m = measure_frame(wf.render(truth, 50 + std::uint64_t(k)), model, st, track);
            ASSERT_EQ(m.status, MeasureStatus::ok)
                << m.status_text() << " at " << truth.x_mm << ", " << truth.y_mm << ", " << phi_deg << " deg";
            for (size_t q = 0; q < 3; ++q)
              ASSERT_LT((m.marker[q].p_image_px - uv[q]).norm(), 0.05) << "marker " << q << " misidentified";
            ASSERT_EQ(m.tracked, track && k > 0);
            const double dx = m.X_stage_platform.x_mm - truth.x_mm, dy = m.X_stage_platform.y_mm - truth.y_mm;
            ex.add(dx);
            ey.add(dy);
            worst_single_um = std::max(worst_single_um, std::hypot(dx, dy) * 1e3);
            ++frames;
            tracked += m.tracked ? 1 : 0;
          }
          const double e = std::hypot(ex.mean(), ey.mean()) * 1e3;
          EXPECT_LE(e, 1.0) << "at " << truth.x_mm << ", " << truth.y_mm << ", " << phi_deg << " deg";
          worst_mean_um = std::max(worst_mean_um, e);
          var_x += ex.sd() * ex.sd();
          var_y += ey.sd() * ey.sd();
          worst_sd_um = std::max(worst_sd_um, std::max(ex.sd(), ey.sd()) * 1e3);
          ++points;
        }
    const double sd_x_um = std::sqrt(var_x / points) * 1e3, sd_y_um = std::sqrt(var_y / points) * 1e3;
    std::printf("equilateral plate, %s, %d poses, %d frames (%d tracked), all identified: worst mean error "
                "%.3f um, worst single frame %.3f um, repeatability 1-sigma x %.3f um, y %.3f um "
                "(worst pose %.3f um)\n",
                track ? "tracking" : "whole frame", points, frames, tracked, worst_mean_um, worst_single_um,
                sd_x_um, sd_y_um, worst_sd_um);
    EXPECT_LE(sd_x_um, 0.5);
    EXPECT_LE(sd_y_um, 0.5);
  }
}

// From tracking where the range alone cannot: with a range of -90 .. 90 deg two of the
// equilateral plate's three rotations can lie in it (phi 60 deg matches at 60 and -60 deg, both
// inside). The whole frame says ambiguous; tracking the plate there from home, 5 deg a frame,
// keeps every marker's identity.
TEST(PoseAccuracy, EquilateralPlateTrackedWhereTheRangeHoldsTwoRotations) {
  const RenderConfig cfg = equilateral_render_config();
  VisionModel model = true_model(cfg);
  model.stage.phi_min_deg = -90;
  model.stage.phi_max_deg = 90;
  const double deg = 3.14159265358979323846 / 180;
  const Pose there{12, -8, 60 * deg};
  MeasureState fresh;
  EXPECT_EQ(measure_frame(render_frame(cfg, there, 1), model, fresh).status_text(),
            "no_pose: ambiguous (2 layout matches)");
  MeasureState st;
  for (int k = 0; k <= 12; ++k) {
    const Pose truth{k * 1.0, -k * 8.0 / 12, 5.0 * k * deg};
    const Measurement m = measure_frame(render_frame(cfg, truth, 10 + std::uint64_t(k)), model, st, true);
    ASSERT_EQ(m.status_text(), "ok") << "frame " << k;
    const auto uv = marker_image_truth(cfg, truth);
    for (size_t q = 0; q < 3; ++q) ASSERT_LT((m.marker[q].p_image_px - uv[q]).norm(), 0.05) << "frame " << k;
    EXPECT_NEAR(m.X_stage_platform.phi_rad, truth.phi_rad, 1e-4) << "frame " << k;
  }
}

// Whole-frame detection and tracking return the same centroids on the same full frame.
TEST(PoseAccuracy, WholeFrameAndTrackingAgree) {
  const RenderConfig cfg = default_render_config();
  const VisionModel model = true_model(cfg);
  const Pose truth{70.0, 72.0, 0.2};
  const cv::Mat f = render_frame(cfg, truth, 99);
  MeasureState st;
  const Measurement a = measure_frame(f, model, st, true);
  const Measurement b = measure_frame(f, model, st, true);
  ASSERT_EQ(a.status, MeasureStatus::ok) << a.status_text();
  ASSERT_EQ(b.status, MeasureStatus::ok) << b.status_text();
  EXPECT_FALSE(a.tracked);
  EXPECT_TRUE(b.tracked);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR((a.marker[k].p_image_px - b.marker[k].p_image_px).norm(), 0, 1e-9);
  const auto uv = marker_image_truth(cfg, truth);
  for (size_t k = 0; k < 3; ++k) EXPECT_LT((a.marker[k].p_image_px - uv[k]).norm(), 0.03);
  EXPECT_LT(std::hypot(a.X_stage_platform.x_mm - truth.x_mm, a.X_stage_platform.y_mm - truth.y_mm), 2e-3);
  // The reported 1-sigma matches the observed scatter's order (0.2 - 0.5 um).
  EXPECT_GT(a.sigma_x_mm(), 0.1e-3);
  EXPECT_LT(a.sigma_x_mm(), 0.6e-3);
}

}  // namespace
}  // namespace rrr::vision
