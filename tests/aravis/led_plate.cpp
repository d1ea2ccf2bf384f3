#include "led_plate.hpp"

#include <cmath>
#include <cstring>

#include "rrr/runtime/realtime.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace rrr::vision::test {

LedPlate::LedPlate(int bits, int count, const Pose& truth) {
  const auto sim = vision_service::default_sim_params();
  scene = sim.camera.scene;
  scene.sensor.bit_depth = bits;
  // 16 bits: the full well spread over the range, as a 16-bit camera's ADC does.
  if (bits == 16) scene.sensor.gain_e_per_dn = scene.sensor.full_well_e / 60000;
  // 12 bits: as `rrr render --bits 12` (Mono12, right-aligned in 16-bit pixels).
  if (bits == 12) scene.sensor.gain_e_per_dn = scene.sensor.full_well_e / 4125.0;
  model = sim.model;
  model.config.detector.gain_e_per_dn = scene.sensor.gain_e_per_dn;
  const cv::Mat whole = render_frame(scene, truth, 1000);
  frames.push_back(whole);
  for (int k = 1; k < count; ++k) {
    cv::Mat f = whole.clone();
    for (const auto& p : marker_image_truth(scene, truth)) {
      const cv::Rect r(int(p.x()) - 40, int(p.y()) - 40, 81, 81);
      render_frame(scene, truth, 1000 + std::uint64_t(k), r).copyTo(f(r));
    }
    frames.push_back(f);
  }
}

double LedPlate::error_um(const Pose& m, const Pose& t) {
  return std::hypot(m.x_mm - t.x_mm, m.y_mm - t.y_mm) * 1e3;
}

void fill_led_plate(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
  auto* plate = static_cast<LedPlate*>(data);
  std::size_t size = 0;
  // The pointer is right, the size is 0 inside a fill callback (the fake never sets it); the
  // fake has checked that the buffer holds the payload before calling.
  auto* dst = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
  const int bpp = int(ARV_PIXEL_FORMAT_BIT_PER_PIXEL(format) + 7) / 8;  // Mono12: 2
  const unsigned n = plate->fills.fetch_add(1);
  const cv::Mat& f = plate->frames[n % plate->frames.size()];
  if (!dst || w <= 0 || h <= 0) return;
  if (w == f.cols && h == f.rows && int(f.elemSize()) == bpp && f.isContinuous()) {
    std::memcpy(dst, f.data, f.total() * f.elemSize());
    plate->filled_wall_us.store(runtime::wall_clock_us());
  } else {
    std::memset(dst, 0, std::size_t(w) * std::size_t(h) * std::size_t(bpp));
    plate->mismatched.fetch_add(1);
  }
}

CameraOpenHook in_process_fill(LedPlate& plate) {
  return [&plate](ArvCamera* cam) {
    ArvFakeCamera* fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(arv_camera_get_device(cam)));
    arv_fake_camera_set_fill_pattern(fake, fill_led_plate, &plate);
  };
}

}  // namespace rrr::vision::test
