// rrr_aravis_fake_gv_server <interface>: ArvGvFakeCamera ("GV01") serving the LED plate at
// test::kTruth (Mono8 and Mono16) over real GigE Vision on <interface> until SIGTERM, for the
// veth test (test_gv_veth.sh), where camera and host live in two namespaces. Refuses to start
// outside a private network namespace. Prints "ready" once it serves.
#include <csignal>
#include <cstdio>

#include <arv.h>

#include "led_plate.hpp"
#include "netns_guard.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
rrr::vision::test::LedPlate* g_plate8 = nullptr;
rrr::vision::test::LedPlate* g_plate16 = nullptr;
void fill(ArvBuffer* b, void*, guint32 e, guint32 g, ArvPixelFormat f) {
  rrr::vision::test::fill_led_plate(b, f == ARV_PIXEL_FORMAT_MONO_16 ? g_plate16 : g_plate8, e, g, f);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <interface>\n", argv[0]);
    return 2;
  }
  const std::string why = rrr::vision::test::network_unsafe();
  if (!why.empty()) {
    std::fprintf(stderr, "refusing to serve a GigE Vision camera: %s\n", why.c_str());
    return 1;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  rrr::vision::test::LedPlate plate8(8, 4), plate16(16, 4);
  g_plate8 = &plate8, g_plate16 = &plate16;
  ArvGvFakeCamera* gv = arv_gv_fake_camera_new_full(argv[1], "GV01", nullptr);
  if (!arv_gv_fake_camera_is_running(gv)) {
    std::fprintf(stderr, "the fake camera does not run on '%s'\n", argv[1]);
    g_object_unref(gv);
    return 1;
  }
  arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(gv), fill, nullptr);
  std::printf("ready\n");
  std::fflush(stdout);
  while (!g_stop) g_usleep(50'000);
  g_object_unref(gv);
  std::printf("served %u frames (%u of another size)\n", plate8.fills.load() + plate16.fills.load(),
              plate8.mismatched.load() + plate16.mismatched.load());
  return 0;
}
