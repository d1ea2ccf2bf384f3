// Industrial cameras (GigE Vision, USB3 Vision) through Aravis 0.8 as a vision::FrameSource:
// the camera's pixels handed to the measurement without a copy, its timestamps mapped to host
// wall-clock time, its health as SourceStatus, and a camera that disappears reopened by a worker
// thread. Never converts pixels, never delivers an incomplete buffer, never runs a discovery
// (a camera is opened by its id alone) and never blocks the measuring thread on a lost camera.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rrr/vision/frame_source.hpp"

// Aravis' C type, so this header needs no <arv.h> (and none of glib).
struct _ArvCamera;

namespace rrr::vision {

// A region of the sensor, in sensor pixels.
struct SensorRoi {
  int x_px = 0, y_px = 0, width_px = 0, height_px = 0;
  bool operator==(const SensorRoi&) const = default;
};

// What the camera is asked to do. Unset optionals leave the camera's own value; every value
// that is set is applied with Aravis' range checks on and read back after every (re)open.
struct AcquisitionSettings {
  std::optional<std::string> pixel_format;  // "Mono8", "Mono12" or "Mono16" (unpacked only)
  std::optional<double> exposure_us;        // ExposureTime (SFNC) or ExposureTimeAbs
  std::optional<double> gain;               // Gain or GainRaw, in the camera's own units
  std::optional<double> frame_rate_hz;      // AcquisitionFrameRate (free-running)
  std::optional<SensorRoi> roi;             // checked against the sensor size by this source
  int buffers = 8;                          // ArvBuffers preallocated and pushed once, [2, 64]
  std::int64_t frame_timeout_us = 1'000'000;  // next() waits this long for a frame
  // The camera counts as lost after this many frame timeouts in a row without any buffer
  // (complete, incomplete or an underrun) from the stream, and never before three frame periods
  // of the frame rate it reads back (one second more before a session's first buffer); or at
  // once on Aravis' control-lost signal.
  int lost_after_timeouts = 3;
  bool packet_resend = true;                // GigE: ask for lost packets again (GVSP resend)
  std::optional<int> packet_size_bytes;     // GigE: GevSCPSPacketSize; > 1500 needs jumbo frames
  std::optional<int> socket_buffer_bytes;   // GigE: SO_RCVBUF of the stream socket
  // GigE: an incomplete frame is given up after this; Aravis' default is 100 ms.
  std::optional<std::int64_t> frame_retention_us;
  // Frames in the window of the camera-to-host clock offset's lower envelope.
  int timestamp_window = 256;

  bool operator==(const AcquisitionSettings&) const = default;
};

// What is wrong with settings built in code: the key (as in the file) and why. Nothing if
// they are usable. The file's and the command line's values are checked by the same rules.
struct SettingProblem {
  std::string key, why;
};
std::optional<SettingProblem> check_acquisition_settings(const AcquisitionSettings& s);

// Reads the optional `acquisition:` map of a camera calibration file (OpenCV YAML): keys
// pixel_format, exposure_us, gain, frame_rate_hz, roi ([x, y, w, h]), buffers, frame_timeout_ms,
// lost_after_timeouts, packet_resend (0/1, true/false, on/off), packet_size_bytes,
// socket_buffer_bytes, frame_retention_us, timestamp_window. No map: the defaults. Refuses an
// unknown key or a bad value with "<file>: field 'acquisition.<key>': <why>" (std::runtime_error).
AcquisitionSettings load_acquisition_settings(const std::string& camera_file);

// One command-line value "key=value" (the same keys and checks as the file; roi as x,y,w,h)
// applied over `s`: options win over the file because they are applied after it. Refuses with
// "<origin>: '<key>': <why>".
void apply_acquisition_option(AcquisitionSettings& s, const std::string& key_equals_value,
                              const std::string& origin = "--acquisition");

// A camera that cannot do what it was asked: names the camera, the feature and what it offers.
class CameraSettingError : public std::runtime_error {
 public:
  CameraSettingError(std::string camera, std::string feature, std::string offers, const std::string& what);
  const std::string& camera() const { return camera_; }
  const std::string& feature() const { return feature_; }
  const std::string& offers() const { return offers_; }

 private:
  std::string camera_, feature_, offers_;
};

// The camera as it was set up, read back from it after the last (re)open.
struct CameraReadback {
  std::string device_id, model, serial;
  std::string protocol;                    // "GigEVision", "USB3Vision", "Fake"
  std::string pixel_format;
  int sensor_bits = 8;                     // 8, 12 or 16
  SensorRoi roi;
  int sensor_width_px = 0, sensor_height_px = 0;
  std::optional<double> exposure_us, gain, frame_rate_hz;
  std::size_t payload_bytes = 0;
  int packet_size_bytes = 0;               // GigE only
};

// Called after every open, in the source's worker thread (or the constructor's), with the
// camera before acquisition starts: for tests and tools that set a feature this source does
// not know (a fake camera's fill pattern). Must not keep the pointer beyond that session (a
// test of the in-process fake, which never drops, may: to change a feature under the source).
using CameraOpenHook = std::function<void(_ArvCamera*)>;

// A camera opened by its Aravis id: the id arv-camera-test-0.8 prints ("<vendor>-<serial>"),
// the serial, or for GigE the IP address. This source never runs a discovery of its own, but
// Aravis does when it opens an id it does not know yet: for GigE a broadcast on every host
// interface, for USB3 a bus scan. A GigE camera opened by its IP address is reached by unicast
// alone. The interfaces enabled (arv_enable_interface / arv_disable_interface) are the caller's.
//
// A camera never ends: next() and next_before() return false only when there is no frame yet
// (timeout, or the camera lost and being reopened), never for "end of stream"; callers loop.
// The frame handed out wraps the ArvBuffer's pixels (no copy) and stays valid until the next
// call of next() / next_before() or the source's destruction, when the buffer goes back to the
// stream. Both are for one measuring thread; status() may be called from any thread.
class AravisSource : public FrameSource {
 public:
  // Opens, applies every setting (refusing with CameraSettingError what the camera lacks),
  // pushes the buffer pool and starts acquisition. Throws std::invalid_argument for settings
  // check_acquisition_settings refuses, std::runtime_error if the camera cannot be opened.
  AravisSource(std::string id, AcquisitionSettings settings);
  AravisSource(std::string id, AcquisitionSettings settings, CameraOpenHook on_open);
  ~AravisSource() override;
  AravisSource(const AravisSource&) = delete;
  AravisSource& operator=(const AravisSource&) = delete;

  // Waits up to settings.frame_timeout_us for a complete frame.
  bool next(Frame& out) override;
  // A complete frame if one is waiting; never blocks. t_us is ignored (a camera has its own
  // clock): a frame's time is its capture_wall_us.
  bool next_before(std::int64_t t_us, Frame& out) override;
  std::optional<SourceStatus> status() const override;

  const std::string& id() const;
  const AcquisitionSettings& settings() const;
  // What the camera did after the last successful (re)open.
  CameraReadback readback() const;
  // Current estimate of (host wall clock - camera clock), us, or nothing before a frame.
  std::optional<std::int64_t> clock_offset_us() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Lower envelope of (host receive time - camera time) over the last `window` frames: the
// frame that met the least network and scheduling delay sets the offset. Reset on reopen
// (a camera's clock may restart). Allocation-free after construction.
class ClockOffsetEstimator {
 public:
  explicit ClockOffsetEstimator(int window);
  void reset();
  // One frame: host receive time and camera time, both ns. Returns the offset in ns.
  std::int64_t add(std::int64_t host_ns, std::int64_t camera_ns);
  std::optional<std::int64_t> offset_ns() const;

 private:
  std::vector<std::int64_t> ring_;
  std::size_t n_ = 0, head_ = 0;
  std::int64_t min_ = 0;
};

}  // namespace rrr::vision
