// LED marker detection (paper section 3.1, step 3): threshold (fixed or automatic), connected
// components, area and shape checks, and a background-removed, sub-pixel centroid. Works on
// 8- and 16-bit mono frames from any source. Never allocates per frame once the caller's
// scratch and Detection have grown on a first frame (tests/vision/test_detector_alloc.cpp
// counts), never decides which blob is which marker (pose.hpp does that).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rrr::vision {

// The ADC's full scale in a frame's counts: 2^sensor_bits - 1 for a sensor narrower than the
// container (10, 12, 14 bits right-aligned in CV_16U), else the container's (255 for CV_8U,
// 65535 for CV_16U). sensor_bits 0: the container's.
double full_scale_dn(int cv_depth, int sensor_bits);

struct DetectorConfig {
  bool fixed_threshold = false;
  double threshold_dn = 0;            // fixed mode: a pixel above this is "bright"
  // Automatic mode: background median + max(auto_k_sigma * noise, min_contrast), estimated from
  // a sparse sample of the frame. min_contrast is in 8-bit counts (x full scale / 255: 257 for
  // 16-bit frames, 16.06 for 12-bit).
  double auto_k_sigma = 8;
  double min_contrast_dn8 = 20;
  // Coarse scan: only every scan_stride_rows-th row is read in full. Any bright blob whose
  // above-threshold region spans at least scan_stride_rows rows is guaranteed to be found
  // (a connected region covers every row between its top and bottom). The default LED spot is
  // about 10 rows tall at the default threshold.
  int scan_stride_rows = 4;
  int min_area_px = 12;               // above-threshold pixels
  int max_area_px = 2500;
  int max_extent_px = 60;             // bounding box side; larger blobs are rejected
  double max_elongation = 1.5;        // sqrt of the ratio of the blob's principal moments
  int max_candidates = 40;            // more marker-like blobs than this: "too many blobs"
  double saturated_frame_fraction = 0.02;  // sampled pixels at full scale: "saturated frame"
  // Sensor gain, e- per count, for the noise model of the centroid weights (0: unknown, the
  // weights then assume background-limited noise).
  // Unknown: estimate_gain_photon_transfer (photon_transfer.hpp) measures it from frames of a
  // static scene; calibrate_stage does so from its home frames.
  double gain_e_per_dn = 0;
  // The ADC's bit depth: 0 for the container's (8 for CV_8U, 16 for CV_16U); 10, 12 or 14 for a
  // sensor delivered right-aligned in CV_16U (0..2^bits - 1). Sets full scale for the
  // saturation checks and the scale of min_contrast_dn8.
  int sensor_bits = 0;
  int refine_iterations = 8;
  // The scan loops (the coarse scan, the windows' row maxima, the fit's sums) in vector code
  // (Google Highway, the best instruction set of the running CPU) or in plain scalar code. The
  // two give the same detections; false is the reference the vector code is tested against.
  bool vector_scan = true;
};

struct Blob {
  Eigen::Vector2d p_image_px{0, 0};   // refined centroid, distorted image coordinates
  Eigen::Vector2d p_moment_px{0, 0};  // plain intensity-moment centroid of the thresholded blob
  double centroid_sigma_px = 0;       // predicted 1-sigma of each coordinate (noise model)
  double spot_sigma_px = 0;           // Gaussian width of the spot
  double flux_dn = 0;                 // background-removed sum
  double peak_dn = 0;
  double background_dn = 0;           // local background removed
  int area_px = 0;                    // above threshold
  double elongation = 1;
  bool saturated = false;             // some pixel at full scale
};

enum class FrameCheck { ok, empty, bad_type, saturated };

struct Detection {
  FrameCheck check = FrameCheck::ok;
  double background_dn = 0, noise_dn = 0, threshold_dn = 0;
  std::vector<Blob> blobs;            // accepted, marker-like
  int bright_regions = 0;             // every region found above threshold
  int rejected_small = 0, rejected_large = 0, rejected_shape = 0, rejected_edge = 0;
  bool too_many = false;
  int rejected() const { return rejected_small + rejected_large + rejected_shape + rejected_edge; }
};

// Caller-owned scratch: the flood-fill stack and visited map, the background sample.
struct DetectScratch {
  std::vector<unsigned char> visited;
  std::vector<std::pair<int, int>> stack;
  std::vector<int> samples;
  std::vector<cv::Rect> done;
  std::vector<double> fit_window_dn;  // the spot fit's window, background removed, padded rows
};

// The instruction set the detector's vector code runs with on this CPU (Google Highway's name:
// "AVX3", "AVX2", "SSE4", "NEON", "SVE", ...), chosen when the program starts.
const char* detector_vector_code();

// Whole-frame detection: background estimate, coarse scan, local components, refinement.
void detect_blobs(const cv::Mat& frame, const DetectorConfig& cfg, DetectScratch& scratch,
                  Detection& out);

// Detection in windows only (tracking): background, noise and threshold are given (from the
// last whole-frame detection). Each window yields at most one blob, the brightest region in
// it; out.blobs[k] is window k's blob, and found[k] says whether it has one. Reads no pixel
// outside the windows: a blob touching a window's edge, or too close to it for the centroid's
// fit and background ring (about 12 px for the default LED), is not found.
void detect_in_windows(const cv::Mat& frame, const DetectorConfig& cfg,
                       const std::vector<cv::Rect>& windows, double background_dn,
                       double noise_dn, double threshold_dn, DetectScratch& scratch,
                       Detection& out, std::vector<bool>& found);

// Plain intensity-moment centroid of the pixels above `threshold_dn`, background removed, in
// `roi`: the textbook estimator, kept as the baseline the refined centroid is compared with.
Eigen::Vector2d moment_centroid(const cv::Mat& frame, const cv::Rect& roi, double threshold_dn,
                                double background_dn);

}  // namespace rrr::vision
