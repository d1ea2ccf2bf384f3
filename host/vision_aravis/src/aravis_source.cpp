// AravisSource: one camera session (ArvCamera + ArvStream + its buffer pool) at a time, owned by
// the worker thread, which alone opens, sets up and tears down sessions (ArvCamera calls are not
// thread-safe, and tearing down a dead GigE camera takes seconds). The measuring thread only pops
// and pushes buffers (Aravis' queues are thread-safe) on the current session, which it borrows
// under a mutex held for a pointer copy, never across a wait.
#include "rrr/vision/aravis_source.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <thread>

#include <arv.h>

namespace rrr::vision {

CameraSettingError::CameraSettingError(std::string camera, std::string feature, std::string offers,
                                       const std::string& what)
    : std::runtime_error(what), camera_(std::move(camera)), feature_(std::move(feature)), offers_(std::move(offers)) {}

// ---------------------------------------------------------------------------------------------
ClockOffsetEstimator::ClockOffsetEstimator(int window) : ring_(static_cast<std::size_t>(std::max(1, window))) {}

void ClockOffsetEstimator::reset() { n_ = head_ = 0; }

std::int64_t ClockOffsetEstimator::add(std::int64_t host_ns, std::int64_t camera_ns) {
  const std::int64_t d = host_ns - camera_ns;
  const std::size_t cap = ring_.size();
  const bool full = n_ == cap;
  const std::int64_t leaving = full ? ring_[head_] : 0;
  ring_[head_] = d;
  head_ = (head_ + 1) % cap;
  if (!full) ++n_;
  if (n_ == 1) {
    min_ = d;
  } else if (d <= min_) {
    min_ = d;
  } else if (full && leaving == min_) {
    // The minimum left the window: rescan (O(window), only when that happens).
    min_ = *std::min_element(ring_.begin(), ring_.end());
  }
  return min_;
}

std::optional<std::int64_t> ClockOffsetEstimator::offset_ns() const {
  if (n_ == 0) return std::nullopt;
  return min_;
}

// ---------------------------------------------------------------------------------------------
namespace {

std::string take_message(GError*& e) {
  std::string m = e ? e->message : "unknown error";
  g_clear_error(&e);
  return m;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

int sensor_bits_of(ArvPixelFormat f) {
  switch (f) {
    case ARV_PIXEL_FORMAT_MONO_8: return 8;
    case ARV_PIXEL_FORMAT_MONO_12: return 12;
    case ARV_PIXEL_FORMAT_MONO_16: return 16;
    default: return 0;
  }
}

std::string joined(const char** items, guint n) {
  std::string s;
  for (guint i = 0; i < n; ++i) s += (i ? ", " : "") + std::string(items[i]);
  return s;
}

int64_t steady_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct StreamCounters {
  std::uint64_t completed = 0, failures = 0, underruns = 0, missing = 0, resend_requests = 0, resent = 0;
};

StreamCounters counters_of(ArvStream* st) {
  StreamCounters c;
  guint64 a = 0, b = 0, u = 0;
  arv_stream_get_statistics(st, &a, &b, &u);
  c.completed = a, c.failures = b, c.underruns = u;
  if (ARV_IS_GV_STREAM(st)) {
    guint64 resent = 0, missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(st), &resent, &missing);
    c.resent = resent, c.missing = missing;
    c.resend_requests = arv_stream_get_info_uint64_by_name(st, "n_resend_requests");
  }
  return c;
}

}  // namespace

// One opened camera with its stream and pool. Created and destroyed by the worker (or the
// constructor / destructor) only.
struct Session {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  gulong lost_handler = 0;
  std::uint64_t generation = 0;
  CameraReadback readback;
  std::atomic<bool> control_lost{false};
  std::atomic<int> users{0};  // measuring-thread pops in progress on `stream`
};

struct AravisSource::Impl {
  std::string id;
  AcquisitionSettings settings;
  CameraOpenHook on_open;

  mutable std::mutex m;                   // guards current, base, state, readback reads
  std::condition_variable worker_cv;      // wakes the worker: stop, control-lost
  std::condition_variable session_cv;     // a session's users fell, or a session came back
  Session* current = nullptr;
  std::uint64_t next_generation = 1;
  StreamCounters base;                    // of sessions already closed
  std::uint64_t refused = 0;              // buffers Aravis called whole but were short (ours)
  std::uint64_t reconnects = 0;
  std::string state = "streaming";
  CameraReadback last_readback;           // of the last session opened
  bool stop = false;
  std::thread worker;

  // Measuring thread only.
  ArvBuffer* held = nullptr;
  std::uint64_t held_generation = 0;
  std::uint64_t clock_generation = 0;
  ClockOffsetEstimator clock{256};
  std::atomic<std::int64_t> offset_ns{0};
  std::atomic<bool> have_offset{false};
  std::int64_t delivered = 0;
  char name[24] = {};

  static void on_control_lost(ArvDevice*, gpointer user) {
    // Aravis' heartbeat thread: a flag and a wake-up, nothing else.
    auto* s = static_cast<Session*>(user);
    s->control_lost.store(true);
  }

  [[noreturn]] void refuse(const std::string& feature, const std::string& offers, const std::string& why) const {
    throw CameraSettingError(id, feature, offers,
                             "aravis:" + id + ": " + feature + ": " + why + " (camera offers " + offers + ")");
  }

  void check(GError*& e, const std::string& feature, const std::string& offers) const {
    if (e) refuse(feature, offers, take_message(e));
  }

  void apply_pixel_format(ArvCamera* cam) const {
    const std::optional<std::string>& want = settings.pixel_format;
    if (!want) return;
    GError* e = nullptr;
    guint n = 0;
    const char** fs = arv_camera_dup_available_pixel_formats_as_strings(cam, &n, &e);
    const std::string offers = fs ? joined(fs, n) : "none listed";
    g_free(fs);
    g_clear_error(&e);
    const bool has = arv_camera_is_enumeration_entry_available(cam, "PixelFormat", want->c_str(), &e);
    g_clear_error(&e);
    if (!has) refuse("PixelFormat", offers, "no " + *want);
    arv_camera_set_pixel_format_from_string(cam, want->c_str(), &e);
    check(e, "PixelFormat", offers);
  }

  // The region asked for, checked against the sensor (rb's size) and the camera's bounds and
  // increments before it is set.
  void apply_region(ArvCamera* cam, const CameraReadback& rb) const {
    if (!settings.roi) return;
    GError* e = nullptr;
    const SensorRoi& r = *settings.roi;
    const gint sw = rb.sensor_width_px, sh = rb.sensor_height_px;
    gint wmin = 0, wmax = 0, hmin = 0, hmax = 0;
    arv_camera_get_width_bounds(cam, &wmin, &wmax, &e);
    g_clear_error(&e);
    arv_camera_get_height_bounds(cam, &hmin, &hmax, &e);
    g_clear_error(&e);
    const gint winc = std::max(1, arv_camera_get_width_increment(cam, nullptr));
    const gint hinc = std::max(1, arv_camera_get_height_increment(cam, nullptr));
    const gint xinc = std::max(1, arv_camera_get_x_offset_increment(cam, nullptr));
    const gint yinc = std::max(1, arv_camera_get_y_offset_increment(cam, nullptr));
    const std::string offers = "sensor " + std::to_string(sw) + "x" + std::to_string(sh) + ", width [" +
                               std::to_string(wmin) + ", " + std::to_string(wmax) + "] step " + std::to_string(winc) +
                               ", height [" + std::to_string(hmin) + ", " + std::to_string(hmax) + "] step " +
                               std::to_string(hinc) + ", offsets step " + std::to_string(xinc) + "/" +
                               std::to_string(yinc);
    const std::string asked = std::to_string(r.width_px) + "x" + std::to_string(r.height_px) + " at (" +
                              std::to_string(r.x_px) + ", " + std::to_string(r.y_px) + ")";
    // The camera's own limits do not always tie offset and size together (the fake's do
    // not): the sensor is the bound.
    if (sw > 0 && sh > 0 && (r.x_px + r.width_px > sw || r.y_px + r.height_px > sh))
      refuse("Region", offers, asked + " reaches outside the sensor");
    if (r.width_px < wmin || r.width_px > wmax || r.height_px < hmin || r.height_px > hmax)
      refuse("Region", offers, asked + ": size out of the camera's bounds");
    if (r.width_px % winc || r.height_px % hinc || r.x_px % xinc || r.y_px % yinc)
      refuse("Region", offers, asked + ": not on the camera's increments");
    arv_camera_set_region(cam, r.x_px, r.y_px, r.width_px, r.height_px, &e);
    check(e, "Region", offers);
  }

  // One floating-point feature: refused if asked for and absent or out of its bounds, else set;
  // then read back. `names`: the feature's SFNC name and the older one Aravis' helper also looks
  // for.
  template <class Available, class Bounds, class Set, class Get>
  void apply_float_feature(ArvCamera* cam, const std::optional<double>& want, const char* name, const char* names,
                           Available available, Bounds bounds, Set set, Get get, std::optional<double>& back) const {
    GError* e = nullptr;
    const bool has = available(cam, &e);
    g_clear_error(&e);
    if (!has) {
      if (want) refuse(name, std::string("no ") + names, "the camera has no such feature");
      return;
    }
    double lo = 0, hi = 0;
    bounds(cam, &lo, &hi, &e);
    g_clear_error(&e);
    const std::string offers = "[" + fmt(lo) + ", " + fmt(hi) + "]";
    if (want) {
      if (*want < lo || *want > hi) refuse(name, offers, fmt(*want) + " is out of range");
      set(cam, *want, &e);
      check(e, name, offers);
    }
    back = get(cam, &e);
    if (e) back.reset();
    g_clear_error(&e);
  }

  // The GigE Vision stream's packet size (set, then kept as asked); the GigE-only settings are
  // refused on another camera.
  void apply_gige_stream(ArvCamera* cam, CameraReadback& rb) const {
    const AcquisitionSettings& s = settings;
    GError* e = nullptr;
    if (arv_camera_is_gv_device(cam)) {
      if (s.packet_size_bytes) {
        arv_camera_gv_set_packet_size(cam, *s.packet_size_bytes, &e);
        check(e, "GevSCPSPacketSize", "packet sizes up to the link's MTU");
      }
      rb.packet_size_bytes = int(arv_camera_gv_get_packet_size(cam, &e));
      g_clear_error(&e);
      if (s.packet_size_bytes && rb.packet_size_bytes != *s.packet_size_bytes)
        refuse("GevSCPSPacketSize", std::to_string(rb.packet_size_bytes),
               "asked for " + std::to_string(*s.packet_size_bytes) + " bytes, the camera kept " +
                   std::to_string(rb.packet_size_bytes));
    } else if (s.packet_size_bytes || s.socket_buffer_bytes || s.frame_retention_us) {
      refuse("GigE stream settings", "not a GigE Vision camera",
             "packet_size_bytes, socket_buffer_bytes and frame_retention_us are for GigE cameras only");
    }
  }

  // Reads back what the camera now does: its pixel format (one this source measures) and region
  // (the one asked for, if any).
  void read_back(ArvCamera* cam, CameraReadback& rb) const {
    GError* e = nullptr;
    const char* pf = arv_camera_get_pixel_format_as_string(cam, &e);
    g_clear_error(&e);
    rb.pixel_format = pf ? pf : "";
    const ArvPixelFormat f = arv_camera_get_pixel_format(cam, &e);
    g_clear_error(&e);
    rb.sensor_bits = sensor_bits_of(f);
    if (rb.sensor_bits == 0)
      refuse("PixelFormat", "Mono8, Mono12 or Mono16 (set pixel_format)",
             "the camera delivers " + rb.pixel_format + ", which this source does not measure");
    arv_camera_get_region(cam, &rb.roi.x_px, &rb.roi.y_px, &rb.roi.width_px, &rb.roi.height_px, &e);
    g_clear_error(&e);
    if (settings.roi && !(rb.roi == *settings.roi))
      refuse("Region", "see readback", "the camera did not keep the region asked for");
  }

  void apply_settings(ArvCamera* cam, CameraReadback& rb) const {
    apply_pixel_format(cam);
    GError* e = nullptr;
    gint sw = 0, sh = 0;
    arv_camera_get_sensor_size(cam, &sw, &sh, &e);
    g_clear_error(&e);
    rb.sensor_width_px = sw, rb.sensor_height_px = sh;
    apply_region(cam, rb);
    const AcquisitionSettings& s = settings;
    apply_float_feature(cam, s.exposure_us, "ExposureTime", "ExposureTime or ExposureTimeAbs",
                        arv_camera_is_exposure_time_available, arv_camera_get_exposure_time_bounds,
                        arv_camera_set_exposure_time, arv_camera_get_exposure_time, rb.exposure_us);
    apply_float_feature(cam, s.gain, "Gain", "Gain or GainRaw", arv_camera_is_gain_available,
                        arv_camera_get_gain_bounds, arv_camera_set_gain, arv_camera_get_gain, rb.gain);
    apply_float_feature(cam, s.frame_rate_hz, "AcquisitionFrameRate", "AcquisitionFrameRate",
                        arv_camera_is_frame_rate_available, arv_camera_get_frame_rate_bounds,
                        arv_camera_set_frame_rate, arv_camera_get_frame_rate, rb.frame_rate_hz);
    apply_gige_stream(cam, rb);
    read_back(cam, rb);
  }

  // Opens a session: camera, settings, hook, stream, pool, acquisition. Throws on failure.
  Session* open_session() {
    GError* e = nullptr;
    ArvCamera* cam = arv_camera_new(id.c_str(), &e);
    if (!cam) throw std::runtime_error("aravis:" + id + ": cannot open the camera: " + take_message(e));
    auto* s = new Session;
    s->camera = cam;
    s->generation = next_generation++;
    try {
      arv_camera_set_range_check_policy(cam, ARV_RANGE_CHECK_POLICY_ENABLE);
      ArvDevice* dev = arv_camera_get_device(cam);
      s->lost_handler = g_signal_connect(dev, "control-lost", G_CALLBACK(&Impl::on_control_lost), s);
      CameraReadback& rb = s->readback;
      // Each string points into Aravis' feature cache, which the next read may reallocate:
      // copied at once.
      auto text = [](const char* t) { return std::string(t ? t : ""); };
      rb.device_id = text(arv_camera_get_device_id(cam, nullptr));
      rb.model = text(arv_camera_get_model_name(cam, nullptr));
      rb.serial = text(arv_camera_get_device_serial_number(cam, nullptr));
      rb.protocol = arv_camera_is_gv_device(cam) ? "GigEVision" : arv_camera_is_uv_device(cam) ? "USB3Vision" : "Fake";
      apply_settings(cam, rb);
      if (on_open) on_open(cam);
      rb.payload_bytes = arv_camera_get_payload(cam, &e);
      if (e) throw std::runtime_error("aravis:" + id + ": payload size: " + take_message(e));
      s->stream = arv_camera_create_stream(cam, nullptr, nullptr, &e);
      if (!s->stream) throw std::runtime_error("aravis:" + id + ": cannot create the stream: " + take_message(e));
      if (ARV_IS_GV_STREAM(s->stream)) {
        g_object_set(s->stream, "packet-resend",
                     settings.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                     nullptr);
        if (settings.socket_buffer_bytes)
          g_object_set(s->stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                       gint(*settings.socket_buffer_bytes), nullptr);
        if (settings.frame_retention_us)
          g_object_set(s->stream, "frame-retention", guint(*settings.frame_retention_us), nullptr);
      }
      for (int i = 0; i < settings.buffers; ++i)
        arv_stream_push_buffer(s->stream, arv_buffer_new_allocate(rb.payload_bytes));
      arv_camera_start_acquisition(cam, &e);
      if (e) throw std::runtime_error("aravis:" + id + ": cannot start acquisition: " + take_message(e));
    } catch (...) {
      close_session(s, true);
      throw;
    }
    return s;
  }

  void add_counters(ArvStream* st) {  // with m held
    const StreamCounters c = counters_of(st);
    base.completed += c.completed, base.failures += c.failures, base.underruns += c.underruns;
    base.missing += c.missing, base.resend_requests += c.resend_requests, base.resent += c.resent;
  }

  // Tears a session down (its counters already in `base`, or no longer wanted). `alive`: the
  // camera still answers, so acquisition is stopped first; against a dead GigE camera that alone
  // times out after 2.5 s, so it is skipped.
  void close_session(Session* s, bool alive) {
    if (s->camera && s->stream && alive) {
      GError* e = nullptr;
      arv_camera_stop_acquisition(s->camera, &e);
      g_clear_error(&e);
    }
    g_clear_object(&s->stream);  // joins the stream thread, frees the pushed buffers
    if (s->camera && s->lost_handler) g_signal_handler_disconnect(arv_camera_get_device(s->camera), s->lost_handler);
    g_clear_object(&s->camera);
    delete s;
  }

  // Takes the current session away from the measuring thread, waits until no pop runs on it.
  // Its counters join `base` here, so status() never goes back while it is torn down.
  Session* retire(const std::string& why) {
    std::unique_lock<std::mutex> lk(m);
    Session* s = current;
    current = nullptr;
    state = "lost: " + why;
    if (s && s->stream) add_counters(s->stream);
    session_cv.wait(lk, [&] { return s == nullptr || s->users.load() == 0; });
    return s;
  }

  // The camera's gain read again: another controller of the camera, or its own auto gain, may
  // have changed it while it streams. Frames from then on say the new value (Frame::camera_gain),
  // which restarts the vision service's running gain estimate.
  static constexpr int64_t kGainPollUs = 1'000'000;
  int64_t last_gain_poll_us = 0;
  std::uint64_t events_at_gain_poll = ~0ull;
  void poll_gain(Session* s) {
    GError* e = nullptr;
    const bool available = arv_camera_is_gain_available(s->camera, &e);
    g_clear_error(&e);
    if (!available) return;
    const double g = arv_camera_get_gain(s->camera, &e);
    const bool ok = e == nullptr;
    g_clear_error(&e);
    if (!ok) return;
    std::lock_guard<std::mutex> lk(m);
    last_readback.gain = g;
  }

  void run_worker() {
    using namespace std::chrono;
    // A slow free-running camera is not a lost one: never less than three frame periods.
    int64_t lost_after_us = settings.frame_timeout_us * settings.lost_after_timeouts;
    if (current && current->readback.frame_rate_hz && *current->readback.frame_rate_hz > 0)
      lost_after_us = std::max(lost_after_us, int64_t(3e6 / *current->readback.frame_rate_hz));
    std::uint64_t last_events = ~0ull;
    int64_t last_progress_us = steady_us();
    while (true) {
      {
        std::unique_lock<std::mutex> lk(m);
        worker_cv.wait_for(lk, milliseconds(50), [&] { return stop; });
        if (stop) return;
      }
      Session* s = current;  // only this thread changes it (besides the destructor, after join)
      if (s) {
        const StreamCounters c = counters_of(s->stream);
        const std::uint64_t events = c.completed + c.failures + c.underruns;
        const int64_t now = steady_us();
        if (events != last_events) last_events = events, last_progress_us = now;
        // Before a session's first buffer a camera may still be starting (packet-size test,
        // first exposure): one second more.
        const int64_t limit_us = lost_after_us + (events == 0 ? 1'000'000 : 0);
        std::string why;
        if (s->control_lost.load()) why = "control lost";
        else if (now - last_progress_us > limit_us)
          why = "no frame for " + std::to_string(settings.lost_after_timeouts) + " frame timeouts";
        if (why.empty()) {
          // Only while frames arrive: a read from a camera that stopped answering would hold this
          // thread for the control channel's timeouts, and with it the watch for a lost camera.
          if (now - last_gain_poll_us >= kGainPollUs && events != events_at_gain_poll &&
              now - last_progress_us < kGainPollUs / 4) {
            last_gain_poll_us = now;
            events_at_gain_poll = events;
            poll_gain(s);
          }
          continue;
        }
        const int64_t t0 = steady_us();
        close_session(retire(why), false);
        char took[64];
        std::snprintf(took, sizeof took, "; closed in %.2f s", double(steady_us() - t0) * 1e-6);
        std::lock_guard<std::mutex> lk(m);
        state += took;
      }
      // Reopen until it works or the source is destroyed.
      while (true) {
        {
          std::lock_guard<std::mutex> lk(m);
          if (stop) return;
          if (state.rfind("reopening", 0) != 0) state = "reopening (" + state + ")";
        }
        try {
          Session* n = open_session();
          std::lock_guard<std::mutex> lk(m);
          current = n;
          last_readback = n->readback;
          ++reconnects;
          state = "streaming";
          last_events = ~0ull;
          last_progress_us = steady_us();
          session_cv.notify_all();
          break;
        } catch (const std::exception& ex) {
          std::unique_lock<std::mutex> lk(m);
          state = std::string("reopening: ") + ex.what();
          worker_cv.wait_for(lk, milliseconds(500), [&] { return stop; });
        }
      }
    }
  }

  // The buffer the last frame wrapped goes back to its stream, or is freed if that stream is
  // gone.
  void release_held() {
    if (!held) return;
    ArvBuffer* b = held;
    held = nullptr;
    {
      std::lock_guard<std::mutex> lk(m);
      if (current && current->generation == held_generation) {
        arv_stream_push_buffer(current->stream, b);
        return;
      }
    }
    g_object_unref(b);
  }

  // Pops the next complete buffer (timeout_us 0: only one already waiting) and wraps it.
  bool take(Frame& out, std::int64_t timeout_us) {
    release_held();
    const int64_t deadline = steady_us() + timeout_us;
    while (true) {
      Session* s = nullptr;
      std::uint64_t generation = 0;
      {
        std::unique_lock<std::mutex> lk(m);
        if (!current && timeout_us > 0)
          session_cv.wait_for(lk, std::chrono::microseconds(std::max<int64_t>(0, deadline - steady_us())),
                              [&] { return current != nullptr; });
        s = current;
        if (!s) return false;
        generation = s->generation;
        s->users.fetch_add(1);  // the worker does not tear `s` down while this is > 0
      }
      const int64_t left = deadline - steady_us();
      ArvBuffer* b = timeout_us > 0 && left > 0 ? arv_stream_timeout_pop_buffer(s->stream, guint64(left))
                                                : arv_stream_try_pop_buffer(s->stream);
      {
        std::lock_guard<std::mutex> lk(m);
        const bool still_current = current == s;
        if (s->users.fetch_sub(1) == 1) session_cv.notify_all();
        // From here on `s` may be deleted: only `generation` is used.
        if (b && !still_current) {
          g_object_unref(b);  // popped while the session was retired: it is ours to free
          return false;
        }
      }
      if (!b) return false;
      if (arv_buffer_get_status(b) == ARV_BUFFER_STATUS_SUCCESS && wrap(b, generation, out)) return true;
      // Incomplete (missing packets, timed out, aborted, short): counted by the stream (or by
      // `refused`), never delivered; the buffer goes straight back.
      {
        std::lock_guard<std::mutex> lk(m);
        if (current && current->generation == generation) arv_stream_push_buffer(current->stream, b);
        else g_object_unref(b);
      }
      // A try-pop goes on through what is waiting; a timed pop until its deadline.
      if (timeout_us > 0 && steady_us() >= deadline) return false;
    }
  }

  bool wrap(ArvBuffer* b, std::uint64_t generation, Frame& out) {
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(b);
    const int bits = sensor_bits_of(pf);
    const int w = arv_buffer_get_image_width(b), h = arv_buffer_get_image_height(b);
    std::size_t size = 0;
    void* data = const_cast<void*>(arv_buffer_get_image_data(b, &size));
    const std::size_t need = std::size_t(w) * std::size_t(h) * (bits > 8 ? 2u : 1u);
    // The in-process fake camera reports size 0 for buffers it filled through a fill pattern;
    // the buffer was allocated for the payload, which the fake checked before filling.
    if (size == 0 && arv_buffer_get_payload_type(b) == ARV_BUFFER_PAYLOAD_TYPE_IMAGE) {
      std::size_t raw = 0;
      data = const_cast<void*>(arv_buffer_get_data(b, &raw));
      size = raw == 0 ? need : raw;
    }
    if (bits == 0 || w <= 0 || h <= 0 || !data || size < need) {
      std::lock_guard<std::mutex> lk(m);
      ++refused;
      return false;
    }
    if (generation != clock_generation) {  // a new session: the camera's clock may have restarted
      clock.reset();
      clock_generation = generation;
    }
    const std::int64_t cam_ns = std::int64_t(arv_buffer_get_timestamp(b));
    const std::int64_t host_ns = std::int64_t(arv_buffer_get_system_timestamp(b));
    std::int64_t wall_ns = host_ns;
    if (cam_ns != 0 && host_ns != 0) {
      const std::int64_t off = clock.add(host_ns, cam_ns);
      offset_ns.store(off);
      have_offset.store(true);
      wall_ns = cam_ns + off;
    }
    out.image = cv::Mat(h, w, bits > 8 ? CV_16UC1 : CV_8UC1, data);
    out.sensor_bits = bits;
    out.index = delivered++;
    std::snprintf(name, sizeof name, "aravis:%lld", static_cast<long long>(arv_buffer_get_frame_id(b)));
    out.name.assign(name);
    out.reason.clear();
    out.exposure_us.reset();
    out.windows_only = false;
    out.capture_wall_us = host_ns != 0 ? std::optional<std::int64_t>(wall_ns / 1000) : std::nullopt;
    {
      // The gain the last (re)open set or read back: a change restarts the running gain estimate.
      std::lock_guard<std::mutex> lk(m);
      out.camera_gain = last_readback.gain;
    }
    held = b;
    held_generation = generation;
    return true;
  }
};

AravisSource::AravisSource(std::string id, AcquisitionSettings settings)
    : AravisSource(std::move(id), std::move(settings), nullptr) {}

AravisSource::AravisSource(std::string id, AcquisitionSettings settings, CameraOpenHook on_open)
    : impl_(std::make_unique<Impl>()) {
  if (const auto problem = check_acquisition_settings(settings))
    throw std::invalid_argument("aravis:" + id + ": acquisition setting '" + problem->key + "': " + problem->why);
  impl_->id = std::move(id);
  impl_->settings = std::move(settings);
  impl_->on_open = std::move(on_open);
  impl_->clock = ClockOffsetEstimator(impl_->settings.timestamp_window);
  impl_->current = impl_->open_session();
  impl_->last_readback = impl_->current->readback;
  impl_->worker = std::thread([this] { impl_->run_worker(); });
}

AravisSource::~AravisSource() {
  {
    std::lock_guard<std::mutex> lk(impl_->m);
    impl_->stop = true;
  }
  impl_->worker_cv.notify_all();
  impl_->worker.join();
  impl_->release_held();
  if (impl_->current) {
    Session* s = impl_->current;
    impl_->current = nullptr;
    impl_->close_session(s, !s->control_lost.load());
  }
}

bool AravisSource::next(Frame& out) {
  return impl_->take(out, std::max<std::int64_t>(1, impl_->settings.frame_timeout_us));
}

bool AravisSource::next_before(std::int64_t, Frame& out) { return impl_->take(out, 0); }

std::optional<SourceStatus> AravisSource::status() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  StreamCounters c = impl_->base;
  if (impl_->current) {
    const StreamCounters now = counters_of(impl_->current->stream);
    c.completed += now.completed, c.failures += now.failures, c.underruns += now.underruns;
    c.missing += now.missing, c.resend_requests += now.resend_requests, c.resent += now.resent;
  }
  SourceStatus st;
  st.connected = impl_->current != nullptr;
  st.frames_completed = c.completed - std::min(c.completed, impl_->refused);
  st.frames_incomplete = c.failures + impl_->refused;
  st.underruns = c.underruns;
  st.missing_packets = c.missing;
  st.resend_requests = c.resend_requests;
  st.resent_packets = c.resent;
  st.reconnects = impl_->reconnects;
  st.state = impl_->state;
  return st;
}

const std::string& AravisSource::id() const { return impl_->id; }
const AcquisitionSettings& AravisSource::settings() const { return impl_->settings; }

CameraReadback AravisSource::readback() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  return impl_->last_readback;
}

std::optional<std::int64_t> AravisSource::clock_offset_us() const {
  if (!impl_->have_offset.load()) return std::nullopt;
  return impl_->offset_ns.load() / 1000;
}

}  // namespace rrr::vision
