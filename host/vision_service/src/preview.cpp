#include "rrr/vision_service/preview.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include <pthread.h>
#include <sched.h>
#include <sys/sysinfo.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rrr/vision/detector.hpp"

namespace rrr::vision_service {

int preview_reduction(int width_px, int max_width_px) {
  int r = 1;
  while (width_px / r > max_width_px && r < (1 << 20)) r *= 2;
  return r;
}

cv::Rect marker_crop(double cx_px, double cy_px, double blob_width_px, cv::Size frame) {
  const int side = std::clamp(static_cast<int>(std::ceil(4 * blob_width_px)), kCropMinPx, kCropMaxPx);
  const int x0 = static_cast<int>(std::lround(cx_px)) - side / 2;
  const int y0 = static_cast<int>(std::lround(cy_px)) - side / 2;
  return cv::Rect(x0, y0, side, side) & cv::Rect(0, 0, frame.width, frame.height);
}

namespace {

bool is_marker(const vision::Measurement& m, const vision::Blob& b) {
  for (const auto& mk : m.marker)
    if (mk.found && (mk.p_image_px - b.p_image_px).norm() < 1e-6) return true;
  return false;
}

// Marker k of the snapshot, with its crop copied from the frame.
void add_marker(const cv::Mat& frame, PreviewMarker pm, PreviewSnapshot& out) {
  const size_t k = out.n_markers++;
  if (out.markers.size() < out.n_markers) out.markers.resize(out.n_markers);
  if (out.crops.size() < out.n_markers) out.crops.resize(out.n_markers);
  if (pm.found) {
    pm.crop = marker_crop(pm.cx_px, pm.cy_px, pm.blob_width_px, frame.size());
    out.crops[k].create(kCropMaxPx, kCropMaxPx, frame.type());
    if (pm.crop.area() > 0) frame(pm.crop).copyTo(out.crops[k](cv::Rect(0, 0, pm.crop.width, pm.crop.height)));
  }
  out.markers[k] = pm;
}

}  // namespace

void take_snapshot(const cv::Mat& frame, int sensor_bits, const vision::Measurement& m,
                   const vision::Detection& d, int64_t utime, int64_t frame_seq, int8_t pose_status,
                   PreviewSnapshot& out) {
  out.utime = utime;
  out.frame_seq = frame_seq;
  out.pose_status = pose_status;
  out.frame_width = frame.cols;
  out.frame_height = frame.rows;
  const bool wide = frame.depth() == CV_16U;
  out.sensor_bits = sensor_bits > 0 ? sensor_bits : (wide ? 16 : 8);
  out.full_scale_dn = static_cast<int>(vision::full_scale_dn(frame.depth(), sensor_bits));
  out.reduction = preview_reduction(frame.cols);
  // Every reduction-th row only: a quarter of the frame's bytes at 2048 px; the encoder averages
  // across the row.
  const int n_rows = frame.rows / out.reduction;
  out.rows.create(n_rows, frame.cols, frame.type());
  const size_t row_bytes = frame.cols * frame.elemSize();
  for (int y = 0; y < n_rows; ++y) std::memcpy(out.rows.ptr(y), frame.ptr(y * out.reduction), row_bytes);
  out.n_markers = 0;
  for (size_t k = 0; k < m.marker.size(); ++k) {
    const vision::MarkerMeasurement& mk = m.marker[k];
    PreviewMarker pm;
    pm.id = static_cast<int8_t>(k);
    pm.found = mk.found;
    if (mk.found) {
      pm.cx_px = mk.p_image_px.x();
      pm.cy_px = mk.p_image_px.y();
      pm.sigma_px = mk.sigma_px;
      pm.peak_dn = mk.peak_dn;
      pm.saturated = mk.saturated;
      pm.blob_width_px = 2 * mk.spot_sigma_px;
    }
    add_marker(frame, pm, out);
  }
  int strays = 0;
  for (const vision::Blob& b : d.blobs) {
    if (strays == kMaxStrayBlobs || is_marker(m, b)) continue;
    ++strays;
    PreviewMarker pm;
    pm.found = true;
    pm.cx_px = b.p_image_px.x();
    pm.cy_px = b.p_image_px.y();
    pm.sigma_px = b.centroid_sigma_px;
    pm.peak_dn = b.peak_dn;
    pm.saturated = b.saturated;
    pm.blob_width_px = 2 * b.spot_sigma_px;
    add_marker(frame, pm, out);
  }
}

namespace {

void encode_reduced(const PreviewSnapshot& s, rrr_msgs::vision_preview_t& out) {
  cv::Mat reduced, gray8;
  const cv::Size size(s.frame_width / s.reduction, s.rows.rows);
  if (size.width == s.rows.cols) {
    reduced = s.rows;
  } else {
    cv::resize(s.rows, reduced, size, 0, 0, cv::INTER_AREA);
  }
  if (reduced.depth() == CV_8U) {
    gray8 = reduced;
  } else {
    reduced.convertTo(gray8, CV_8U, 255.0 / s.full_scale_dn);  // full scale -> 255, saturating
  }
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", gray8, jpeg, {cv::IMWRITE_JPEG_QUALITY, kPreviewJpegQuality});
  out.jpeg.assign(jpeg.begin(), jpeg.end());
  out.jpeg_size = static_cast<int32_t>(out.jpeg.size());
}

rrr_msgs::marker_preview_t encode_marker(const PreviewMarker& pm, const cv::Mat& crop_buffer) {
  rrr_msgs::marker_preview_t mp{};
  mp.id = pm.id;
  mp.found = pm.found ? 1 : 0;
  if (!pm.found) return mp;
  mp.cx_px = pm.cx_px;
  mp.cy_px = pm.cy_px;
  mp.sigma_px = pm.sigma_px;
  mp.peak_dn = static_cast<int32_t>(std::lround(pm.peak_dn));
  mp.saturated = pm.saturated ? 1 : 0;
  mp.blob_width_px = pm.blob_width_px;
  mp.crop_x = pm.crop.x;
  mp.crop_y = pm.crop.y;
  mp.crop_width = pm.crop.width;
  mp.crop_height = pm.crop.height;
  if (pm.crop.area() > 0) {
    std::vector<uchar> png;
    cv::imencode(".png", crop_buffer(cv::Rect(0, 0, pm.crop.width, pm.crop.height)), png,
                 {cv::IMWRITE_PNG_COMPRESSION, 1});
    mp.png.assign(png.begin(), png.end());
  }
  mp.png_size = static_cast<int32_t>(mp.png.size());
  return mp;
}

}  // namespace

void encode_preview(const PreviewSnapshot& s, const std::string& source, rrr_msgs::vision_preview_t& out) {
  out.utime = s.utime;
  out.frame_seq = s.frame_seq;
  out.source = source;
  out.frame_width = s.frame_width;
  out.frame_height = s.frame_height;
  out.sensor_bits = static_cast<int8_t>(s.sensor_bits);
  out.full_scale_dn = s.full_scale_dn;
  out.reduction = s.reduction;
  out.pose_status = s.pose_status;
  encode_reduced(s, out);
  out.markers.clear();
  for (size_t k = 0; k < s.n_markers; ++k) out.markers.push_back(encode_marker(s.markers[k], s.crops[k]));
  out.n_markers = static_cast<int8_t>(out.markers.size());
  out.encode_us = 0;
}

PreviewEncoder::PreviewEncoder(std::string source, bool time_encoding)
    : source_(std::move(source)), time_encoding_(time_encoding), thread_([this] { run(); }) {}

PreviewEncoder::~PreviewEncoder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

PreviewSnapshot* PreviewEncoder::slot() {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_ == State::idle ? &snap_ : nullptr;
}

void PreviewEncoder::submit() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = State::filled;
  }
  cv_.notify_all();
}

bool PreviewEncoder::take(rrr_msgs::vision_preview_t& out, bool wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (wait) cv_.wait(lock, [&] { return state_ != State::filled; });
  if (state_ != State::encoded) return false;
  out = std::move(msg_);
  state_ = State::idle;
  return true;
}

bool PreviewEncoder::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_ != State::idle;
}

namespace {

// The thread inherits the service's SCHED_FIFO priority and CPU (--rt-priority, --cpu, applied
// before the node is made): at that priority on that core, an encoding would hold the next frame
// up for its whole length. The encoder gives both up (lowering one's own policy needs no
// privilege); on the measuring core it then runs only while the measuring thread sleeps.
void leave_the_measuring_core() {
  sched_param sp{};
  sp.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  cpu_set_t all;
  CPU_ZERO(&all);
  for (int c = 0; c < get_nprocs_conf() && c < CPU_SETSIZE; ++c) CPU_SET(c, &all);
  pthread_setaffinity_np(pthread_self(), sizeof all, &all);
}

}  // namespace

// The snapshot is the encoder's alone while the state is `filled`: the measuring thread touches
// it only after take() has set it back to idle.
void PreviewEncoder::run() {
  leave_the_measuring_core();
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || state_ == State::filled; });
    if (stop_) return;
    lock.unlock();
    const auto t0 = std::chrono::steady_clock::now();
    rrr_msgs::vision_preview_t msg{};
    encode_preview(snap_, source_, msg);
    if (time_encoding_) {
      const auto dt = std::chrono::steady_clock::now() - t0;
      msg.encode_us = static_cast<int32_t>(std::chrono::duration_cast<std::chrono::microseconds>(dt).count());
    }
    lock.lock();
    msg_ = std::move(msg);
    state_ = State::encoded;
    cv_.notify_all();
  }
}

}  // namespace rrr::vision_service
