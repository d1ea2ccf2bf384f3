// Calibration against the synthetic camera's truth: Zhang's method recovers the intrinsics from
// rendered board views; the stage calibration recovers pixel_to_stage and the layout from the
// dot plate and home frames, and the pose error after it stays within 1 um over the square.
// The stage calibration takes images only: a wrong control model cannot enter it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/vision/calibration.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

struct Calibrated {
  RenderConfig cfg = default_render_config();
  CameraCalibrationResult camera;
  StageCalibrationResult stage;        // with the true camera
  StageCalibrationResult stage_cal;    // with the calibrated camera
  Pose home{0.37, -0.21, 0.0};
  PlateSpec plate;
};

const Calibrated& calibrated() {
  static const Calibrated c = [] {
    Calibrated c;
    const BoardSpec board{BoardSpec::Kind::chessboard, 9, 6, 25.0};
    std::vector<cv::Mat> views;
    int seed = 100;
    for (const auto& v : chessboard_views(c.cfg, board.cols, board.rows, board.square_mm, 15))
      views.push_back(render_chessboard(c.cfg, board.cols, board.rows, board.square_mm, v, std::uint64_t(seed++)));
    views.push_back(cv::Mat(2048, 2048, CV_8U, cv::Scalar(20)));  // a view without a board
    c.camera = calibrate_camera(views, board);
    DotPlate dp;
    std::vector<cv::Mat> plate;
    for (int k = 0; k < 4; ++k) plate.push_back(render_dot_plate(c.cfg, dp, 77 + std::uint64_t(k)));
    std::vector<cv::Mat> home;
    for (int k = 0; k < 10; ++k) home.push_back(render_frame(c.cfg, c.home, 500 + std::uint64_t(k)));
    DetectorConfig det;
    det.gain_e_per_dn = c.cfg.sensor.gain_e_per_dn;
    c.stage = calibrate_stage(true_camera_calibration(c.cfg), c.plate, plate, home, {}, det, false);
    c.stage_cal = calibrate_stage(c.camera.camera, c.plate, plate, home, {}, det);
    return c;
  }();
  return c;
}

void check_camera_calibration() {
  const Calibrated& c = calibrated();
  const CameraCalibration& t = c.cfg.camera;
  const CameraCalibration& e = c.camera.camera;
  std::printf("camera: RMS %.4f px over %zu views; fx %.3f (true %.3f, %+.4f %%), fy %.3f (%+.4f %%), "
              "cx %.3f (true %.3f), cy %.3f (true %.3f); k1 %.5f (%.5f) k2 %.5f (%.5f)\n",
              c.camera.rms_px, c.camera.used.size(), e.fx_px, t.fx_px, 100 * (e.fx_px / t.fx_px - 1), e.fy_px,
              100 * (e.fy_px / t.fy_px - 1), e.cx_px, t.cx_px, e.cy_px, t.cy_px, e.dist[0], t.dist[0], e.dist[1],
              t.dist[1]);
  EXPECT_EQ(c.camera.used.size(), 15u);
  ASSERT_EQ(c.camera.not_found.size(), 1u);
  EXPECT_EQ(c.camera.not_found[0], 15);
  EXPECT_LT(std::abs(e.fx_px / t.fx_px - 1), 0.005);
  EXPECT_LT(std::abs(e.fy_px / t.fy_px - 1), 0.005);
  EXPECT_LT(std::abs(e.cx_px - t.cx_px), 2.0);
  EXPECT_LT(std::abs(e.cy_px - t.cy_px), 2.0);
  EXPECT_GT(c.camera.rms_px, 0.0);
  EXPECT_LT(c.camera.rms_px, 0.2);
  // Distortion over the marker region: the calibrated model moves points like the true one.
  double worst = 0;
  for (int v = 100; v <= 1948; v += 200)
    for (int u = 100; u <= 1948; u += 200) {
      const Eigen::Vector2d p(u, v);
      const Eigen::Vector2d dt = normalize_pixel(t, p), de = normalize_pixel(e, p);
      worst = std::max(worst, (dt - de).norm() * t.fx_px);
    }
  std::printf("camera: worst difference of the normalised rays, true vs calibrated: %.3f px\n", worst);
}

void expect_stage_close(const StageCalibration& got, const StageCalibration& want, const char* what) {
  // Maps compared where they are used: over the 2048 x 2048 frame, in mm.
  double worst_um = 0;
  for (int v = 0; v <= 2048; v += 256)
    for (int u = 0; u <= 2048; u += 256) {
      const Eigen::Vector2d p(u, v);
      worst_um = std::max(worst_um, (pixel_to_stage(got, p) - pixel_to_stage(want, p)).norm() * 1e3);
    }
  double worst_layout_um = 0;
  for (size_t k = 0; k < 3; ++k)
    worst_layout_um = std::max(worst_layout_um, (got.marker_layout_mm[k] - want.marker_layout_mm[k]).norm() * 1e3);
  std::printf("stage (%s): pixel_to_stage within %.3f um of the truth over the frame; layout within %.3f um; "
              "plate residual RMS %.3f um over %d dots; scale %.6f mm/px (true %.6f)\n",
              what, worst_um, worst_layout_um, got.plate_residual_rms_mm * 1e3, got.plate_dots, mm_per_px(got),
              mm_per_px(want));
  EXPECT_LT(worst_layout_um, 0.5);
}

void check_stage_calibration() {
  const Calibrated& c = calibrated();
  const StageCalibration truth = true_stage_calibration(c.cfg);
  expect_stage_close(c.stage.stage, truth, "true camera");
  double worst_um = 0;
  for (int v = 0; v <= 2048; v += 256)
    for (int u = 0; u <= 2048; u += 256)
      worst_um = std::max(worst_um, (pixel_to_stage(c.stage.stage, Eigen::Vector2d(u, v)) -
                                     pixel_to_stage(truth, Eigen::Vector2d(u, v))).norm() * 1e3);
  EXPECT_LT(worst_um, 0.5);
  EXPECT_LT(c.stage.stage.plate_residual_rms_mm, 1e-3);
  EXPECT_NEAR(c.stage.home_mm.x(), c.home.x_mm, 0.5e-3);
  EXPECT_NEAR(c.stage.home_mm.y(), c.home.y_mm, 0.5e-3);
  // Zhang's camera with the distortion refined on the plate: compare the whole chain, distorted
  // pixel -> stage, over the region the markers cover (within 1000 px of the centre).
  double chain_um = 0;
  for (int v = 0; v <= 2048; v += 128)
    for (int u = 0; u <= 2048; u += 128) {
      const Eigen::Vector2d p(u, v);
      if ((p - Eigen::Vector2d(1024, 1024)).norm() > 1000) continue;
      const Eigen::Vector2d a = pixel_to_stage(c.stage_cal.stage, undistort_pixel(c.stage_cal.camera, p));
      const Eigen::Vector2d b = pixel_to_stage(truth, undistort_pixel(c.cfg.camera, p));
      chain_um = std::max(chain_um, (a - b).norm() * 1e3);
    }
  std::printf("stage (Zhang camera, distortion refined on the plate): pixel -> stage within %.3f um of the "
              "truth within 1000 px of the centre\n", chain_um);
  EXPECT_LT(chain_um, 1.0);
  double worst_layout_um = 0;
  for (size_t k = 0; k < 3; ++k)
    worst_layout_um = std::max(worst_layout_um, (c.stage_cal.stage.marker_layout_mm[k] - truth.marker_layout_mm[k]).norm() * 1e3);
  EXPECT_LT(worst_layout_um, 0.5);
  std::printf("plate residual RMS with Zhang's distortion %.3f um, after refinement on the plate %.3f um; "
              "k1 %.5f k2 %.5f p1 %.6f p2 %.6f (true %.5f %.5f %.6f %.6f)\n",
              c.stage_cal.plate_residual_rms_before_mm * 1e3, c.stage_cal.stage.plate_residual_rms_mm * 1e3,
              c.stage_cal.camera.dist[0], c.stage_cal.camera.dist[1], c.stage_cal.camera.dist[2],
              c.stage_cal.camera.dist[3], c.cfg.camera.dist[0], c.cfg.camera.dist[1], c.cfg.camera.dist[2],
              c.cfg.camera.dist[3]);
  EXPECT_LT(c.stage_cal.stage.plate_residual_rms_mm, 1e-3);
}

// Mean pose error over a 5 x 5 grid spanning the square, 8 frames per point.
double worst_pose_error_um(const RenderConfig& cfg, const VisionModel& model) {
  double worst = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Pose truth{-75.0 + 37.5 * i, -75.0 + 37.5 * j, 0.05 * (i - j)};
      cv::Mat f(2048, 2048, CV_8U, cv::Scalar(0));
      std::vector<cv::Rect> rois;
      for (const auto& p : marker_image_truth(cfg, truth)) rois.emplace_back(int(p.x()) - 40, int(p.y()) - 40, 81, 81);
      MeasureState st;
      double ex = 0, ey = 0;
      for (int k = 0; k < 8; ++k) {
        for (const auto& r : rois) render_frame(cfg, truth, 900 + std::uint64_t(k), r).copyTo(f(r));
        const Measurement m = measure_frame(f, model, st, true);
        EXPECT_EQ(m.status, MeasureStatus::ok) << m.status_text();
        ex += (m.X_stage_platform.x_mm - truth.x_mm) / 8;
        ey += (m.X_stage_platform.y_mm - truth.y_mm) / 8;
      }
      worst = std::max(worst, std::hypot(ex, ey) * 1e3);
    }
  return worst;
}

void check_pose_after_calibration() {
  const Calibrated& c = calibrated();
  VisionModel model{true_camera_calibration(c.cfg), c.stage.stage, MeasureConfig{}};
  model.config.detector.gain_e_per_dn = c.cfg.sensor.gain_e_per_dn;
  const double e_true_cam = worst_pose_error_um(c.cfg, model);
  model.camera = c.stage_cal.camera;  // Zhang's intrinsics, distortion refined on the plate
  model.stage = c.stage_cal.stage;
  const double e_cal_cam = worst_pose_error_um(c.cfg, model);
  std::printf("pose error after stage calibration, worst over the square: %.3f um (true camera), "
              "%.3f um (camera from Zhang)\n", e_true_cam, e_cal_cam);
  EXPECT_LE(e_true_cam, 1.0);
  EXPECT_LE(e_cal_cam, 1.0);
}

// One test for the whole chain, so its 15 board views are rendered and calibrated once
// (gtest_discover_tests runs every test in its own process).
TEST(Calibration, ZhangThenStageRecoverTheRenderersTruthAndPoseWithinOneMicrometre) {
  {
    SCOPED_TRACE("camera calibration");
    check_camera_calibration();
  }
  {
    SCOPED_TRACE("stage calibration");
    check_stage_calibration();
  }
  {
    SCOPED_TRACE("pose after calibration");
    check_pose_after_calibration();
  }
}

// The stage is driven through a wrong control model (modified-1 commands a stage whose true
// geometry is the theoretical one): the platform lands millimetres from where it was sent.
// The stage calibration never sees a commanded pose, so it is the same as with a perfect
// model, and the measurement reports where the platform truly is. A hand-eye fit against
// commanded poses instead absorbs the model error.
TEST(StageCalibration, ControlModelErrorDoesNotLeakIn) {
  const Calibrated c;  // the scene only: this test needs no camera calibration
  const StageModel true_geometry = load_model("theoretical");
  const StageModel control = load_model("modified-1");
  DotPlate dp;
  const std::vector<cv::Mat> plate{render_dot_plate(c.cfg, dp, 78)};
  std::vector<cv::Mat> home{render_frame(c.cfg, c.home, 610), render_frame(c.cfg, c.home, 611)};
  std::vector<Pose> commanded, reached;
  std::vector<cv::Mat> check;
  for (double x : {-60.0, 0.0, 60.0})
    for (double y : {-60.0, 60.0}) {
      const Pose cmd{x, y, 0.0};
      const IkResult ik = inverse_kinematics(control, cmd);
      ASSERT_EQ(ik.status, IkStatus::ok);
      const FkResult fk = forward_kinematics(true_geometry, ik.theta_rad, cmd);
      ASSERT_TRUE(fk.converged);
      commanded.push_back(cmd);
      reached.push_back(fk.pose);
      check.push_back(render_frame(c.cfg, fk.pose, 620 + check.size()));
    }
  DetectorConfig det;
  det.gain_e_per_dn = c.cfg.sensor.gain_e_per_dn;
  const StageCalibrationResult r =
      calibrate_stage(true_camera_calibration(c.cfg), c.plate, plate, home, check, det, false);
  expect_stage_close(r.stage, true_stage_calibration(c.cfg), "stage driven by a wrong model");
  VisionModel model{true_camera_calibration(c.cfg), r.stage, MeasureConfig{}};
  model.config.detector.gain_e_per_dn = det.gain_e_per_dn;
  double worst_model_error_mm = 0, worst_measure_um = 0;
  for (size_t k = 0; k < check.size(); ++k) {
    MeasureState st;
    const Measurement m = measure_frame(check[k], model, st);
    ASSERT_EQ(m.status, MeasureStatus::ok);
    worst_model_error_mm = std::max(worst_model_error_mm, std::hypot(reached[k].x_mm - commanded[k].x_mm,
                                                                      reached[k].y_mm - commanded[k].y_mm));
    worst_measure_um = std::max(worst_measure_um, std::hypot(m.X_stage_platform.x_mm - reached[k].x_mm,
                                                             m.X_stage_platform.y_mm - reached[k].y_mm) * 1e3);
  }
  // The naive hand-eye: the affine map fitted from pixels to *commanded* LED positions.
  Eigen::MatrixXd X(3 * long(check.size()), 3), Y(3 * long(check.size()), 2);
  for (size_t k = 0; k < check.size(); ++k) {
    MeasureState st;
    const Measurement m = measure_frame(check[k], model, st);
    const auto want = marker_stage_truth(c.cfg, commanded[k]);
    for (size_t i = 0; i < 3; ++i) {
      X.row(long(3 * k + i)) << m.marker[i].p_undist_px.x(), m.marker[i].p_undist_px.y(), 1;
      Y.row(long(3 * k + i)) << want[i].x(), want[i].y();
    }
  }
  StageCalibration naive = r.stage;
  naive.pixel_to_stage = X.colPivHouseholderQr().solve(Y).transpose();
  naive.has_homography = false;
  double naive_um = 0;
  for (int v = 0; v <= 2048; v += 512)
    for (int u = 0; u <= 2048; u += 512)
      naive_um = std::max(naive_um, (pixel_to_stage(naive, Eigen::Vector2d(u, v)) -
                                     pixel_to_stage(true_stage_calibration(c.cfg), Eigen::Vector2d(u, v))).norm() * 1e3);
  std::printf("control model error up to %.3f mm at the check poses; measured pose within %.3f um of the "
              "true pose; layout rigid-fit residual %.3f um; a hand-eye fit to commanded poses is off by "
              "up to %.1f um\n", worst_model_error_mm, worst_measure_um, r.stage.layout_residual_rms_mm * 1e3, naive_um);
  EXPECT_GT(worst_model_error_mm, 0.1);   // the control model is really wrong
  EXPECT_LT(worst_measure_um, 2.0);       // single frames: noise ~0.35 um per axis
  EXPECT_GT(naive_um, 100.0);             // and the naive method would have absorbed it
  EXPECT_LT(r.stage.layout_residual_rms_mm, 1e-3);
}

}  // namespace
}  // namespace rrr::vision

namespace rrr::vision {
namespace {

// A camera tilted 0.3 deg from the stage normal: eq. 11's affine map is off by tens of
// micrometres at the edge of the square; the plate's homography keeps the pose within 1 um.
// The plate one builds first, three LEDs 120 deg apart on a circle, through `rrr calibrate
// stage`'s path: its sides are equal, so the canonical order is the noise's, and every home
// frame must keep the first one's (averaging across orders would mix LEDs). The layout is the
// truth's up to which LED is called marker 1; the check frames at +-8 deg are identified by the
// rotation range; the range is written into the result.
TEST(StageCalibration, EquilateralPlateWithTheRotationRange) {
  RenderConfig cfg = default_render_config();
  cfg.scene.marker_layout_mm = {{0, 15}, {-15 * std::sqrt(3.0) / 2, -7.5}, {15 * std::sqrt(3.0) / 2, -7.5}};
  const double deg = 3.14159265358979323846 / 180;
  DotPlate dp;
  const std::vector<cv::Mat> plate{render_dot_plate(cfg, dp, 81), render_dot_plate(cfg, dp, 82)};
  std::vector<cv::Mat> home, check;
  for (int k = 0; k < 8; ++k) home.push_back(render_frame(cfg, {0, 0, 0}, 600 + std::uint64_t(k)));
  const Pose poses[2] = {{40, -30, 8 * deg}, {-55, 20, -8 * deg}};
  for (int k = 0; k < 2; ++k) check.push_back(render_frame(cfg, poses[k], 700 + std::uint64_t(k)));
  DetectorConfig det;
  det.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  const StageCalibrationResult r =
      calibrate_stage(true_camera_calibration(cfg), PlateSpec{}, plate, home, check, det, false, -10, 10);
  EXPECT_EQ(r.stage.phi_min_deg, -10.0);
  EXPECT_EQ(r.stage.phi_max_deg, 10.0);
  ASSERT_EQ(r.check_residual_rms_mm.size(), 2u);
  double worst_um = 0;
  for (size_t k = 0; k < 3; ++k) {
    double nearest = 1e9;
    for (const auto& t : cfg.scene.marker_layout_mm) nearest = std::min(nearest, (r.stage.marker_layout_mm[k] - t).norm());
    worst_um = std::max(worst_um, nearest * 1e3);
  }
  std::printf("equilateral plate: layout within %.3f um of the truth, check residuals %.3f, %.3f um\n", worst_um,
              r.check_residual_rms_mm[0] * 1e3, r.check_residual_rms_mm[1] * 1e3);
  EXPECT_LT(worst_um, 0.5);
  // The pose does not depend on which LED is called marker 1: 2 um on one frame.
  VisionModel model{r.camera, r.stage, MeasureConfig{}};
  model.config.detector = det;
  MeasureState st;
  const Measurement m = measure_frame(render_frame(cfg, poses[0], 800), model, st);
  ASSERT_EQ(m.status_text(), "ok");
  EXPECT_LT(std::hypot(m.X_stage_platform.x_mm - poses[0].x_mm, m.X_stage_platform.y_mm - poses[0].y_mm), 2e-3);
  EXPECT_NEAR(m.X_stage_platform.phi_rad, poses[0].phi_rad, 1e-4);
  // Without the range the check frames cannot be told apart, and the calibration says so.
  try {
    calibrate_stage(true_camera_calibration(cfg), PlateSpec{}, plate, home, check, det, false);
    ADD_FAILURE() << "calibrated without the range";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("check frame 0: no_pose: ambiguous (3 layout matches)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(calibrate_stage(true_camera_calibration(cfg), PlateSpec{}, plate, home, check, det, false, 5, 10),
               std::runtime_error);
}

TEST(StageCalibration, TiltedCameraIsTakenUpByTheHomography) {
  RenderConfig cfg = default_render_config();
  cfg.mount.tilt_x_rad = 0.3 * 3.14159265358979 / 180;
  cfg.mount.tilt_y_rad = -0.2 * 3.14159265358979 / 180;
  DotPlate dp;
  std::vector<cv::Mat> plate{render_dot_plate(cfg, dp, 1), render_dot_plate(cfg, dp, 2)};
  std::vector<cv::Mat> home;
  for (int k = 0; k < 4; ++k) home.push_back(render_frame(cfg, {0.2, 0.1, 0}, 10 + std::uint64_t(k)));
  DetectorConfig det;
  det.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  const StageCalibrationResult r = calibrate_stage(true_camera_calibration(cfg), PlateSpec{}, plate, home, {}, det, false);
  VisionModel model{true_camera_calibration(cfg), r.stage, MeasureConfig{}};
  model.config.detector.gain_e_per_dn = det.gain_e_per_dn;
  ASSERT_TRUE(r.stage.has_homography);
  const double with_h = worst_pose_error_um(cfg, model);
  model.stage.has_homography = false;  // the 2x3 pixel_to_stage alone
  const double affine = worst_pose_error_um(cfg, model);
  std::printf("tilted camera (0.3, -0.2 deg): plate residual RMS %.3f um; worst pose error %.3f um with the "
              "homography, %.1f um with the affine pixel_to_stage alone\n",
              r.stage.plate_residual_rms_mm * 1e3, with_h, affine);
  EXPECT_LE(with_h, 1.0);
  EXPECT_GT(affine, 10.0);
}

}  // namespace
}  // namespace rrr::vision
