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

namespace {
CameraCalibration read_camera_calibration(const std::string& path) {
  cv::FileStorage fs = detail::open_calibration_file(path, "camera calibration");
  auto need = [&](const char* key) {
    cv::FileNode n = fs[key];
    if (n.empty()) throw std::runtime_error(path + ": missing key '" + key + "'");
    return n;
  };
  CameraCalibration cam;
  cam.image_width = static_cast<int>(need("image_width"));
  cam.image_height = static_cast<int>(need("image_height"));
  auto need_matrix = [&](const char* key) {
    cv::FileNode n = need(key);
    detail::check_matrix_node(n, path, key);
    return n;
  };
  cv::Mat K, D;
  need_matrix("camera_matrix") >> K;
  need_matrix("distortion_coefficients") >> D;
  if (K.rows != 3 || K.cols != 3) throw std::runtime_error(path + ": camera_matrix is not 3x3");
  if (D.total() < 4 || D.total() > 5 || (D.rows != 1 && D.cols != 1))
    throw std::runtime_error(path + ": distortion_coefficients must have 4 or 5 entries");
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  cam.fx_px = K.at<double>(0, 0);
  cam.fy_px = K.at<double>(1, 1);
  cam.cx_px = K.at<double>(0, 2);
  cam.cy_px = K.at<double>(1, 2);
  for (size_t i = 0; i < D.total(); ++i) cam.dist[i] = D.at<double>(static_cast<int>(i));
  cv::FileNode e = fs["avg_reprojection_error"];
  cam.avg_reprojection_error_px = e.empty() ? 0.0 : static_cast<double>(e);
  cv::FileNode g = fs["sensor_gain_e_per_dn"];
  cam.gain_e_per_dn = g.empty() ? 0.0 : static_cast<double>(g);
  if (cam.image_width <= 0 || cam.image_height <= 0 || !(cam.fx_px > 0) || !(cam.fy_px > 0))
    throw std::runtime_error(path + ": image size and focal lengths must be positive");
  return cam;
}
}  // namespace

CameraCalibration load_camera_calibration(const std::string& path) {
  CameraCalibration cam;
  detail::report_malformed(path, "camera calibration", [&] { cam = read_camera_calibration(path); });
  return cam;
}

void save_camera_calibration(const CameraCalibration& cam, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write camera calibration");
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx_px, 0, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1);
  cv::Mat D(5, 1, CV_64F);
  for (int i = 0; i < 5; ++i) D.at<double>(i) = cam.dist[static_cast<size_t>(i)];
  fs << "image_width" << cam.image_width << "image_height" << cam.image_height
     << "camera_matrix" << K << "distortion_coefficients" << D
     << "avg_reprojection_error" << cam.avg_reprojection_error_px;
  if (cam.gain_e_per_dn > 0) fs << "sensor_gain_e_per_dn" << cam.gain_e_per_dn;
}

}  // namespace rrr::vision
