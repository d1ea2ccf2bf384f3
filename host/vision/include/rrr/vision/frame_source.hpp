// Where frames come from: image files (PNG, TIFF, BMP, 8/16-bit mono), video files and V4L2
// devices through cv::VideoCapture, and synthetic cameras (SyntheticSource here, the
// simulator's scene camera in host/sim). The measurement sees only cv::Mat, so a real camera
// replaces a synthetic one without touching it. Sources never convert colour or depth
// silently: a frame the measurement cannot use comes with a reason.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "rrr/kinematics.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {

struct Frame {
  cv::Mat image;                      // CV_8UC1 or CV_16UC1 when `reason` is empty
  std::string name;                   // file name, "video:N", "synthetic:N"
  std::int64_t index = 0;
  std::string reason;                 // why the frame is unusable; empty if usable
  // End of exposure, if the source knows it in the caller's clock (a simulated camera); else
  // the frame is stamped when it is delivered.
  std::optional<std::int64_t> exposure_us;
  // Only the windows asked for by read_windows() hold this exposure's pixels; the rest are
  // undefined until complete() (region-of-interest readout).
  bool windows_only = false;
  // The capture stamp in the host's wall clock (runtime::wall_clock_us), if the source has one
  // of its own: a camera's timestamp mapped to host time. Used in place of the delivery time.
  std::optional<std::int64_t> capture_wall_us;
  // Bits per pixel the sensor delivers in a CV_16U frame (12 for Mono12, right-aligned); 0 if
  // the source does not say (the container's depth).
  int sensor_bits = 0;
  // The camera's gain setting when the frame was taken, in the camera's own units (GenICam Gain
  // or GainRaw; the synthetic camera's e- per count), if the source knows it. A change restarts
  // the vision service's running gain estimate (online_gain.hpp).
  std::optional<double> camera_gain;
};

// A camera's health as its source counts it, for the vision service's status. Counters only
// grow while the process runs; `connected` is false while the camera is lost and being reopened.
struct SourceStatus {
  bool connected = true;
  std::uint64_t frames_completed = 0;    // buffers that arrived whole
  std::uint64_t frames_incomplete = 0;   // buffers that arrived with missing packets, timed out or
                                         // were aborted: counted, never measured
  std::uint64_t underruns = 0;           // frames the camera sent while no buffer was free
  std::uint64_t missing_packets = 0;     // packets still missing when a frame was given up
  std::uint64_t resend_requests = 0;
  std::uint64_t resent_packets = 0;
  std::uint64_t reconnects = 0;          // times the camera was reopened after a loss
  std::string state;                     // short words: "streaming", "lost: <why>", "reopening"
};

// "" if `image` is a usable frame of width x height (0: any size), otherwise the reason.
std::string check_frame(const cv::Mat& image, int width, int height);

// Reads one image file unchanged (no colour or depth conversion), then check_frame.
Frame load_frame_file(const std::string& path, int width = 0, int height = 0);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Next frame; false at the end of the source. A frame with a reason is still returned.
  virtual bool next(Frame& out) = 0;
  // The next frame exposed before t_us, for sources that follow the caller's clock (a simulated
  // camera in lockstep); false if there is none yet. Others ignore t_us.
  virtual bool next_before(std::int64_t t_us, Frame& out) {
    (void)t_us;
    return next(out);
  }
  // Whether a frame is waiting for next_before (lockstep asks for a tick only then). Sources
  // that are polled on every tick say false.
  virtual bool waiting() const { return false; }
  // The measurement will read only these windows of the next frame first (tracking): a source
  // may then deliver just them (Frame::windows_only) and the rest on complete(). Empty: the
  // whole frame. Sources without region-of-interest readout ignore it.
  virtual void read_windows(const std::vector<cv::Rect>& windows) { (void)windows; }
  // The rest of a windows_only frame, the same exposure: afterwards every pixel is defined.
  virtual void complete(Frame& f) { f.windows_only = false; }
  // A camera's counters (SourceStatus), or nothing for sources without any (files, video, the
  // synthetic camera).
  virtual std::optional<SourceStatus> status() const { return std::nullopt; }
};

class ImageFileSource : public FrameSource {
 public:
  ImageFileSource(std::vector<std::string> paths, int width = 0, int height = 0);
  bool next(Frame& out) override;

 private:
  std::vector<std::string> paths_;
  int width_, height_;
  size_t i_ = 0;
};

// A video file, or a V4L2 device given as "/dev/videoN" or "N". Colour devices are read as
// their luminance (CAP_PROP_CONVERT_RGB off where the driver allows, grey conversion
// otherwise, and the frame's name says so).
class VideoSource : public FrameSource {
 public:
  explicit VideoSource(const std::string& path_or_device, int width = 0, int height = 0);
  bool is_open() const { return cap_.isOpened(); }
  bool next(Frame& out) override;

 private:
  cv::VideoCapture cap_;
  std::string name_;
  int width_, height_;
  std::int64_t n_ = 0;
};

// The synthetic camera: frame k shows the platform at pose_at(k) with noise seed seed0 + k.
class SyntheticSource : public FrameSource {
 public:
  SyntheticSource(RenderConfig cfg, std::function<Pose(std::int64_t)> pose_at, std::uint64_t seed0,
                  std::int64_t count = -1);
  bool next(Frame& out) override;
  // The sensor's gain from the next frame on (what a camera's gain setting changes); every
  // frame says it in Frame::camera_gain.
  void set_gain_e_per_dn(double gain) { cfg_.sensor.gain_e_per_dn = gain; }

 private:
  RenderConfig cfg_;
  std::function<Pose(std::int64_t)> pose_at_;
  std::uint64_t seed0_;
  std::int64_t count_, n_ = 0;
};

}  // namespace rrr::vision
