// The vision preview (vision_preview_t on RRR_VISION_PREVIEW): what the camera sees, for a person
// at the bench. The measuring thread only copies what a preview needs into a buffer kept between
// previews (take_snapshot); a thread of its own encodes it (JPEG, PNG). Never on the pose's path:
// a preview the encoder has no room for is dropped, never waited for (except in lockstep).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "rrr/vision/pose.hpp"
#include "rrr_msgs/vision_preview_t.hpp"

namespace rrr::vision_service {

inline constexpr double kMaxPreviewHz = 30;     // --preview-hz and camera.preview_hz: 0..30
inline constexpr int kPreviewMaxWidthPx = 512;  // the reduced frame is at most this wide
inline constexpr int kCropMinPx = 32, kCropMaxPx = 256;
inline constexpr int kMaxStrayBlobs = 8;        // unidentified blobs shown besides the markers
inline constexpr int kPreviewJpegQuality = 85;

// The smallest power of two that brings width_px down to max_width_px or less.
int preview_reduction(int width_px, int max_width_px = kPreviewMaxWidthPx);

// The crop about a marker: 4 x its blob width (2 sigma of the spot), at least kCropMinPx and at
// most kCropMaxPx a side, centred on the centroid and clipped to the frame.
cv::Rect marker_crop(double cx_px, double cy_px, double blob_width_px, cv::Size frame);

struct PreviewMarker {
  int8_t id = -1;            // layout index; -1: a blob not identified as a marker
  bool found = false;
  double cx_px = 0, cy_px = 0, sigma_px = 0, peak_dn = 0, blob_width_px = 0;
  bool saturated = false;
  cv::Rect crop;             // in the full frame; empty when not found
};

// What one preview needs, copied on the measuring thread. Buffers are kept between previews:
// once grown for a frame size, taking a snapshot of the same size allocates nothing.
struct PreviewSnapshot {
  int64_t utime = 0, frame_seq = 0;
  int8_t pose_status = 0;
  int frame_width = 0, frame_height = 0, sensor_bits = 8, full_scale_dn = 255, reduction = 1;
  cv::Mat rows;                          // every reduction-th row of the frame, full width
  std::vector<PreviewMarker> markers;    // layout order, then the strays; capacity kept
  std::vector<cv::Mat> crops;            // kCropMaxPx square each; marker k's crop in its top-left
  size_t n_markers = 0;
};

// The frame's numbers and pixels a preview shows: the markers of `m` (layout order), the blobs
// of `d` that are not among them (up to kMaxStrayBlobs), every reduction-th row. `frame` must be
// whole (not Frame::windows_only); sensor_bits 0: the container's depth.
void take_snapshot(const cv::Mat& frame, int sensor_bits, const vision::Measurement& m,
                   const vision::Detection& d, int64_t utime, int64_t frame_seq, int8_t pose_status,
                   PreviewSnapshot& out);

// The message from a snapshot: the reduced frame (the rows averaged across by the reduction,
// scaled to 8 bits by full scale) as JPEG, each crop as PNG at the sensor's depth (8 or 16 bit,
// DN as delivered). encode_us is left to the caller.
void encode_preview(const PreviewSnapshot& s, const std::string& source, rrr_msgs::vision_preview_t& out);

// The encoder thread and its one buffer. slot() gives the buffer while the encoder is idle
// (nullptr while it holds the last preview: that one is then dropped); submit() hands it over;
// take() gives the encoded message back to the node, which publishes it from its tick().
class PreviewEncoder {
 public:
  // time_encoding: measure encode_us with the steady clock (real time); false: 0 (lockstep,
  // where every published byte must follow the simulated clock alone).
  PreviewEncoder(std::string source, bool time_encoding);
  ~PreviewEncoder();  // stops the thread and joins it
  PreviewEncoder(const PreviewEncoder&) = delete;
  PreviewEncoder& operator=(const PreviewEncoder&) = delete;

  PreviewSnapshot* slot();
  void submit();
  // The message once encoded; `wait`: block until the submitted one is (lockstep). False when
  // there is none.
  bool take(rrr_msgs::vision_preview_t& out, bool wait);
  bool pending() const;  // submitted and not yet taken

 private:
  enum class State { idle, filled, encoded };
  void run();

  std::string source_;
  bool time_encoding_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  State state_ = State::idle;
  bool stop_ = false;
  PreviewSnapshot snap_;
  rrr_msgs::vision_preview_t msg_{};
  std::thread thread_;  // last: started once everything above exists
};

}  // namespace rrr::vision_service
