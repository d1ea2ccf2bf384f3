#include "rrr/vision/camera_model.hpp"

#include "calibration_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

namespace rrr::vision {

Eigen::Vector2d distort_normalized(const CameraCalibration& cam, const Eigen::Vector2d& xn) {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const auto& d = cam.dist;
  const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
          y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y};
}

Eigen::Vector2d project_normalized(const CameraCalibration& cam, const Eigen::Vector2d& xn) {
  const Eigen::Vector2d xd = distort_normalized(cam, xn);
  return {cam.fx_px * xd.x() + cam.cx_px, cam.fy_px * xd.y() + cam.cy_px};
}

Eigen::Vector2d normalize_pixel(const CameraCalibration& cam, const Eigen::Vector2d& p_image_px) {
  const Eigen::Vector2d xd{(p_image_px.x() - cam.cx_px) / cam.fx_px,
                           (p_image_px.y() - cam.cy_px) / cam.fy_px};
  const auto& d = cam.dist;
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 20; ++it) {
    const double u = x.x(), v = x.y();
    const double r2 = u * u + v * v;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dradial_dr2 = d[0] + r2 * (2 * d[1] + 3 * r2 * d[4]);
    const Eigen::Vector2d f = distort_normalized(cam, x) - xd;
    Eigen::Matrix2d J;
    J(0, 0) = radial + u * dradial_dr2 * 2 * u + 2 * d[2] * v + d[3] * 6 * u;
    J(0, 1) = u * dradial_dr2 * 2 * v + 2 * d[2] * u + d[3] * 2 * v;
    J(1, 0) = v * dradial_dr2 * 2 * u + d[2] * 2 * u + 2 * d[3] * v;
    J(1, 1) = radial + v * dradial_dr2 * 2 * v + d[2] * 6 * v + 2 * d[3] * u;
    const Eigen::Vector2d step = J.inverse() * f;
    x -= step;
    if (step.norm() < 1e-15) break;
  }
  return x;
}

Eigen::Vector2d undistort_pixel(const CameraCalibration& cam, const Eigen::Vector2d& p_image_px) {
  const Eigen::Vector2d x = normalize_pixel(cam, p_image_px);
  return {cam.fx_px * x.x() + cam.cx_px, cam.fy_px * x.y() + cam.cy_px};
}

// load_camera_calibration and save_camera_calibration: calibration_file.cpp.

}  // namespace rrr::vision
