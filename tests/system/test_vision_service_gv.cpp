// The vision service as a process (rrr-vision --source aravis:127.0.0.1) against a GigE Vision
// camera: ArvGvFakeCamera served from this test on `lo`, its pictures the LED plate rendered at
// a pose the test chose. Poses and the service's status are read on LCM (udpm, ttl=0). The
// camera is then stopped and started again: the service must say it lost the camera, publish
// no pose until it is back, then say so and measure again.
// NETWORK SAFETY: runs only in a private network namespace (scripts/in_netns.sh), where lo is
// the only interface up; the camera is opened by address, never discovered.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <ifaddrs.h>
#include <net/if.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <arv.h>
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "led_plate.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "rrr/vision/stage_calibration.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/vision_status_t.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;

// Empty when only lo is up and this is not PID 1's network namespace.
std::string network_unsafe() {
  std::error_code ec;
  if (std::filesystem::read_symlink("/proc/self/ns/net", ec) == std::filesystem::read_symlink("/proc/1/ns/net", ec))
    return "in PID 1's network namespace";
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "getifaddrs failed";
  std::string why;
  for (ifaddrs* a = list; a && why.empty(); a = a->ifa_next)
    if (std::string(a->ifa_name) != "lo" && (a->ifa_flags & IFF_UP)) why = std::string("interface ") + a->ifa_name + " is up";
  freeifaddrs(list);
  return why;
}

struct Bus {
  std::vector<std::pair<Clock::time_point, rrr_msgs::pose_measurement_t>> poses;
  std::vector<std::pair<Clock::time_point, rrr_msgs::vision_status_t>> status;
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
    poses.push_back({Clock::now(), *m});
  }
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::vision_status_t* m) {
    status.push_back({Clock::now(), *m});
  }
};

// The fake camera's GenICam description with Mono12 among its pixel formats (Aravis' fake has
// Mono8 and Mono16 only; its fill callback and payload follow the format's bits per pixel).
std::string genicam_with_mono12(const std::string& dir) {
  ArvFakeCamera* fake = arv_fake_camera_new("XML");
  size_t size = 0;
  const char* xml = arv_fake_camera_get_genicam_xml(fake, &size);
  std::string s(xml, size);
  g_object_unref(fake);
  const std::string mono16 = "<EnumEntry Name=\"Mono16\"";
  const auto at = s.find(mono16);
  if (at == std::string::npos) return "";
  s.insert(at, "<EnumEntry Name=\"Mono12\" NameSpace=\"Standard\"><Value>" +
                   std::to_string(ARV_PIXEL_FORMAT_MONO_12) + "</Value></EnumEntry>\n\t\t");
  const std::string path = dir + "/fake-mono12.xml";
  std::ofstream(path) << s;
  return path;
}

// The GigE Vision camera: serving while it exists, on `lo` (127.0.0.1) or at another address.
struct Camera {
  explicit Camera(rrr::vision::test::LedPlate& plate, const std::string& genicam = "",
                  const char* where = "lo", const char* serial = "SVC01") {
    gv = arv_gv_fake_camera_new_full(where, serial, genicam.empty() ? nullptr : genicam.c_str());
    if (gv) arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(gv), rrr::vision::test::fill_led_plate, &plate);
  }
  ~Camera() {
    if (gv) g_object_unref(gv);
  }
  bool running() const { return gv && arv_gv_fake_camera_is_running(gv); }
  ArvGvFakeCamera* gv = nullptr;
};

// rrr measure's CSV: rows with status ok, and the error of their mean pose, um (rows that are
// not ok make the count differ).
std::pair<int, double> mean_error_of_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  double x = 0, y = 0, phi = 0;
  int n = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[6];
    for (auto& v : f) std::getline(ss, v, ',');
    if (f[5] != "ok") continue;
    x += std::stod(f[1]);
    y += std::stod(f[2]);
    phi += std::stod(f[3]);
    ++n;
  }
  if (n == 0) return {0, NAN};
  return {n, rrr::vision::test::LedPlate::error_um(rrr::Pose{x / n, y / n, phi / n})};
}

// Starts a program of this build with `args`; its pid.
pid_t spawn(const std::string& bin, std::vector<std::string> args) {
  args.insert(args.begin(), bin);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, bin.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

double error_um(const rrr_msgs::pose_measurement_t& m) {
  return rrr::vision::test::LedPlate::error_um(rrr::Pose{m.x_nm * 1e-6, m.y_nm * 1e-6, m.phi_nrad * 1e-9});
}

// Error of the mean pose of poses[from, to), um, and the worst single one.
std::pair<double, double> errors_um(const std::vector<std::pair<Clock::time_point, rrr_msgs::pose_measurement_t>>& poses,
                                    size_t from, size_t to) {
  double x = 0, y = 0, phi = 0, worst = 0;
  for (size_t i = from; i < to; ++i) {
    x += poses[i].second.x_nm * 1e-6;
    y += poses[i].second.y_nm * 1e-6;
    phi += poses[i].second.phi_nrad * 1e-9;
    worst = std::max(worst, error_um(poses[i].second));
  }
  const double n = static_cast<double>(to - from);
  return {rrr::vision::test::LedPlate::error_um(rrr::Pose{x / n, y / n, phi / n}), worst};
}

// Every test: only in a private namespace, only the GigE Vision interface of Aravis.
class VisionServiceGv : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string why = network_unsafe();
    if (!why.empty()) GTEST_FAIL() << "refusing to run a GigE Vision test: " << why << " (run under scripts/in_netns.sh)";
    arv_disable_interface("USB3Vision");
    arv_disable_interface("Fake");
  }
  // The plate's true camera and stage files in dir/name (camera.yaml, stage.yaml); the folder.
  static std::string calibration_files(const rrr::vision::test::LedPlate& plate, const std::string& name) {
    const std::string dir = std::string(RRR_TEST_DIR) + "/" + name;
    std::filesystem::create_directories(dir);
    rrr::vision::save_camera_calibration(plate.model.camera, dir + "/camera.yaml");
    rrr::vision::save_stage_calibration(plate.model.stage, dir + "/stage.yaml");
    return dir;
  }
};

TEST_F(VisionServiceGv, MeasuresTheCameraAndSaysWhenItIsLostAndBack) {

  rrr::vision::test::LedPlate plate(8, 4);
  const std::string dir = calibration_files(plate, "vision_service_gv");

  const char* url = "udpm://239.255.76.67:7667?ttl=0";
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good());
  Bus bus;
  lcm.subscribe(rrr::channels::kPose, &Bus::on_pose, &bus);
  lcm.subscribe(rrr::channels::kVisionStatus, &Bus::on_status, &bus);
  auto pump_until = [&](double s, auto done) {
    const auto t_end = Clock::now() + std::chrono::duration<double>(s);
    while (Clock::now() < t_end && !done()) lcm.handleTimeout(50);
    return done();
  };

  auto cam = std::make_unique<Camera>(plate);
  ASSERT_TRUE(cam->running()) << "the fake GigE Vision camera did not start on lo";

  const std::string roi = "0,0," + std::to_string(plate.width()) + "," + std::to_string(plate.height());
  const pid_t pid = spawn(RRR_VISION_BIN, {"--lcm-url", url, "--source", "aravis:127.0.0.1", "--camera",
                                          dir + "/camera.yaml", "--stage", dir + "/stage.yaml", "--roi", roi,
                                          "--frame-rate-hz", "10", "--duration", "60", "--no-rt"});
  ASSERT_GT(pid, 0);
  struct Reap {
    pid_t pid;
    ~Reap() {
      kill(pid, SIGTERM);
      int st = 0;
      waitpid(pid, &st, 0);
    }
  } reap{pid};

  // Streaming: 12 poses, their mean within 1 um of the truth.
  auto ok_poses = [&](size_t from) {
    size_t n = 0;
    for (size_t i = from; i < bus.poses.size(); ++i) n += bus.poses[i].second.status == rrr_msgs::pose_measurement_t::STATUS_OK;
    return n;
  };
  ASSERT_TRUE(pump_until(30, [&] { return ok_poses(0) >= 12; })) << "poses: " << bus.poses.size();
  for (const auto& [t, m] : bus.poses) ASSERT_EQ(m.status, rrr_msgs::pose_measurement_t::STATUS_OK);
  const auto [mean_err, worst] = errors_um(bus.poses, 0, bus.poses.size());
  std::printf("streaming: %zu poses, error of the mean %.3f um, worst single %.3f um\n", bus.poses.size(), mean_err,
              worst);
  EXPECT_LT(mean_err, rrr::vision::test::kTolUm);
  ASSERT_FALSE(bus.status.empty());
  EXPECT_EQ(bus.status.back().second.connected, 1);
  EXPECT_EQ(bus.status.back().second.source, "aravis:127.0.0.1");
  EXPECT_EQ(bus.status.back().second.has_camera_counters, 1);
  EXPECT_GT(bus.status.back().second.frames_completed, 0);

  // Stopped: the service says so.
  const auto t_stop = Clock::now();
  cam.reset();
  auto lost_at = [&]() -> std::optional<size_t> {
    for (size_t i = 0; i < bus.status.size(); ++i)
      if (bus.status[i].first > t_stop && bus.status[i].second.connected == 0) return i;
    return std::nullopt;
  };
  ASSERT_TRUE(pump_until(20, [&] { return lost_at().has_value(); })) << "the service never said the camera was lost";
  const auto lost = bus.status[*lost_at()];
  std::printf("lost: said %.1f s after the stop (%s)\n",
              std::chrono::duration<double>(lost.first - t_stop).count(), lost.second.state.c_str());

  // Started again after 2 s down: back, reconnect counted, poses again.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  while (lcm.handleTimeout(0) > 0) {
  }
  const auto t_start = Clock::now();
  const size_t poses_before = bus.poses.size();
  for (size_t i = 0; i < bus.poses.size(); ++i)
    EXPECT_LT(bus.poses[i].first, lost.first) << "pose " << i << " published while the camera was lost";
  cam = std::make_unique<Camera>(plate);
  ASSERT_TRUE(cam->running());
  auto back_at = [&]() -> std::optional<size_t> {
    for (size_t i = 0; i < bus.status.size(); ++i)
      if (bus.status[i].first > t_start && bus.status[i].second.connected == 1) return i;
    return std::nullopt;
  };
  ASSERT_TRUE(pump_until(30, [&] { return back_at().has_value() && ok_poses(poses_before) >= 12; }))
      << "not back: " << bus.poses.size() - poses_before << " poses since the restart";
  const auto back = bus.status[*back_at()];
  std::printf("back: said %.1f s after the restart, %lld reconnects\n",
              std::chrono::duration<double>(back.first - t_start).count(),
              static_cast<long long>(back.second.reconnects));
  EXPECT_GE(back.second.reconnects, 1);
  for (size_t i = poses_before; i < bus.poses.size(); ++i)
    EXPECT_EQ(bus.poses[i].second.status, rrr_msgs::pose_measurement_t::STATUS_OK);
  const auto [mean_after, worst_after] = errors_um(bus.poses, poses_before, bus.poses.size());
  std::printf("after the restart: %zu poses, error of the mean %.3f um, worst single %.3f um\n",
              bus.poses.size() - poses_before, mean_after, worst_after);
  EXPECT_LT(mean_after, rrr::vision::test::kTolUm);
}

// `rrr measure --source aravis:ADDRESS --frames 12`: the same camera through the command line,
// the CSV's mean pose within 1 um of the truth; and a camera that is not there is an error.
TEST_F(VisionServiceGv, MeasureCommandTakesItsFramesFromTheCamera) {
  rrr::vision::test::LedPlate plate(8, 4);
  const std::string dir = calibration_files(plate, "measure_gv");
  Camera cam(plate);
  ASSERT_TRUE(cam.running());
  const std::string roi = "0,0," + std::to_string(plate.width()) + "," + std::to_string(plate.height());
  auto run = [&](const std::string& source) {
    const pid_t pid = spawn(RRR_BIN, {"measure", "--camera", dir + "/camera.yaml", "--stage", dir + "/stage.yaml",
                                      "--source", source, "--frames", "12", "--track", "--roi", roi, "--out",
                                      dir + "/poses.csv"});
    int st = -1;
    if (pid > 0) waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  ASSERT_EQ(run("aravis:127.0.0.1"), 0);
  const auto [n, err] = mean_error_of_csv(dir + "/poses.csv");
  ASSERT_EQ(n, 12);
  std::printf("rrr measure: 12 frames from the camera, error of the mean %.3f um\n", err);
  EXPECT_LT(err, rrr::vision::test::kTolUm);
  // Nobody at 127.0.0.2: an error (exit 1), not a CSV of nothing.
  EXPECT_EQ(run("aravis:127.0.0.2"), 1);
}

// A 12-bit camera (Mono12, right-aligned in 16-bit pixels) through `rrr measure`: the detector
// takes the depth from the camera when the camera file does not say it; and a camera file that
// says 12 bits refuses a camera set to Mono16.
TEST_F(VisionServiceGv, TwelveBitCameraThroughTheCommandLine) {
  rrr::vision::test::LedPlate plate(12, 4);
  const std::string dir = calibration_files(plate, "measure_gv12");
  rrr::vision::CameraCalibration cam_file = plate.model.camera;
  cam_file.sensor_bits = 0;  // the depth from the camera's pixel format
  rrr::vision::save_camera_calibration(cam_file, dir + "/camera.yaml");
  cam_file.sensor_bits = 12;
  rrr::vision::save_camera_calibration(cam_file, dir + "/camera12.yaml");
  const std::string xml = genicam_with_mono12(dir);
  ASSERT_FALSE(xml.empty()) << "no Mono16 entry in the fake camera's GenICam file to put Mono12 beside";
  Camera cam(plate, xml);
  ASSERT_TRUE(cam.running());
  const std::string roi = "0,0," + std::to_string(plate.width()) + "," + std::to_string(plate.height());
  auto run = [&](const std::string& camera_file, const std::string& format) {
    const pid_t pid = spawn(RRR_BIN, {"measure", "--camera", camera_file, "--stage", dir + "/stage.yaml", "--source",
                                      "aravis:127.0.0.1", "--pixel-format", format, "--frames", "12", "--roi", roi,
                                      "--out", dir + "/poses.csv"});
    int st = -1;
    if (pid > 0) waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  ASSERT_EQ(run(dir + "/camera.yaml", "Mono12"), 0);
  EXPECT_EQ(plate.mismatched.load(), 0u) << "frames the fill could not match to the buffer";
  const auto [n, err] = mean_error_of_csv(dir + "/poses.csv");
  ASSERT_EQ(n, 12);
  std::printf("rrr measure, Mono12: 12 frames from the camera, error of the mean %.3f um\n", err);
  EXPECT_LT(err, rrr::vision::test::kTolUm);
  EXPECT_EQ(run(dir + "/camera12.yaml", "Mono16"), 2);
}

// `rrr calibrate stage` with its reference plate and home frames taken from cameras: one
// camera shows the dot plate, a second (at 127.0.0.2, an address the test adds to this
// namespace's lo) the platform at home. The stage file it writes measures the LED plate at
// another pose within 1 um of the truth.
TEST_F(VisionServiceGv, CalibrateStageTakesItsFramesFromCameras) {
  ASSERT_EQ(std::system("ip addr add 127.0.0.2/8 dev lo 2>/dev/null || ip addr show dev lo | grep -q 127.0.0.2"), 0);
  rrr::vision::test::LedPlate home(8, 4, rrr::Pose{0, 0, 0});
  rrr::vision::test::LedPlate dots(8, 1, rrr::Pose{0, 0, 0});
  dots.frames.clear();
  for (std::uint64_t k = 0; k < 3; ++k)
    dots.frames.push_back(rrr::vision::render_dot_plate(dots.scene, rrr::vision::DotPlate{}, 500 + k));
  const std::string dir = calibration_files(home, "calibrate_stage_gv");
  Camera plate_camera(dots, "", "lo", "PLATE");
  Camera home_camera(home, "", "127.0.0.2", "HOME");
  ASSERT_TRUE(plate_camera.running());
  ASSERT_TRUE(home_camera.running()) << "no fake camera at 127.0.0.2";
  const std::string roi = "0,0," + std::to_string(home.width()) + "," + std::to_string(home.height());
  const pid_t pid = spawn(RRR_BIN, {"calibrate", "stage", "--camera", dir + "/camera.yaml", "--plate",
                                    "aravis:127.0.0.1", "--home", "aravis:127.0.0.2", "--frames", "12", "--roi", roi,
                                    "--no-refine-distortion", "--out", dir + "/stage-from-cameras.yaml"});
  int st = -1;
  ASSERT_GT(pid, 0);
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "rrr calibrate stage failed";
  EXPECT_EQ(dots.mismatched.load() + home.mismatched.load(), 0u);

  rrr::vision::VisionModel model = home.model;
  model.stage = rrr::vision::load_stage_calibration(dir + "/stage-from-cameras.yaml");
  EXPECT_EQ(model.stage.layout_frames, 12);
  rrr::vision::test::LedPlate at(8, 12);  // at kTruth, 12 noise draws
  rrr::vision::MeasureState state;
  double x = 0, y = 0, phi = 0;
  for (const cv::Mat& f : at.frames) {
    const rrr::vision::Measurement m = rrr::vision::measure_frame(f, model, state, false);
    ASSERT_EQ(m.status, rrr::vision::MeasureStatus::ok) << m.reason;
    x += m.X_stage_platform.x_mm;
    y += m.X_stage_platform.y_mm;
    phi += m.X_stage_platform.phi_rad;
  }
  const double n = double(at.frames.size());
  const double err = rrr::vision::test::LedPlate::error_um(rrr::Pose{x / n, y / n, phi / n});
  std::printf("calibrate stage from two cameras: the LED plate at (%.3f, %.3f) mm measured %.3f um from the truth\n",
              rrr::vision::test::kTruth.x_mm, rrr::vision::test::kTruth.y_mm, err);
  EXPECT_LT(err, rrr::vision::test::kTolUm);
}

// `rrr calibrate camera --source aravis:ADDRESS --views 15`: Zhang's method on board views taken
// from the camera (one frame each; the fake shows 15 views of a chessboard in turn), each kept
// as a PNG; the focal lengths within 0.5 % and the principal point within 2 px of the truth.
TEST_F(VisionServiceGv, CalibrateCameraTakesItsBoardViewsFromTheCamera) {
  rrr::vision::test::LedPlate board(8, 1, rrr::Pose{0, 0, 0});
  board.frames.clear();
  std::uint64_t seed = 100;
  for (const auto& v : rrr::vision::chessboard_views(board.scene, 9, 6, 25.0, 15))
    board.frames.push_back(rrr::vision::render_chessboard(board.scene, 9, 6, 25.0, v, seed++));
  const std::string dir = calibration_files(board, "calibrate_camera_gv");
  Camera cam(board);
  ASSERT_TRUE(cam.running());
  const std::string roi = "0,0," + std::to_string(board.width()) + "," + std::to_string(board.height());
  const pid_t pid = spawn(RRR_BIN, {"calibrate", "camera", "--source", "aravis:127.0.0.1", "--views", "15", "--roi",
                                    roi, "--board", "9x6", "--square-mm", "25", "--out", dir + "/zhang.yaml"});
  int st = -1;
  ASSERT_GT(pid, 0);
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "rrr calibrate camera failed";
  EXPECT_TRUE(std::filesystem::exists(dir + "/zhang-view15.png"));
  const rrr::vision::CameraCalibration e = rrr::vision::load_camera_calibration(dir + "/zhang.yaml");
  const rrr::vision::CameraCalibration& t = board.scene.camera;
  std::printf("calibrate camera from the camera: fx %+.3f %%, fy %+.3f %%, cx %+.2f px, cy %+.2f px\n",
              100 * (e.fx_px / t.fx_px - 1), 100 * (e.fy_px / t.fy_px - 1), e.cx_px - t.cx_px, e.cy_px - t.cy_px);
  EXPECT_LT(std::abs(e.fx_px / t.fx_px - 1), 0.005);
  EXPECT_LT(std::abs(e.fy_px / t.fy_px - 1), 0.005);
  EXPECT_LT(std::abs(e.cx_px - t.cx_px), 2.0);
  EXPECT_LT(std::abs(e.cy_px - t.cy_px), 2.0);
}

}  // namespace
