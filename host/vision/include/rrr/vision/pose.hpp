// From a frame to the platform's pose: detect the LEDs, identify them against the known layout
// (stray blobs rejected), undistort, map to the stage frame and fit a planar rigid motion
// (eq. 11, DPnP, as in docs/errata.md). Never returns a guess: without two identified markers the
// status is no_pose with the reason.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "rrr/kinematics.hpp"
#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/detector.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::vision {

enum class MeasureStatus { ok, two_markers, no_pose };
const char* to_string(MeasureStatus s);

struct MeasureConfig {
  DetectorConfig detector;
  // A set of blobs is the marker plate when every pairwise distance in the stage frame matches
  // the layout's within this, and the triangle has the layout's handedness.
  double layout_tolerance_mm = 0.3;
  // Two-marker poses: of the two assignments (180 deg apart) the one nearer this orientation
  // is taken (the last pose's phi when tracking); it must be within max_phi_offset_rad of it.
  double phi_prior_rad = 0;
  double max_phi_offset_rad = 1.5;
  // When the layout matches the blobs in more than one way (a symmetric plate: three LEDs 120
  // deg apart match in three rotations), only the matches whose rotation lies within the stage
  // calibration's phi range, widened by this margin on each side, can be the plate. A layout
  // with k-fold symmetry is identified when range + 2 margins < 360/k deg (two markers: 180/k).
  double phi_range_margin_rad = 0.0872664626;  // 5 deg
  // Tracking, when several matches remain within the range: the only one within this of the
  // last pose's phi is taken. Under half of 60 deg, the closest two matches of a two-marker
  // view of an equilateral plate, so at most one is ever that near.
  double track_max_phi_step_rad = 0.5;
  // Tracking: half-size of the search window around each marker's last position, px. A marker
  // may move about this minus 12 px between frames (2 mm at 0.1 mm/px) and still be tracked.
  int track_half_window_px = 32;
};

struct MarkerMeasurement {
  bool found = false;
  Eigen::Vector2d p_image_px{0, 0};   // distorted, as detected
  Eigen::Vector2d p_undist_px{0, 0};
  Eigen::Vector2d p_stage_mm{0, 0};
  double sigma_px = 0;                // predicted centroid 1-sigma per coordinate
  double flux_dn = 0;
  double peak_dn = 0;                 // the blob's brightest pixel (exposure hint for a person)
  double spot_sigma_px = 0;           // Gaussian width of the spot
  bool saturated = false;             // some pixel of the blob at full scale
};

struct Measurement {
  MeasureStatus status = MeasureStatus::no_pose;
  std::string reason;                 // empty when status is ok or two_markers
  Pose X_stage_platform{};
  // Covariance of (x_mm, y_mm, phi_rad) from the centroid noise model; 1-sigma = sqrt(diag).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double residual_rms_mm = 0;         // of the rigid fit (0 for two markers: no redundancy)
  int markers = 0;                    // identified
  std::vector<MarkerMeasurement> marker;  // one per layout entry, in layout order
  int blobs = 0;                      // marker-like blobs seen
  int rejected = 0;                   // bright regions not used (strays, reflections, noise)
  bool tracked = false;               // answered from the tracking windows alone
  double threshold_dn = 0, background_dn = 0, noise_dn = 0;
  double sigma_x_mm() const;
  double sigma_y_mm() const;
  double sigma_phi_rad() const;
  // "ok", "two_markers" or "no_pose: <reason>": the CSV status column.
  std::string status_text() const;
};

// Caller-owned state: scratch buffers and the tracking history.
struct MeasureState {
  DetectScratch scratch;
  Detection detection;
  std::vector<bool> found;
  std::vector<cv::Rect> windows;
  bool have_track = false;
  std::vector<Eigen::Vector2d> last_px;  // per layout entry; valid when have_track
  std::vector<bool> last_found;
  double last_phi_rad = 0;
  double threshold_dn = 0, background_dn = 0, noise_dn = 0;
  void reset_track() { have_track = false; }
};

// The camera, stage and config a measurement needs; built once, shared read-only.
struct VisionModel {
  CameraCalibration camera;
  StageCalibration stage;
  MeasureConfig config;
};

// Whole-frame measurement (track = false) or tracking mode (track = true: windows around the
// last positions in `state`, whole frame when a marker is lost or there is no history). A
// result with `tracked` set read no pixel outside state.windows, so a simulator may render
// only those windows and fall back to a full frame when `tracked` comes back false.
// The frame must be mono 8- or 16-bit of the camera calibration's size.
Measurement measure_frame(const cv::Mat& frame, const VisionModel& model, MeasureState& state,
                          bool track = false);

// The windows measure_frame(..., track = true) reads first with this state: +-track_half_window_px
// about each marker's last position. Empty without a track (the whole frame is read).
void tracking_windows(const MeasureConfig& config, const MeasureState& state, std::vector<cv::Rect>& windows);

// Least-squares planar rigid fit of layout points to observed stage points (equal weights):
// returns the pose and the RMS residual. n >= 2.
Pose fit_rigid(const std::vector<Eigen::Vector2d>& layout_mm,
               const std::vector<Eigen::Vector2d>& observed_stage_mm, double* residual_rms_mm);

// Canonical order of a three-LED plate: marker k is the vertex opposite the k-th longest side.
// Where sides are equal (an equilateral or isosceles plate) the noise decides between them; the
// measurement then tells the markers apart by the stage's rotation range (MeasureConfig).
// Returns the permutation of the three inputs.
std::vector<int> canonical_marker_order(const std::vector<Eigen::Vector2d>& p);

}  // namespace rrr::vision
