// The synthetic camera: the LED plate of the platform at a true pose, seen through a pinhole
// camera with lens distortion and a physical sensor (shot noise, read noise, full well, gain,
// 8- or 16-bit quantisation), plus the calibration targets. Deterministic for a seed, and any
// sub-window is pixel-for-pixel the same as the full frame. Never used by the measurement.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "rrr/kinematics.hpp"
#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::vision {

// Where the camera sits over the stage. The camera looks down (-z of the stage frame); image u
// runs along stage +x rotated by yaw_rad, image v along stage -y (the image y axis points down).
struct CameraMount {
  double height_mm = 290.9;           // optical centre above the marker plane: 0.1 mm per px
  double x_mm = 0.8, y_mm = -0.5;     // optical centre over this stage point
  double yaw_rad = 0.012;             // about the optical axis
  double tilt_x_rad = 0, tilt_y_rad = 0;  // axis tilt from the stage normal; 0 makes eq. 11 exact
};

struct SensorModel {
  int bit_depth = 8;                  // 8 (CV_8U); 10, 12, 14 or 16 (CV_16U, right-aligned)
  double full_well_e = 10000;         // electrons; charge beyond it is lost
  double gain_e_per_dn = 38;          // electrons per output count: full well lands above
                                      // 255 counts, so the ADC clips first, as on real cameras
  double read_noise_e = 8;            // Gaussian, per pixel
  double black_level_dn = 3;          // offset added before quantisation
};

// A stray reflection or other unwanted bright blob, in image coordinates.
struct StrayBlob {
  double u_px = 0, v_px = 0;
  double flux_e = 2e5;                // total electrons
  double sigma_major_px = 6, sigma_minor_px = 2;  // Gaussian, elongated
  double angle_rad = 0;               // of the major axis from +u
};

struct SceneModel {
  // LEDs in the platform frame (mm). The default is a 21-28-35 mm right triangle, centroid at
  // the origin: the three side lengths differ, so any two markers say which they are.
  std::vector<Eigen::Vector2d> marker_layout_mm;
  double led_sigma_mm = 0.25;         // Gaussian emitter: 1/e^2 diameter 4 sigma = 1 mm
  double led_flux_e = 3.2e5;          // electrons per LED per exposure (peak ~70 % full well)
  double blur_sigma_px = 1.0;         // optics and defocus, Gaussian
  double background_e = 100;          // uniform stage background, electrons per pixel
  double vignetting = 0;              // 0 off; 1 natural cos^4 fall-off
  std::vector<int> hidden_markers;    // 0-based indices of LEDs not drawn
  std::vector<StrayBlob> strays;
};

struct RenderConfig {
  CameraCalibration camera;           // the true camera (and its file, for `rrr render`)
  CameraMount mount;
  SensorModel sensor;
  SceneModel scene;
};

// The paper's camera: 2048 x 2048, 5.5 um pixels, 16 mm lens (fx = fy = 2909.1 px), mild
// barrel distortion, working distance 290.9 mm, 8-bit output.
RenderConfig default_render_config();

// Distorted image position of a point of the marker plane given in the stage frame.
Eigen::Vector2d stage_to_image(const RenderConfig& cfg, const Eigen::Vector2d& p_stage_mm);
// True image positions of every LED (hidden ones included) at the platform pose.
std::vector<Eigen::Vector2d> marker_image_truth(const RenderConfig& cfg, const Pose& X_stage_platform);
// Stage positions of every LED at the pose.
std::vector<Eigen::Vector2d> marker_stage_truth(const RenderConfig& cfg, const Pose& X_stage_platform);
// Gaussian sigma of an LED's image, px (emitter size through the lens, then blur).
double led_sigma_px(const RenderConfig& cfg);

// One frame, 2048 x 2048 (or `roi`, if non-empty: exactly the full frame's pixels there).
// The noise of pixel (u, v) depends only on (seed, u, v): the same seed gives the same frame.
cv::Mat render_frame(const RenderConfig& cfg, const Pose& X_stage_platform, std::uint64_t seed,
                     const cv::Rect& roi = {});
// Noise-free expected signal in electrons (CV_64F) over `roi` (empty = full frame).
cv::Mat expected_electrons(const RenderConfig& cfg, const Pose& X_stage_platform,
                           const cv::Rect& roi = {});

// Cramer-Rao bound of the u (and, by symmetry, v) centroid of LED `marker`, px, for the
// scene's photon count, background, read noise and quantisation (as additive gain^2/12).
double centroid_crb_px(const RenderConfig& cfg, const Pose& X_stage_platform, int marker);

// Files describing the rendered camera and stage: the true intrinsics, gain and (for 10, 12
// and 14 bits) the sensor's bit depth, and the exact pixel_to_stage and layout (exact when the
// camera is not tilted).
CameraCalibration true_camera_calibration(const RenderConfig& cfg);
StageCalibration true_stage_calibration(const RenderConfig& cfg);

// A printed chessboard (inner corners cols x rows, square side square_mm, one white square of
// margin) at pose (R_cam_board, t_cam_board_mm) in the camera frame (x right, y down, z out).
struct BoardPose {
  Eigen::Matrix3d R_cam_board = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_board_mm = Eigen::Vector3d(0, 0, 500);
};
cv::Mat render_chessboard(const RenderConfig& cfg, int cols, int rows, double square_mm,
                          const BoardPose& pose, std::uint64_t seed);
// A family of board views for Zhang's method: tilts up to ~30 deg in both axes, whole board in
// view. Deterministic.
std::vector<BoardPose> chessboard_views(const RenderConfig& cfg, int cols, int rows,
                                        double square_mm, int count);

// The reference dot plate lying in the marker plane: a backlit grid of dots whose centre dot and
// rows define the stage frame. Dot (i, j) sits at ((i - (cols-1)/2) pitch, (j - (rows-1)/2) pitch).
struct DotPlate {
  int cols = 19, rows = 19;
  double pitch_mm = 10;
  double dot_sigma_mm = 0.25;
  double dot_flux_e = 3.2e5;
};
cv::Mat render_dot_plate(const RenderConfig& cfg, const DotPlate& plate, std::uint64_t seed);
std::vector<Eigen::Vector2d> dot_plate_points_mm(const DotPlate& plate);

}  // namespace rrr::vision
