// The bus as rrr-view's tests need it, without the vision service: publishes a synthetic vision
// preview (a dark frame with three bright dots, marker 2 saturated, JPEG and PNG crops as the
// vision service encodes them) and counts what arrives on one channel, to show that a refused
// command put nothing on the bus.
//   view_test_bus URL [--preview-hz N] [--count CHANNEL] [--duration S]
// At the end (the duration, or SIGTERM) it prints "CHANNEL N" for the counted channel.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr_msgs/vision_preview_t.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// The frame: 1280 x 960, 12-bit, three Gaussian spots; the third one clipped at full scale.
rrr_msgs::vision_preview_t make_preview(int64_t seq, int64_t t_us) {
  const int w = 1280, h = 960, full = 4095;
  cv::Mat frame(h, w, CV_16UC1, cv::Scalar(60));
  cv::circle(frame, cv::Point(640, 480), 330, cv::Scalar(420), cv::FILLED);  // the platform, lit
  const double cx[3] = {440, 840, 640}, cy[3] = {360, 360, 660}, peak[3] = {2600, 3100, 6000};
  rrr_msgs::vision_preview_t p;
  p.utime = t_us;
  p.frame_seq = seq;
  p.source = "view_test_bus (synthetic)";
  p.frame_width = w;
  p.frame_height = h;
  p.sensor_bits = 12;
  p.full_scale_dn = full;
  p.reduction = 2;
  for (int i = 0; i < 3; ++i) {
    for (int y = static_cast<int>(cy[i]) - 20; y <= cy[i] + 20; ++y) {
      for (int x = static_cast<int>(cx[i]) - 20; x <= cx[i] + 20; ++x) {
        const double r2 = (x - cx[i]) * (x - cx[i]) + (y - cy[i]) * (y - cy[i]);
        const double v = 420 + peak[i] * std::exp(-r2 / (2 * 5.0 * 5.0));
        frame.at<uint16_t>(y, x) = static_cast<uint16_t>(std::min<double>(v, full));
      }
    }
  }
  cv::Mat reduced, gray8;
  cv::resize(frame, reduced, cv::Size(w / 2, h / 2), 0, 0, cv::INTER_AREA);
  reduced.convertTo(gray8, CV_8U, 255.0 / full);
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", gray8, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  p.jpeg.assign(jpeg.begin(), jpeg.end());
  p.jpeg_size = static_cast<int32_t>(p.jpeg.size());
  for (int i = 0; i < 3; ++i) {
    rrr_msgs::marker_preview_t m{};
    m.id = static_cast<int8_t>(i);
    m.found = 1;
    m.cx_px = cx[i];
    m.cy_px = cy[i];
    m.sigma_px = 0.02 + 0.01 * i;
    m.peak_dn = static_cast<int32_t>(std::min<double>(420 + peak[i], full));
    m.saturated = peak[i] + 420 >= full ? 1 : 0;
    m.blob_width_px = 8.0 + (i == 2 ? 3.0 : 0.0);
    m.crop_width = m.crop_height = 32;
    m.crop_x = static_cast<int32_t>(cx[i]) - 16;
    m.crop_y = static_cast<int32_t>(cy[i]) - 16;
    std::vector<uchar> png;
    cv::imencode(".png", frame(cv::Rect(m.crop_x, m.crop_y, 32, 32)), png);
    m.png.assign(png.begin(), png.end());
    m.png_size = static_cast<int32_t>(m.png.size());
    p.markers.push_back(std::move(m));
  }
  p.n_markers = 3;
  p.pose_status = 0;
  p.encode_us = 900;
  return p;
}

struct Counter {
  long n = 0;
  void on(const lcm::ReceiveBuffer*, const std::string&) { ++n; }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: view_test_bus URL [--preview-hz N] [--count CHANNEL] [--duration S]\n");
    return 2;
  }
  double preview_hz = 0, duration_s = 0;
  std::string count;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--preview-hz") preview_hz = std::atof(argv[i + 1]);
    else if (a == "--count") count = argv[i + 1];
    else if (a == "--duration") duration_s = std::atof(argv[i + 1]);
    else return std::fprintf(stderr, "view_test_bus: error: unknown option %s\n", a.c_str()), 2;
  }
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) return std::fprintf(stderr, "view_test_bus: error: cannot open LCM at %s\n", argv[1]), 1;
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  Counter counter;
  if (!count.empty()) lcm.subscribe(count, &Counter::on, &counter);
  std::printf("view_test_bus ready\n");
  std::fflush(stdout);
  const int64_t t0 = rrr::runtime::wall_clock_us();
  int64_t next_us = t0, seq = 0;
  while (!g_stop && (duration_s <= 0 || rrr::runtime::wall_clock_us() - t0 < duration_s * 1e6)) {
    lcm.handleTimeout(20);
    if (preview_hz > 0 && rrr::runtime::wall_clock_us() >= next_us) {
      const rrr_msgs::vision_preview_t p = make_preview(++seq, rrr::runtime::wall_clock_us());
      lcm.publish(rrr::channels::kVisionPreview, &p);
      next_us += static_cast<int64_t>(1e6 / preview_hz);
    }
  }
  while (lcm.handleTimeout(50) > 0) {
  }
  if (!count.empty()) std::printf("%s %ld\n", count.c_str(), counter.n);
  return 0;
}
