// The camera's intrinsics and lens distortion (OpenCV's 5-coefficient model), the maps between
// distorted and undistorted pixels, and the camera calibration file. Pure functions over a
// const model; never touches an image and never reads a file outside load/save.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace rrr::vision {

// Pixel convention (OpenCV's): pixel (i, j) is centred on u_px = i, v_px = j; u right, v down.
struct CameraCalibration {
  int image_width = 2048;
  int image_height = 2048;
  double fx_px = 1, fy_px = 1;       // focal length in pixels
  double cx_px = 0, cy_px = 0;       // principal point
  // k1, k2, p1, p2, k3 of OpenCV: x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
  std::array<double, 5> dist{};
  double avg_reprojection_error_px = 0;  // RMS of the calibration that produced it (0 if exact)
  // Sensor gain, e- per count, when known (key sensor_gain_e_per_dn; 0 = unknown). Not part of
  // the intrinsics: the centroid's noise weights use it (DetectorConfig::gain_e_per_dn).
  double gain_e_per_dn = 0;
  // The ADC's bit depth when it is not the image container's (key sensor_bit_depth, 1..16;
  // 0 = the container's): a 12-bit sensor delivers 0..4095 in 16-bit images
  // (DetectorConfig::sensor_bits).
  int sensor_bits = 0;
};

// Normalized (ideal pinhole) coordinates -> distorted normalized coordinates.
Eigen::Vector2d distort_normalized(const CameraCalibration& cam, const Eigen::Vector2d& xn);
// Normalized ray (x/z, y/z) -> distorted pixel on the sensor.
Eigen::Vector2d project_normalized(const CameraCalibration& cam, const Eigen::Vector2d& xn);
// Distorted pixel -> normalized ray, by Newton on the distortion model (converges to 1e-14 in
// a few steps over the whole 2048 x 2048 frame for the lenses this stage uses).
Eigen::Vector2d normalize_pixel(const CameraCalibration& cam, const Eigen::Vector2d& p_image_px);
// Distorted pixel -> undistorted pixel (the pinhole pixel with the same fx, fy, cx, cy): the
// coordinates pixel_to_stage of the stage calibration applies to.
Eigen::Vector2d undistort_pixel(const CameraCalibration& cam, const Eigen::Vector2d& p_image_px);

// OpenCV FileStorage YAML with the keys of OpenCV's calibration sample: image_width,
// image_height, camera_matrix (3x3), distortion_coefficients (5x1), avg_reprojection_error;
// plus the optional sensor_gain_e_per_dn and sensor_bit_depth.
// Throws std::runtime_error naming the file and the key on any missing or malformed entry.
CameraCalibration load_camera_calibration(const std::string& path);
void save_camera_calibration(const CameraCalibration& cam, const std::string& path);

}  // namespace rrr::vision
