// The sensor's gain (electrons per count) measured from the frames the measurement already
// takes, while the platform stands still: photon transfer (photon_transfer.hpp's line) over
// small crops about the markers and a background patch, summed per pixel over each still
// segment, the segments combined. Fed once per frame after measure_frame; allocates nothing
// after construction, and never reads a pixel outside its crops.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "rrr/vision/pose.hpp"

namespace rrr::vision {
namespace detail {
struct PtcPoint;
}

struct OnlineGainConfig {
  // The estimate is usable once its 1-sigma (the fit's own) is below this, relative, and at
  // least min_frames still frames went into it. 5 %: the centroid weights hardly feel a gain
  // that far off (docs/vision.md, "The running gain estimate").
  double usable_rel_sigma = 0.05;
  int min_frames = 16;
  // Still: every identified marker within still_k_sigma sigmas of its mean position over the
  // segment so far, the sigma the larger of its predicted centroid 1-sigma (Measurement's
  // sigma_px) and the scatter seen in the segment (from its 4th frame on; before, within
  // first_tolerance_px), and never less than min_tolerance_px. Farther: a new segment starts.
  // A step under the tolerance inflates the variance of the spot's steep pixels: a caller
  // that knows when the platform holds says so (Motion).
  double still_k_sigma = 5;
  double first_tolerance_px = 0.1;
  double min_tolerance_px = 0.005;
  // Crop about each marker: +-crop_k_sigma spot sigmas, clamped to [3, kMaxCropHalfPx].
  double crop_k_sigma = 3.5;
  // Refit every this many still frames: a fit is a pass over the crops' sums and costs about
  // 12 us, the sums alone under 1 us a frame (tests/vision/test_online_gain_alloc.cpp prints it).
  int fit_every_frames = 8;
};

// Where the estimate stands (OnlineGain::state()).
enum class OnlineGainState {
  none,        // no still frame yet (or restarted)
  estimating,  // still frames seen, uncertainty still above usable_rel_sigma
  usable,      // the estimate can set the centroid weights
};
const char* to_string(OnlineGainState s);

struct OnlineGainResult {
  OnlineGainState state = OnlineGainState::none;
  double gain_e_per_dn = 0;  // 0 until a line could be fitted
  double gain_rel_sigma = 0; // relative 1-sigma of the fit; 0 until then
  std::int64_t frames = 0;   // still frames accumulated since the (re)start
  int segments = 0;          // still segments, the open one included
  int pixels = 0;            // pixels on the fitted line
  bool usable() const { return state == OnlineGainState::usable; }
};

// The relative 1-sigma taken for a gain given from outside (a camera file's or
// --gain-e-per-dn): what `rrr calibrate stage` gives, 1.5-5 %.
constexpr double kGivenGainRelSigma = 0.03;
// A usable estimate more than 3 combined sigmas from a given gain (> 0): the given gain is
// not this camera's now. False while the estimate is not usable or no gain is given.
bool gain_disagrees(const OnlineGainResult& r, double given_e_per_dn, double given_rel_sigma = kGivenGainRelSigma);

// What the caller knows of the platform's motion: unknown lets the centroids decide; still
// (the controller holds) skips that check; moving closes the segment and adds nothing.
enum class Motion { unknown, still, moving };

class OnlineGain {
 public:
  static constexpr int kMaxMarkers = 8;
  static constexpr int kMaxCropHalfPx = 16;
  static constexpr int kPatchPx = 12;  // background patch side
  static constexpr int kBins = 128;    // levels over full scale

  explicit OnlineGain(OnlineGainConfig cfg = {});
  ~OnlineGain();
  OnlineGain(const OnlineGain&);
  OnlineGain& operator=(const OnlineGain&);

  // One frame and its measurement (same frame). sensor_bits as DetectorConfig's. `readable`:
  // if given, the only pixels that hold this frame (a windows_only frame's windows); a frame
  // whose crops are not all inside is skipped. Returns the estimate after it.
  const OnlineGainResult& update(const cv::Mat& frame, const Measurement& m, int sensor_bits,
                                 Motion motion = Motion::unknown, const std::vector<cv::Rect>* readable = nullptr);
  // Forget everything (the camera's gain setting changed).
  void restart();
  const OnlineGainResult& result() const { return result_; }
  const OnlineGainConfig& config() const { return cfg_; }

 private:
  struct Crop {
    cv::Rect r;
    int offset;  // into the sums
  };
  bool still_at(const Measurement& m) const;
  void close_segment();
  bool open_segment(const cv::Mat& frame, const Measurement& m, int sensor_bits);
  bool inside(const std::vector<cv::Rect>& readable) const;
  template <typename T>
  void accumulate(const cv::Mat& frame);
  void add_open_segment(detail::PtcPoint* pts) const;
  void refit();

  OnlineGainConfig cfg_;
  OnlineGainResult result_;
  // Open segment.
  bool open_ = false;
  int depth_ = -1;
  double fs_dn_ = 0;
  std::int64_t n_ = 0;                 // frames in it
  int markers_ = 0;
  bool found_[kMaxMarkers] = {};
  double sum_u_[kMaxMarkers] = {}, sum_v_[kMaxMarkers] = {};   // positions, px
  double sum_uu_[kMaxMarkers] = {}, sum_vv_[kMaxMarkers] = {}; // and their squares
  std::vector<Crop> crops_;            // markers', then the background patch last
  std::vector<std::uint64_t> s_, ss_;  // per pixel: sum and sum of squares of the counts
  std::vector<std::uint8_t> clipped_;  // per pixel: at 0 or full scale in some frame
  int crop_px_ = 0;
  // Points of the closed segments and the fit's work copy (kBins levels + the background).
  std::vector<detail::PtcPoint> closed_, work_;
  int since_fit_ = 0;
};

}  // namespace rrr::vision
