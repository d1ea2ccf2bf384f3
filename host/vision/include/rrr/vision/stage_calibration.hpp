// The stage calibration: how undistorted pixels map to the stage frame (eq. 11 of the paper,
// a planar map: see docs/errata.md) and where the LEDs sit on the platform. Data and file I/O only;
// how it is measured lives in calibration.hpp. Never depends on the stage's control model.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace rrr::vision {

// The stage frame is the frame of the reference dot plate (see docs/vision.md): origin at its
// centre dot, +x along its rows, +y 90 deg counter-clockwise of +x seen from the camera side.
// The platform frame is the marker plate's: origin at the centroid of the three LEDs, axes
// parallel to the stage's when the platform is at its home position.
struct StageCalibration {
  // [x_mm y_mm]^T = pixel_to_stage * [u_px v_px 1]^T for an undistorted pixel, marker plane.
  Eigen::Matrix<double, 2, 3> pixel_to_stage = Eigen::Matrix<double, 2, 3>::Zero();
  // The same map as a plane homography, [x y w]^T = H [u v 1]^T, used instead of
  // pixel_to_stage when present (key stage_homography). eq. 11's similarity holds only with the
  // optical axis exactly normal to the stage; a tilt of 0.02 deg already bends the affine map by
  // ~8 um at the edge of the square, and the homography takes it up exactly.
  bool has_homography = false;
  Eigen::Matrix3d homography = Eigen::Matrix3d::Identity();
  // LED positions in the platform frame, mm, in the order the measurement reports them.
  std::vector<Eigen::Vector2d> marker_layout_mm;
  // The platform's rotation range, phi about its home orientation (where the layout is read),
  // deg as in the file (key phi_range_deg), -180 <= min <= 0 <= max <= 180. It settles which
  // marker is which when the layout alone cannot (three LEDs 120 deg apart on a circle match in
  // three rotations): see MeasureConfig in pose.hpp. A file without the key says nothing about
  // the range, so the default is the whole turn, which keeps such files measuring as before.
  double phi_min_deg = -180;
  double phi_max_deg = 180;
  // Provenance and quality, written by the calibration and carried along.
  std::string reference = "";          // what physical reference defined the stage frame
  double plate_residual_rms_mm = 0;    // RMS residual of the dot-plate fit
  double layout_residual_rms_mm = 0;   // RMS residual of the layout over the check frames
  int plate_dots = 0;                  // dots used in the plate fit
  int layout_frames = 0;               // home frames averaged for the layout
};

// Scale of pixel_to_stage: sqrt(|det|) of its 2x2 part, mm per undistorted pixel.
double mm_per_px(const StageCalibration& stage);

// Undistorted pixel -> stage frame (marker plane): the homography if present, else
// pixel_to_stage.
Eigen::Vector2d pixel_to_stage(const StageCalibration& stage, const Eigen::Vector2d& p_undist_px);

// The rule for a rotation range [min_deg, max_deg] (StageCalibration::phi_min_deg): -1 when it
// holds, else the index of the bound that breaks it (0 min, 1 max) with the reason in `why`.
int phi_range_fault(double phi_min_deg, double phi_max_deg, std::string& why);

// Least-squares plane homography (h33 = 1, linear in the other eight, on centred and scaled
// coordinates) from undistorted pixels to stage points; n >= 4.
Eigen::Matrix3d fit_homography(const std::vector<Eigen::Vector2d>& p_undist_px,
                               const std::vector<Eigen::Vector2d>& p_stage_mm);

// OpenCV FileStorage YAML: pixel_to_stage (2x3), marker_layout (Nx2, mm), the optional
// stage_homography (3x3), the optional phi_range_deg ([min, max], deg, -180 <= min <= 0 <= max
// <= 180) and the provenance fields above. Throws std::runtime_error naming the file and the key on a malformed file.
StageCalibration load_stage_calibration(const std::string& path);
void save_stage_calibration(const StageCalibration& stage, const std::string& path);

}  // namespace rrr::vision
