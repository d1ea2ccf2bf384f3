// Camera and stage calibration files with one fault each: missing fields, NaN, infinities,
// negative or zero values, matrices of the wrong size or type, unknown and repeated keys, and the
// texts that hung OpenCV's YAML parser. Each is refused with a std::runtime_error naming the file
// and the field; the files the project writes still load, exactly.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::vision {
namespace {

// As cv::FileStorage writes them.
const std::string kCamera = R"(%YAML:1.0
---
image_width: 2048
image_height: 1536
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 4000., 0., 1024.5, 0., 4100., 768.25, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.0000000000000001e-01, 2.0000000000000000e-02,
       1.0000000000000000e-03, -2.0000000000000000e-03, 3.0000000000000001e-03 ]
avg_reprojection_error: 1.2e-01
sensor_gain_e_per_dn: 2.5
)";

const std::string kStage = R"(%YAML:1.0
---
# [x_mm y_mm]^T = pixel_to_stage [u v 1]^T, undistorted pixel, marker plane
pixel_to_stage: !!opencv-matrix
   rows: 2
   cols: 3
   dt: d
   data: [ 1.0e-01, 1.0e-03, -103., 2.0e-03, -1.0e-01, 100. ]
# LEDs in the platform frame, mm, in measurement order
marker_layout: !!opencv-matrix
   rows: 3
   cols: 2
   dt: d
   data: [ -9.5, -7., -9.5, 14., 19., -7. ]
stage_homography: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.0e-01, 1.0e-03, -103., 2.0e-03, -1.0e-01, 100., 1.0e-07, 0., 1. ]
mm_per_px: 1.0000e-01
reference: "dot plate 19x19 pitch 10.000000 mm: origin its centre dot, +x its rows"
plate_residual_rms_mm: 1.5e-04
layout_residual_rms_mm: 2.5e-04
plate_dots: 361
layout_frames: 4
)";

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p == std::string::npos) {
    ADD_FAILURE() << "pattern not found: " << from;
    return s;
  }
  return s.replace(p, from.size(), to);
}

class CalibrationFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("rrr_calibration_files_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  // Loads `text` with `load`; expects a std::runtime_error naming the file and every needle.
  template <class Load>
  void expect_refused(Load&& load, const std::string& text, std::initializer_list<std::string> needles) {
    const std::string p = write("bad.yaml", text);
    try {
      load(p);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(p + ": ", 0), 0u) << msg << " does not start with " << p;
      for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << msg << " lacks \"" << n << "\"";
    }
  }
  void camera_refused(const std::string& text, std::initializer_list<std::string> needles) {
    expect_refused([](const std::string& p) { return load_camera_calibration(p); }, text, needles);
  }
  void stage_refused(const std::string& text, std::initializer_list<std::string> needles) {
    expect_refused([](const std::string& p) { return load_stage_calibration(p); }, text, needles);
  }

  std::filesystem::path dir_;
};

// ---- files that must load ----

TEST_F(CalibrationFiles, OpenCvTextLoadsWithEveryValue) {
  const CameraCalibration c = load_camera_calibration(write("camera.yaml", kCamera));
  EXPECT_EQ(c.image_width, 2048);
  EXPECT_EQ(c.image_height, 1536);
  EXPECT_EQ(c.fx_px, 4000.0);
  EXPECT_EQ(c.fy_px, 4100.0);
  EXPECT_EQ(c.cx_px, 1024.5);
  EXPECT_EQ(c.cy_px, 768.25);
  EXPECT_EQ(c.dist[0], -0.1);
  EXPECT_EQ(c.dist[4], 3.0000000000000001e-03);
  EXPECT_EQ(c.avg_reprojection_error_px, 0.12);
  EXPECT_EQ(c.gain_e_per_dn, 2.5);
  const StageCalibration s = load_stage_calibration(write("stage.yaml", kStage));
  EXPECT_EQ(s.pixel_to_stage(0, 2), -103.0);
  EXPECT_EQ(s.pixel_to_stage(1, 0), 2.0e-03);
  ASSERT_EQ(s.marker_layout_mm.size(), 3u);
  EXPECT_EQ(s.marker_layout_mm[2].x(), 19.0);
  EXPECT_EQ(s.marker_layout_mm[1].y(), 14.0);
  EXPECT_TRUE(s.has_homography);
  EXPECT_EQ(s.homography(2, 0), 1.0e-07);
  EXPECT_EQ(s.reference, "dot plate 19x19 pitch 10.000000 mm: origin its centre dot, +x its rows");
  EXPECT_EQ(s.plate_dots, 361);
  EXPECT_EQ(s.layout_frames, 4);
  EXPECT_EQ(s.layout_residual_rms_mm, 2.5e-04);
  // Written before the rotation range was: the whole turn, which measures as the file always has.
  EXPECT_EQ(s.phi_min_deg, -180.0);
  EXPECT_EQ(s.phi_max_deg, 180.0);
  const StageCalibration r = load_stage_calibration(
      write("range.yaml", replace_once(kStage, "mm_per_px:", "phi_range_deg: [ -7.5, 12.25 ]\nmm_per_px:")));
  EXPECT_EQ(r.phi_min_deg, -7.5);
  EXPECT_EQ(r.phi_max_deg, 12.25);
}

// A stage file without phi_range_deg (as every file written before it) still measures the
// default scene's plate, whose sides differ, exactly as a file with the full turn does.
TEST_F(CalibrationFiles, StageFileWithoutTheRotationRangeStillMeasures) {
  const RenderConfig cfg = default_render_config();
  save_stage_calibration(true_stage_calibration(cfg), (dir_ / "s.yaml").string());
  std::ifstream in(dir_ / "s.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), old;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (line.find("phi_range_deg") == std::string::npos && line.find("rotation range") == std::string::npos)
      old += line + "\n";
  ASSERT_NE(old.size(), text.size());
  VisionModel model{true_camera_calibration(cfg), load_stage_calibration(write("old.yaml", old)), MeasureConfig{}};
  model.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  EXPECT_EQ(model.stage.phi_min_deg, -180.0);
  const Pose pose{-33, 41, 0.3};
  MeasureState st;
  const Measurement m = measure_frame(render_frame(cfg, pose, 21), model, st);
  ASSERT_EQ(m.status_text(), "ok");
  EXPECT_LT(std::hypot(m.X_stage_platform.x_mm - pose.x_mm, m.X_stage_platform.y_mm - pose.y_mm), 2e-3);
}

TEST_F(CalibrationFiles, WhatTheWritersWriteReadsBackBitForBit) {
  CameraCalibration cam = default_render_config().camera;
  cam.dist = {-0.123456789012345, 0.0234567890123456, 1e-4, -2e-4, 3.3e-3};
  cam.gain_e_per_dn = 0.37;
  cam.sensor_bits = 12;
  cam.avg_reprojection_error_px = 0.0987654321;
  save_camera_calibration(cam, (dir_ / "c.yaml").string());
  const CameraCalibration c = load_camera_calibration((dir_ / "c.yaml").string());
  EXPECT_EQ(c.sensor_bits, 12);
  EXPECT_EQ(c.fx_px, cam.fx_px);
  EXPECT_EQ(c.cy_px, cam.cy_px);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(c.dist[i], cam.dist[i]) << i;
  EXPECT_EQ(c.gain_e_per_dn, 0.37);
  EXPECT_EQ(c.avg_reprojection_error_px, 0.0987654321);

  StageCalibration st = true_stage_calibration(default_render_config());
  st.homography << 0.1, 1e-3, -100, 2e-3, -0.1, 100, 3e-7, -2e-7, 1;
  st.has_homography = true;
  st.reference = "plate: \"quoted\", colon: yes # not a comment";
  st.plate_dots = 361;
  save_stage_calibration(st, (dir_ / "s.yaml").string());
  const StageCalibration s = load_stage_calibration((dir_ / "s.yaml").string());
  EXPECT_EQ(s.pixel_to_stage, st.pixel_to_stage);
  EXPECT_EQ(s.homography, st.homography);
  ASSERT_EQ(s.marker_layout_mm.size(), st.marker_layout_mm.size());
  for (size_t i = 0; i < s.marker_layout_mm.size(); ++i) EXPECT_EQ(s.marker_layout_mm[i], st.marker_layout_mm[i]);
  EXPECT_EQ(s.reference, st.reference);
  EXPECT_EQ(s.plate_dots, 361);
  EXPECT_EQ(s.phi_min_deg, -180.0);
  EXPECT_EQ(s.phi_max_deg, 180.0);
  st.phi_min_deg = -10.123456789012345;
  st.phi_max_deg = 0.1;
  save_stage_calibration(st, (dir_ / "s2.yaml").string());
  const StageCalibration s2 = load_stage_calibration((dir_ / "s2.yaml").string());
  EXPECT_EQ(s2.phi_min_deg, st.phi_min_deg);
  EXPECT_EQ(s2.phi_max_deg, st.phi_max_deg);
}

TEST_F(CalibrationFiles, FourDistortionCoefficientsAndNoHeaderLoad) {
  std::string t = replace_once(kCamera, "rows: 5\n   cols: 1", "rows: 1\n   cols: 4");
  t = replace_once(t, ", 3.0000000000000001e-03 ]", " ]");
  t = replace_once(t, "%YAML:1.0\n---\n", "");
  const CameraCalibration c = load_camera_calibration(write("c4.yaml", t));
  EXPECT_EQ(c.dist[3], -2e-3);
  EXPECT_EQ(c.dist[4], 0.0);
}

// ---- camera: one fault each ----

TEST_F(CalibrationFiles, CameraMissingFieldsAreNamed) {
  camera_refused(replace_once(kCamera, "image_width: 2048\n", ""), {"field 'image_width': missing"});
  camera_refused(replace_once(kCamera, "image_height: 1536\n", ""), {"field 'image_height': missing"});
  camera_refused(kCamera.substr(0, kCamera.find("camera_matrix")) + kCamera.substr(kCamera.find("distortion_")),
                 {"field 'camera_matrix': missing"});
  camera_refused(kCamera.substr(0, kCamera.find("distortion_")) + "avg_reprojection_error: 0.1\n",
                 {"field 'distortion_coefficients': missing"});
  camera_refused(replace_once(kCamera, "   dt: d\n   data: [ 4000.", "   data: [ 4000."),
                 {"field 'camera_matrix': matrix without 'dt'"});
  camera_refused(replace_once(kCamera, "   rows: 3\n", ""), {"field 'camera_matrix': matrix without 'rows'"});
}

TEST_F(CalibrationFiles, CameraNanAndInfinityAreNamed) {
  camera_refused(replace_once(kCamera, "1.0000000000000000e-03", ".nan"),
                 {"field 'distortion_coefficients' [2]: not finite"});
  camera_refused(replace_once(kCamera, "-1.0000000000000001e-01", "-.inf"),
                 {"field 'distortion_coefficients' [0]: not finite"});
  camera_refused(replace_once(kCamera, "1024.5", ".inf"), {"field 'camera_matrix' [0][2]: not finite"});
  camera_refused(replace_once(kCamera, "768.25", ".NaN"), {"field 'camera_matrix' [1][2]: not finite"});
  camera_refused(replace_once(kCamera, "4100.", ".nan"), {"field 'camera_matrix' [1][1]: not finite"});
  camera_refused(replace_once(kCamera, "4000.", "1e999"), {"field 'camera_matrix' [0][0]"});
  camera_refused(replace_once(kCamera, "avg_reprojection_error: 1.2e-01", "avg_reprojection_error: .nan"),
                 {"field 'avg_reprojection_error': not finite"});
  camera_refused(replace_once(kCamera, "sensor_gain_e_per_dn: 2.5", "sensor_gain_e_per_dn: .inf"),
                 {"field 'sensor_gain_e_per_dn': not finite"});
  // OpenCV's own spelling of NaN, which its writer emits.
  camera_refused(replace_once(kCamera, "2.0000000000000000e-02", ".Nan"), {"field 'distortion_coefficients' [1]"});
}

TEST_F(CalibrationFiles, CameraNegativeOrZeroValuesAreNamed) {
  camera_refused(replace_once(kCamera, "4000.", "-4000."), {"field 'camera_matrix' [0][0]", "fx_px", "positive"});
  camera_refused(replace_once(kCamera, "4100.", "0."), {"field 'camera_matrix' [1][1]", "fy_px", "positive"});
  camera_refused(replace_once(kCamera, "image_width: 2048", "image_width: -2048"),
                 {"field 'image_width': -2048 is outside [1, 65536]"});
  camera_refused(replace_once(kCamera, "image_height: 1536", "image_height: 0"), {"field 'image_height'"});
  camera_refused(replace_once(kCamera, "image_height: 1536", "image_height: 1536.5"),
                 {"field 'image_height': not an integer"});
  camera_refused(replace_once(kCamera, "avg_reprojection_error: 1.2e-01", "avg_reprojection_error: -0.1"),
                 {"field 'avg_reprojection_error': negative"});
  camera_refused(replace_once(kCamera, "sensor_gain_e_per_dn: 2.5", "sensor_gain_e_per_dn: -1"),
                 {"field 'sensor_gain_e_per_dn': negative"});
  for (const char* bad : {"12.5", "17", "-8"})
    camera_refused(replace_once(kCamera, "sensor_gain_e_per_dn: 2.5", std::string("sensor_gain_e_per_dn: 2.5\nsensor_bit_depth: ") + bad),
                   {"field 'sensor_bit_depth': must be a whole number of bits, 1..16"});
}

TEST_F(CalibrationFiles, CameraMatricesOfTheWrongSizeOrTypeAreNamed) {
  camera_refused(replace_once(kCamera, "rows: 3\n   cols: 3", "rows: 2\n   cols: 3"),
                 {"field 'camera_matrix'", "data has 9 numbers", "needs 6"});
  camera_refused(replace_once(replace_once(kCamera, "rows: 3\n   cols: 3", "rows: 2\n   cols: 3"), ", 0., 0., 1. ]", " ]"),
                 {"field 'camera_matrix': is 2x3, expected 3x3"});
  camera_refused(replace_once(kCamera, "rows: 3\n   cols: 3", "rows: 1000000\n   cols: 1000000"),
                 {"field 'camera_matrix': rows is not an integer in [1, 1024]"});
  camera_refused(replace_once(kCamera, "rows: 5\n   cols: 1", "rows: 8\n   cols: 1"),
                 {"field 'distortion_coefficients'", "needs 8"});
  camera_refused(replace_once(replace_once(kCamera, "rows: 5\n   cols: 1", "rows: 6\n   cols: 1"), "3.0000000000000001e-03 ]",
                              "3.0000000000000001e-03, 0. ]"),
                 {"field 'distortion_coefficients': is 6x1, expected a 1xN or Nx1 vector, N in [4, 5]"});
  camera_refused(replace_once(kCamera, "   dt: d\n   data: [ 4000.", "   dt: u\n   data: [ 4000."),
                 {"field 'camera_matrix': dt 'u' is not d or f"});
  camera_refused(replace_once(kCamera, "   dt: d\n   data: [ 4000.", "   dt: 3d\n   data: [ 4000."),
                 {"field 'camera_matrix': dt '3d'"});
  camera_refused(replace_once(kCamera, "data: [ 4000., 0., 1024.5", "data: [ [4000.], 0., 1024.5"),
                 {"field 'camera_matrix' [0][0]: not a number"});
  camera_refused(replace_once(kCamera, "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data:",
                              "camera_matrix:"),
                 {"field 'camera_matrix': not an !!opencv-matrix"});
  camera_refused(replace_once(kCamera, "1024.5, 0.,", "1024.5, 0.5,"), {"field 'camera_matrix' [1][0]: must be 0"});
  camera_refused(replace_once(kCamera, "4000., 0.,", "4000., 3.,"), {"field 'camera_matrix' [0][1]: skew must be 0"});
  camera_refused(replace_once(kCamera, "0., 0., 1. ]", "0., 0., 2. ]"), {"field 'camera_matrix' [2][2]: must be 1"});
}

TEST_F(CalibrationFiles, CameraRepeatedKeysAndNonYamlAreRefused) {
  camera_refused(kCamera + "image_width: 640\n", {"field 'image_width': given twice"});
  camera_refused("%YAML:1.0\n---\n[1, 2, 3]\n", {"not a mapping"});
  camera_refused("%YAML:1.0\n", {"not a mapping"});
  camera_refused("image_width: [unclosed\n", {"not an OpenCV YAML camera calibration"});
  camera_refused(std::string("image_width: 2048\0\n", 19), {"NUL"});
}

// ---- stage: one fault each ----

TEST_F(CalibrationFiles, StageMissingFieldsAreNamed) {
  stage_refused(kStage.substr(0, kStage.find("# [x_mm")) + kStage.substr(kStage.find("# LEDs")),
                {"field 'pixel_to_stage': missing"});
  stage_refused(kStage.substr(0, kStage.find("# LEDs")) + kStage.substr(kStage.find("stage_homography")),
                {"field 'marker_layout': missing"});
  stage_refused(replace_once(kStage, "   data: [ -9.5", "   dat: [ -9.5"), {"field 'marker_layout'", "'dat'"});
}

TEST_F(CalibrationFiles, StageNanAndInfinityAreNamed) {
  stage_refused(replace_once(kStage, "-103., 2.0e-03", ".nan, 2.0e-03"), {"field 'pixel_to_stage' [0][2]: not finite"});
  stage_refused(replace_once(kStage, "[ -9.5, -7., -9.5, 14.", "[ -9.5, -7., .inf, 14."),
                {"field 'marker_layout' [1][0]: not finite"});
  stage_refused(replace_once(kStage, "1.0e-07, 0., 1. ]", "1.0e-07, .nan, 1. ]"),
                {"field 'stage_homography' [2][1]: not finite"});
  stage_refused(replace_once(kStage, "layout_residual_rms_mm: 2.5e-04", "layout_residual_rms_mm: .inf"),
                {"field 'layout_residual_rms_mm': not finite"});
  stage_refused(replace_once(kStage, "mm_per_px: 1.0000e-01", "mm_per_px: .nan"), {"field 'mm_per_px': not finite"});
}

TEST_F(CalibrationFiles, StageNegativeOrDegenerateValuesAreNamed) {
  stage_refused(replace_once(kStage, "plate_residual_rms_mm: 1.5e-04", "plate_residual_rms_mm: -1.5e-04"),
                {"field 'plate_residual_rms_mm': negative"});
  stage_refused(replace_once(kStage, "mm_per_px: 1.0000e-01", "mm_per_px: -0.1"), {"field 'mm_per_px': must be positive"});
  stage_refused(replace_once(kStage, "plate_dots: 361", "plate_dots: -1"), {"field 'plate_dots'", "outside"});
  stage_refused(replace_once(kStage, "[ 1.0e-01, 1.0e-03, -103., 2.0e-03, -1.0e-01, 100. ]",
                             "[ 1., 2., -103., 2., 4., 100. ]"),
                {"field 'pixel_to_stage': singular"});
  stage_refused(replace_once(kStage, "[ -9.5, -7., -9.5, 14., 19., -7. ]", "[ -9.5, -7., -9.5, -7., 19., -7. ]"),
                {"field 'marker_layout' [1]: the same position as marker [0]"});
}

TEST_F(CalibrationFiles, StageRotationRangeFaultsAreNamed) {
  auto with = [](const std::string& range) {
    return replace_once(kStage, "mm_per_px:", "phi_range_deg: " + range + "\nmm_per_px:");
  };
  stage_refused(with("[ 1., 10. ]"), {"field 'phi_range_deg' [0]: the minimum must lie in [-180, 0] deg", "is 1"});
  stage_refused(with("[ -10., -1. ]"), {"field 'phi_range_deg' [1]: the maximum must lie in [0, 180] deg", "is -1"});
  stage_refused(with("[ -190., 10. ]"), {"field 'phi_range_deg' [0]", "is -190"});
  stage_refused(with("[ -10., 200. ]"), {"field 'phi_range_deg' [1]", "is 200"});
  stage_refused(with("[ -10., .nan ]"), {"field 'phi_range_deg' [1]: not finite"});
  stage_refused(with("[ -10., ten ]"), {"field 'phi_range_deg' [1]: not a number: 'ten'"});
  stage_refused(with("[ -10., 0., 10. ]"), {"field 'phi_range_deg': not a list of 2 numbers"});
  stage_refused(with("10."), {"field 'phi_range_deg': not a list of 2 numbers"});
  stage_refused(with("{ min: -10, max: 10 }"), {"field 'phi_range_deg': not a list of 2 numbers"});
  stage_refused(with("[ -10., 10. ]") + "phi_range_deg: [ -5., 5. ]\n", {"field 'phi_range_deg': given twice"});
}

TEST_F(CalibrationFiles, StageMatricesOfTheWrongSizeAreNamed) {
  stage_refused(replace_once(kStage, "rows: 2\n   cols: 3", "rows: 3\n   cols: 2"),
                {"field 'pixel_to_stage': is 3x2, expected 2x3"});
  stage_refused(replace_once(kStage, "rows: 3\n   cols: 2", "rows: 2\n   cols: 3"),
                {"field 'marker_layout': is 2x3, expected Nx2"});
  stage_refused(replace_once(kStage, "rows: 3\n   cols: 2\n   dt: d\n   data: [ -9.5, -7., -9.5, 14., 19., -7. ]",
                             "rows: 1\n   cols: 2\n   dt: d\n   data: [ -9.5, -7. ]"),
                {"field 'marker_layout': has 1 marker, at least 2"});
  stage_refused(replace_once(kStage, "   data: [ 1.0e-01, 1.0e-03, -103., 2.0e-03, -1.0e-01, 100., 1.0e-07, 0., 1. ]",
                             "   data: [ 1.0e-01, 1.0e-03, -103., 2.0e-03, -1.0e-01, 100. ]"),
                {"field 'stage_homography'", "data has 6 numbers", "needs 9"});
  stage_refused(replace_once(kStage, "   dt: d\n   data: [ -9.5", "   dt: i\n   data: [ -9.5"),
                {"field 'marker_layout': dt 'i' is not d or f"});
}

TEST_F(CalibrationFiles, StageUnknownAndRepeatedKeysAreNamed) {
  stage_refused(replace_once(kStage, "stage_homography:", "stage_homograpy:"), {"field 'stage_homograpy': unknown"});
  stage_refused(kStage + "plate_dots: 12\n", {"field 'plate_dots': given twice"});
}

// ---- the texts that hung cv::FileStorage ----

TEST_F(CalibrationFiles, TheTextThatHungOpenCvsParserIsRefusedQuickly) {
  // Found by fuzz_vision_calibration: OpenCV 4.6's YAML parser loops forever on it (no NUL byte).
  const std::string hang = "%YAML:1.0\n    dt: d@'YAML-\n   :da-\ni:da-\ni1mt";
  const auto t0 = std::chrono::steady_clock::now();
  // yaml-cpp reads it as a mapping of odd keys: the fields are then what is wrong with it.
  camera_refused(hang, {"field 'image_width': missing"});
  stage_refused(hang, {"field 'dt': unknown field of a stage calibration"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST_F(CalibrationFiles, EveryFuzzRegressionSeedLoadsOrIsRefusedNamingTheFile) {
  // The fuzz target's inputs: first byte even = camera loader, odd = stage loader; the rest is
  // the file.
  int seeds = 0;
  for (const auto& e : std::filesystem::directory_iterator(RRR_FUZZ_CALIBRATION_CORPUS)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (data.empty()) continue;
    ++seeds;
    SCOPED_TRACE(e.path().filename().string());
    const std::string p = write("seed.yaml", data.substr(1));
    const auto t0 = std::chrono::steady_clock::now();
    try {
      if ((static_cast<unsigned char>(data[0]) & 1) == 0)
        load_camera_calibration(p);
      else
        load_stage_calibration(p);
    } catch (const std::runtime_error& err) {
      EXPECT_EQ(std::string(err.what()).rfind(p + ": ", 0), 0u) << err.what();
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  }
  EXPECT_GE(seeds, 8);
}

}  // namespace
}  // namespace rrr::vision
