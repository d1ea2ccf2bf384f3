// The devices a site names: the camera, opened through Aravis by its id with its settings read
// back (no acquisition), and the firmware's serial line, opened raw and listened on for a frame.
#include <arv.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <exception>

#include "probes.hpp"
#include "rrr/bridge/serial_port.hpp"
#include "rrr/firmware_link/serial_link.hpp"

namespace rrr::doctor {

namespace {

// A feature read by Aravis as text, or why it could not be ("exposure ?" for a camera without it).
template <class Get>
std::string feature(const char* label, Get&& get, const char* unit) {
  GError* err = nullptr;
  const double v = get(&err);
  if (err != nullptr) {
    g_clear_error(&err);
    return std::string(label) + " unreadable";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s %.6g%s", label, v, unit);
  return buf;
}

}  // namespace

Check check_aravis_camera(const std::string& id) {
  const std::string name = "camera";
  GError* err = nullptr;
  ArvCamera* cam = arv_camera_new(id.c_str(), &err);
  if (cam == nullptr) {
    const std::string why = err != nullptr ? err->message : "not found";
    g_clear_error(&err);
    return Check{Verdict::fail, name, "aravis:" + id + " does not answer (" + why + ")",
                 "check the camera's power, cable and address (arv-tool-0.8 -n " + id +
                     "; a GigE camera: its NIC up, on the camera's subnet, docs/camera.md)"};
  }
  std::string figure = "aravis:" + id;
  const char* model = arv_camera_get_model_name(cam, &err);
  if (err == nullptr && model != nullptr) figure += std::string(" (") + model + ")";
  g_clear_error(&err);
  const char* format = arv_camera_get_pixel_format_as_string(cam, &err);
  figure += err == nullptr && format != nullptr ? std::string(", ") + format : std::string(", pixel format unreadable");
  g_clear_error(&err);
  figure += ", " + feature("exposure", [&](GError** e) { return arv_camera_get_exposure_time(cam, e); }, " us");
  figure += ", " + feature("gain", [&](GError** e) { return arv_camera_get_gain(cam, e); }, "");
  figure += ", " + feature("frame rate", [&](GError** e) { return arv_camera_get_frame_rate(cam, e); }, " Hz");
  g_object_unref(cam);
  const bool unreadable = figure.find("unreadable") != std::string::npos;
  return Check{unreadable ? Verdict::warn : Verdict::ok, name, figure,
               unreadable ? "the settings the site asks for cannot be read back: see the camera's features "
                            "with arv-tool-0.8 -n " + id + " features"
                          : ""};
}

Check check_serial_device(const std::string& path, int baud, int wait_ms) {
  const std::string name = "serial device";
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    return Check{Verdict::fail, name, path + " does not exist",
                 "plug the board in (its USB-serial adapter) or name the right device; ls /dev/serial/by-id/"};
  }
  try {
    bridge::Fd fd(bridge::open_tty(path, baud));
    firmware_link::SerialLink link(fd.get());
    int frames = 0;
    const int64_t until = firmware_link::monotonic_ms() + wait_ms;
    while (frames == 0 && firmware_link::monotonic_ms() < until && !link.closed()) {
      frames += link.poll(static_cast<int>(until - firmware_link::monotonic_ms()),
                          [](const char*, size_t, const uint8_t*, size_t) {});
    }
    if (frames == 0) {
      return Check{Verdict::fail, name,
                   path + " opens at " + std::to_string(baud) + " baud, but no frame came in " +
                       std::to_string(wait_ms) + " ms (" + std::to_string(link.bytes_in()) + " bytes)",
                   "check that the board runs the controller firmware at this baud rate (docs/core-and-firmware.md)"};
    }
    return Check{Verdict::ok, name,
                 path + " at " + std::to_string(baud) + " baud: the firmware answers (" + std::to_string(frames) +
                     " frames)",
                 {}};
  } catch (const std::exception& e) {
    return Check{Verdict::fail, name, e.what(), "the user needs the group dialout; or name the right device"};
  }
}

}  // namespace rrr::doctor
