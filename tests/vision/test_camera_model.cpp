// The camera model against OpenCV's own projection, the Newton undistortion, and the file.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include <opencv2/calib3d.hpp>

#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

TEST(CameraModel, ProjectionMatchesOpenCvProjectPoints) {
  CameraCalibration cam = default_render_config().camera;
  cam.dist = {-0.05, 0.01, 2e-4, -1e-4, 0.003};
  std::vector<cv::Point3d> pts;
  for (double x = -0.4; x <= 0.4; x += 0.1)
    for (double y = -0.4; y <= 0.4; y += 0.1) pts.emplace_back(x, y, 1.0);
  std::vector<cv::Point2d> out;
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx_px, 0, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1);
  cv::Mat D(5, 1, CV_64F, cam.dist.data());
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, out);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d p = project_normalized(cam, {pts[i].x, pts[i].y});
    EXPECT_NEAR(p.x(), out[i].x, 1e-9);
    EXPECT_NEAR(p.y(), out[i].y, 1e-9);
  }
}

TEST(CameraModel, UndistortionInvertsDistortionOverTheWholeFrame) {
  const CameraCalibration cam = default_render_config().camera;
  double worst = 0;
  for (int v = 0; v <= 2048; v += 128)
    for (int u = 0; u <= 2048; u += 128) {
      const Eigen::Vector2d p(u, v);
      const Eigen::Vector2d back = project_normalized(cam, normalize_pixel(cam, p));
      worst = std::max(worst, (back - p).norm());
    }
  EXPECT_LT(worst, 1e-9);
  // The distortion being corrected is large enough to matter: 17.8 px at the corner.
  const Eigen::Vector2d corner(0, 0);
  EXPECT_NEAR((undistort_pixel(cam, corner) - corner).norm(), 17.8, 0.1);
}

TEST(CameraModel, FileRoundTripsAndNamesMissingKeys) {
  const auto dir = std::filesystem::temp_directory_path() / "rrr_test_camera_model";
  std::filesystem::create_directories(dir);
  CameraCalibration cam = default_render_config().camera;
  cam.avg_reprojection_error_px = 0.123;
  save_camera_calibration(cam, (dir / "cam.yaml").string());
  const CameraCalibration b = load_camera_calibration((dir / "cam.yaml").string());
  EXPECT_EQ(b.image_width, 2048);
  EXPECT_DOUBLE_EQ(b.fx_px, cam.fx_px);
  EXPECT_DOUBLE_EQ(b.cy_px, cam.cy_px);
  EXPECT_DOUBLE_EQ(b.dist[2], cam.dist[2]);
  EXPECT_DOUBLE_EQ(b.avg_reprojection_error_px, 0.123);
  {
    cv::FileStorage fs((dir / "bad.yaml").string(), cv::FileStorage::WRITE);
    fs << "image_width" << 2048 << "image_height" << 2048;
  }
  try {
    load_camera_calibration((dir / "bad.yaml").string());
    FAIL() << "expected a missing-key error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rrr::vision
