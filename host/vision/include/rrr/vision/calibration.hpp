// Calibration procedures: camera intrinsics by Zhang's method (OpenCV) from board views, and
// the stage calibration (pixel_to_stage and the marker layout) from a reference dot plate and
// frames of the platform at home. Images in, calibration out: never takes commanded poses, so
// an error in the stage's control model cannot enter the vision calibration.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/detector.hpp"
#include "rrr/vision/photon_transfer.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::vision {

struct BoardSpec {
  enum class Kind { chessboard, circles } kind = Kind::chessboard;
  int cols = 9, rows = 6;             // inner corners (chessboard) or circles per row / column
  double square_mm = 25;              // square side or circle pitch
};

struct CameraCalibrationResult {
  CameraCalibration camera;
  double rms_px = 0;                  // RMS reprojection error (OpenCV's return value)
  std::vector<int> used;              // indices of the images whose board was found
  std::vector<int> not_found;         // indices of the images where it was not
  std::vector<double> per_view_rms_px;
};

// Progress callback: (images done, images total).
using Progress = std::function<void(int, int)>;

// Zhang's method through cv::calibrateCamera (k1, k2, p1, p2, k3). Board corners found with
// findChessboardCorners + cornerSubPix (or findCirclesGrid). Throws std::runtime_error with fewer than 3
// usable views or images of differing size; `names` (one per image, or none) name the images in
// that error, which gives both sizes.
CameraCalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const BoardSpec& board,
                                         const Progress& progress = {}, const std::vector<std::string>& names = {});

struct PlateSpec {
  int cols = 19, rows = 19;
  double pitch_mm = 10;
};

struct StageCalibrationResult {
  StageCalibration stage;
  // The camera the stage calibration is valid with: the input camera, or, with distortion
  // refinement, the same intrinsics with k1, k2, p1, p2 refitted on the plate.
  CameraCalibration camera;
  double plate_residual_rms_before_mm = 0;  // with the input camera's distortion
  std::vector<double> plate_residual_mm;   // per dot, |fit - nominal|
  double plate_residual_max_mm = 0;
  Eigen::Vector2d home_mm{0, 0};           // LED centroid at home, stage frame
  std::vector<double> check_residual_rms_mm;  // rigid-fit residual per check frame
  // The gain measured from the home frames (photon transfer) when the detector was not given
  // one and there are at least 2 home frames; when ok, also in camera.gain_e_per_dn and used
  // for the home and check frames.
  GainEstimate gain;
};

// Stage calibration (the paper's hand-eye step, solved as the planar problem it is):
//  1. the reference dot plate (one or more frames of it, averaged), lying in the marker plane on the base's datum, defines the stage
//     frame: its centre dot is the origin, +x its row direction nearest image +u, +y its column
//     direction nearest image -v. pixel_to_stage is the least-squares affine map from the
//     undistorted dot centroids to their nominal positions (a similarity, eq. 11, plus any
//     residual aspect ratio of the intrinsics);
//  2. frames of the platform at its home position (joints at their home switches) give the
//     layout: LED positions relative to their centroid, axes of the platform frame = stage axes
//     at home, markers in canonical order (canonical_marker_order; on a plate whose sides are
//     equal the first home frame's order, which the other frames follow by position);
//  3. optional check frames at other poses give the rigid-fit residual (layout consistency).
// Step 1 also fits the plate's homography (StageCalibration::homography), which takes up a
// tilt of the camera that the affine map cannot. With refine_distortion, step 1 first refits
// k1, k2, p1, p2 (fx, fy, cx, cy and k3 kept) by Gauss-Newton on the plate: the plate lies in the very plane the markers move in and its 289
// dots are centred to ~0.006 px, where Zhang's board corners (~0.05 px, other planes) leave
// errors of several micrometres at the corners of the square. Use the returned camera with
// the returned stage calibration. [phi_min_deg, phi_max_deg] is the stage's rotation range
// about home, written into the result (StageCalibration::phi_min_deg) and used for the check
// frames, which a symmetric plate needs.
// Throws std::runtime_error naming the image and the problem.
StageCalibrationResult calibrate_stage(const CameraCalibration& camera, const PlateSpec& plate,
                                       const std::vector<cv::Mat>& plate_images,
                                       const std::vector<cv::Mat>& home_frames,
                                       const std::vector<cv::Mat>& check_frames,
                                       DetectorConfig detector = {},
                                       bool refine_distortion = true, double phi_min_deg = -180,
                                       double phi_max_deg = 180);

}  // namespace rrr::vision
