// rrr render | measure | calibrate camera | calibrate stage: thin shells over host/vision.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camera_options.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/vision/calibration.hpp"
#include "rrr/vision/frame_source.hpp"
#include "rrr/vision/online_gain.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "site_cli.hpp"

namespace rrr::cli {
namespace {

using namespace rrr::vision;

std::string fmt(double v, const char* f = "%.9g") {
  char buf[40];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// "9x6" -> (9, 6)
std::pair<int, int> parse_grid(const std::string& s, const std::string& what) {
  const auto x = s.find('x');
  double a = 0, b = 0;
  if (x == std::string::npos || !parse_double(s.substr(0, x), a) || !parse_double(s.substr(x + 1), b) || a < 2 ||
      b < 2 || a != std::floor(a) || b != std::floor(b))
    throw UsageError(what + " must be COLSxROWS, e.g. 9x6 (got '" + s + "')");
  return {int(a), int(b)};
}

std::string sibling(const std::string& out, const std::string& suffix) {
  std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

// An output path that can be written, checked before any work: its folder exists and, for an
// image, OpenCV has a writer for its extension. Each failure says which.
void check_output(const std::string& option, const std::string& path, bool image) {
  check_output_file(option, path);
  const std::filesystem::path p(path);
  if (image && !cv::haveImageWriter(path)) {
    throw UsageError(option + " " + path + ": no image format for '" + p.extension().string() +
                     "' (use .png, .tif or .bmp)");
  }
}

void write_image(const std::string& path, const cv::Mat& img) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw std::runtime_error("cannot write image " + path);
}

// --source: empty (none given) or the ID of `aravis:ID`; anything else is a usage error.
std::optional<std::string> source_camera(const std::string& source) {
  if (source.empty()) return std::nullopt;
  std::optional<std::string> id;
  try {
    id = camera_cli::aravis_id(source);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--source: ") + e.what());
  }
  if (!id) throw UsageError("--source must be aravis:ID (got '" + source + "')");
  return id;
}

// ---- render ----

struct RenderArgs {
  std::string pose = "0,0,0";
  std::uint64_t seed = 1;
  int count = 1;
  int bits = 8;
  std::string target = "leds";
  std::vector<int> hide;
  std::vector<std::string> strays;
  double vignetting = 0;
  double blur_px = -1, flux_e = -1, background_e = -1;
  int views = 15;
  std::string board = "9x6";
  double square_mm = 25;
  std::string out, camera_out, stage_out;
};

void run_render(const RenderArgs& a) {
  RenderConfig cfg = default_render_config();
  if (a.bits != 8 && a.bits != 12 && a.bits != 16) throw UsageError("--bits must be 8, 12 or 16");
  cfg.sensor.bit_depth = a.bits;
  // 12-, 16-bit: full well lands just above full scale, so the ADC clips first, as in 8-bit.
  if (a.bits == 12) cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 4125.0;
  if (a.bits == 16) cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 66000.0;
  if (a.blur_px >= 0) cfg.scene.blur_sigma_px = a.blur_px;
  if (a.flux_e >= 0) cfg.scene.led_flux_e = a.flux_e;
  if (a.background_e >= 0) cfg.scene.background_e = a.background_e;
  cfg.scene.vignetting = a.vignetting;
  for (int h : a.hide) {
    if (h < 1 || h > 3) throw UsageError("--hide takes marker numbers 1..3");
    cfg.scene.hidden_markers.push_back(h - 1);
  }
  for (const auto& s : a.strays) {
    const auto v = parse_triplet(s, "--stray (u_px,v_px,flux_e)");
    cfg.scene.strays.push_back(StrayBlob{v[0], v[1], v[2], 6, 2, 0.5});
  }
  const auto p = parse_triplet(a.pose, "--pose");
  const Pose pose{p[0], p[1], p[2]};
  const std::string cam_path = a.camera_out.empty() ? sibling(a.out, "-camera.yaml") : a.camera_out;
  const std::string stage_path = a.stage_out.empty() ? sibling(a.out, "-stage.yaml") : a.stage_out;
  check_output("--out", a.out, true);
  check_output("--camera-out", cam_path, false);
  check_output("--stage-out", stage_path, false);
  std::vector<std::string> written;
  auto numbered = [&](int k, int n) {
    if (n == 1) return a.out;
    std::filesystem::path o(a.out);
    char buf[16];
    std::snprintf(buf, sizeof buf, "-%04d", k);
    return (o.parent_path() / (o.stem().string() + buf + o.extension().string())).string();
  };
  if (a.target == "leds") {
    for (int k = 0; k < a.count; ++k) {
      if (a.count > 20 && k % 20 == 0) std::cerr << "render: " << k << "/" << a.count << "\n";
      const std::string path = numbered(k, a.count);
      write_image(path, render_frame(cfg, pose, a.seed + std::uint64_t(k)));
      written.push_back(path);
    }
  } else if (a.target == "plate") {
    DotPlate plate;
    for (int k = 0; k < a.count; ++k) {
      const std::string path = numbered(k, a.count);
      write_image(path, render_dot_plate(cfg, plate, a.seed + std::uint64_t(k)));
      written.push_back(path);
    }
  } else if (a.target == "board") {
    const auto [cols, rows] = parse_grid(a.board, "--board");
    const auto views = chessboard_views(cfg, cols, rows, a.square_mm, a.views);
    for (int k = 0; k < a.views; ++k) {
      std::cerr << "render: board view " << k + 1 << "/" << a.views << "\n";
      const std::string path = numbered(k, a.views);
      write_image(path, render_chessboard(cfg, cols, rows, a.square_mm, views[size_t(k)], a.seed + std::uint64_t(k)));
      written.push_back(path);
    }
  } else {
    throw UsageError("--target must be leds, plate or board");
  }
  save_camera_calibration(true_camera_calibration(cfg), cam_path);
  StageCalibration st = true_stage_calibration(cfg);
  save_stage_calibration(st, stage_path);
  for (const auto& w : written) std::cout << w << "\n";
  std::cout << cam_path << "\n" << stage_path << "\n";
  if (a.target == "leds") {
    const auto uv = marker_image_truth(cfg, pose);
    for (size_t k = 0; k < uv.size(); ++k)
      std::cerr << "marker " << k + 1 << " truth: u " << fmt(uv[k].x(), "%.4f") << " v " << fmt(uv[k].y(), "%.4f")
                << " px, CRB " << fmt(centroid_crb_px(cfg, pose, int(k)), "%.5f") << " px\n";
  }
}

// ---- measure ----

struct MeasureArgs {
  std::string camera, stage, out, video, plot, source;
  camera_cli::CameraOptions camera_options;
  double true_x_mm = NAN, true_y_mm = NAN;
  bool track = false;
  double gain = -1, threshold = -1;
  long frames = -1;
  std::vector<std::string> images;
  // The running gain estimate: on when neither --gain-e-per-dn nor the camera file gives a gain,
  // or asked for; off when refused.
  bool estimate_gain = false, no_estimate_gain = false;
};

// The running gain estimate over the frames measure reads (online_gain.hpp), as rrr-vision
// makes it: once usable it sets the centroid weights' gain for the frames after.
struct MeasureGain {
  bool on = false;
  double given_e_per_dn = 0;  // --gain-e-per-dn or the camera file's; 0: none
  OnlineGain og;
  bool said_usable = false;
  void add(const Frame& f, const Measurement& m, VisionModel& model) {
    if (!on || !f.reason.empty()) return;
    const OnlineGainResult& r = og.update(f.image, m, model.config.detector.sensor_bits);
    if (!r.usable()) return;
    model.config.detector.gain_e_per_dn = r.gain_e_per_dn;
    if (said_usable) return;
    said_usable = true;
    std::cerr << "measure: gain estimate usable after " << r.frames << " still frames (" << f.name << "): "
              << fmt(r.gain_e_per_dn, "%.4f") << " e-/DN +- " << fmt(100 * r.gain_rel_sigma, "%.2f")
              << " %, used from the next frame on\n";
  }
  void report() const {
    if (!on) return;
    const OnlineGainResult& r = og.result();
    std::cerr << "measure: gain estimate " << (r.gain_e_per_dn > 0 ? fmt(r.gain_e_per_dn, "%.4f") : std::string("none"))
              << " e-/DN +- " << fmt(100 * r.gain_rel_sigma, "%.2f") << " % from " << r.frames << " still frames in "
              << r.segments << " segment(s): " << (r.usable() ? "usable" : "not usable (too few still frames)") << "\n";
    if (gain_disagrees(r, given_e_per_dn))
      std::cerr << "measure: the gain estimate disagrees with the given " << fmt(given_e_per_dn, "%.4f")
                << " e-/DN (beyond 3 combined sigmas)\n";
  }
};

std::string row(const std::string& name, const Measurement& m) {
  std::ostringstream o;
  o << csv_field(name) << ",";
  if (m.status != MeasureStatus::no_pose)
    o << fmt(m.X_stage_platform.x_mm, "%.6f") << "," << fmt(m.X_stage_platform.y_mm, "%.6f") << ","
      << fmt(m.X_stage_platform.phi_rad, "%.9f");
  else
    o << ",,";
  o << "," << m.markers << "," << csv_field(m.status_text());
  for (size_t k = 0; k < 3; ++k) {
    if (k < m.marker.size() && m.marker[k].found)
      o << "," << fmt(m.marker[k].p_image_px.x(), "%.4f") << "," << fmt(m.marker[k].p_image_px.y(), "%.4f");
    else
      o << ",,";
  }
  return o.str();
}

void run_measure(const MeasureArgs& a) {
  VisionModel model;
  try {
    model.camera = load_camera_calibration(a.camera);
    model.stage = load_stage_calibration(a.stage);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  if (model.stage.marker_layout_mm.size() != 3)
    throw UsageError(a.stage + ": marker_layout must hold 3 markers for this command's CSV");
  model.config.detector.gain_e_per_dn = a.gain >= 0 ? a.gain : model.camera.gain_e_per_dn;
  model.config.detector.sensor_bits = model.camera.sensor_bits;
  MeasureGain gain;
  gain.given_e_per_dn = model.config.detector.gain_e_per_dn;
  gain.on = !a.no_estimate_gain && (a.estimate_gain || gain.given_e_per_dn <= 0);
  if (a.threshold >= 0) {
    model.config.detector.fixed_threshold = true;
    model.config.detector.threshold_dn = a.threshold;
  }
  const std::optional<std::string> camera_id = source_camera(a.source);
  if (int(!a.images.empty()) + int(!a.video.empty()) + int(camera_id.has_value()) != 1)
    throw UsageError("give one of IMAGES..., --video or --source aravis:ID");
  if (camera_id && a.frames < 1) throw UsageError("--source aravis:ID needs --frames N (a camera never ends)");
  if (!a.plot.empty() && (a.out.empty() || a.out == "-")) throw UsageError("--plot needs --out FILE.csv");
  std::ostringstream csv;
  csv << "image,x_mm,y_mm,phi_rad,markers,status,u1_px,v1_px,u2_px,v2_px,u3_px,v3_px\n";
  MeasureState state;
  std::unique_ptr<FrameSource> src;
  AravisSource* camera = nullptr;  // src, when it is a camera
  if (camera_id) {
    try {
      auto cam = camera_cli::open_camera(*camera_id, camera_cli::acquisition_settings(a.camera, a.camera_options),
                                         model.camera, std::cerr);
      model.config.detector.sensor_bits = camera_cli::detector_bits(model.camera, *cam);
      camera = cam.get();
      src = std::move(cam);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  } else if (!a.video.empty()) {
    auto v = std::make_unique<VideoSource>(a.video, model.camera.image_width, model.camera.image_height);
    if (!v->is_open()) throw UsageError("cannot open video " + a.video);
    src = std::move(v);
  } else {
    src = std::make_unique<ImageFileSource>(a.images, model.camera.image_width, model.camera.image_height);
  }
  Frame f;
  long n = 0, ok = 0;
  const long total = !a.images.empty() ? long(a.images.size()) : a.frames;
  while (a.frames < 0 || n < a.frames) {
    if (camera) {
      camera_cli::next_whole_frame(*camera, f, "frame " + std::to_string(n + 1) + " of " + std::to_string(a.frames));
    } else if (!src->next(f)) {
      break;
    }
    Measurement m;
    if (!f.reason.empty()) {
      m.marker.assign(3, MarkerMeasurement{});
      m.status = MeasureStatus::no_pose;
      m.reason = f.reason;
      state.reset_track();
    } else {
      m = measure_frame(f.image, model, state, a.track);
    }
    gain.add(f, m, model);
    if (m.status != MeasureStatus::no_pose) ++ok;
    csv << row(f.name, m) << "\n";
    ++n;
    if (total > 50 && n % 50 == 0) std::cerr << "measure: " << n << "/" << total << "\n";
  }
  if (a.out.empty() || a.out == "-")
    std::cout << csv.str();
  else
    write_file_atomic(a.out, csv.str());
  std::cerr << "measure: " << n << " frames, " << ok << " with a pose\n";
  gain.report();
  if (!a.plot.empty()) {
    std::vector<std::string> args = {"--csv", a.out, "--out", a.plot};
    if (!std::isnan(a.true_x_mm) && !std::isnan(a.true_y_mm)) {
      args.insert(args.end(), {"--true-x-mm", fmt(a.true_x_mm), "--true-y-mm", fmt(a.true_y_mm)});
    }
    run_plot_script("plot_vision_repeatability.py", args);
    std::cerr << "measure: wrote " << a.plot << "\n";
  }
}

// ---- calibrate ----

std::vector<cv::Mat> read_images(const std::vector<std::string>& paths, const char* what,
                                 std::vector<std::string>* unreadable = nullptr) {
  std::vector<cv::Mat> out;
  for (size_t i = 0; i < paths.size(); ++i) {
    if (paths.size() > 10) std::cerr << "reading " << what << " " << i + 1 << "/" << paths.size() << "\r";
    cv::Mat m;
    try {
      m = cv::imread(paths[i], cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      m.release();
    }
    if (m.empty()) {
      if (!unreadable) throw UsageError(std::string(what) + " " + paths[i] + ": not a readable image");
      unreadable->push_back(paths[i]);
    }
    out.push_back(m);
  }
  if (paths.size() > 10) std::cerr << "\n";
  return out;
}

struct CalCameraArgs {
  std::string board = "9x6", out, source;
  bool store = false;  // keep the file also in the state folder (site_cli.hpp)
  double square_mm = 25;
  bool circles = false;
  int views = 15;
  std::vector<std::string> images;
  camera_cli::CameraOptions camera_options;
};

// Board views from a camera: one frame per view, Enter between views from a terminal (to move
// the board), each written beside --out as a PNG so that the calibration can be redone.
std::vector<cv::Mat> board_views_from_camera(const CalCameraArgs& a, const std::string& id,
                                             std::vector<std::string>& names) {
  CameraCalibration any;
  any.image_width = 0;  // the camera's own size: there is no calibration yet
  std::unique_ptr<AravisSource> src;
  try {
    src = camera_cli::open_camera(id, camera_cli::acquisition_settings("", a.camera_options), any, std::cerr);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::vector<cv::Mat> views;
  for (int v = 1; v <= a.views; ++v) {
    if (isatty(STDIN_FILENO)) {
      std::cerr << "calibrate camera: put the board in view " << v << "/" << a.views << ", then press Enter"
                << std::flush;
      std::string line;
      std::getline(std::cin, line);
    }
    views.push_back(camera_cli::take_frames(*src, 1, "board view " + std::to_string(v), std::cerr).front());
    names.push_back(sibling(a.out, "-view" + std::to_string(v) + ".png"));
    write_image(names.back(), views.back());
  }
  return views;
}

void run_calibrate_camera(const CalCameraArgs& a) {
  const auto [cols, rows] = parse_grid(a.board, "--board");
  BoardSpec spec{a.circles ? BoardSpec::Kind::circles : BoardSpec::Kind::chessboard, cols, rows, a.square_mm};
  const std::optional<std::string> camera_id = source_camera(a.source);
  if (camera_id.has_value() == !a.images.empty()) throw UsageError("give IMAGES... or --source aravis:ID");
  if (a.views < 3) throw UsageError("--views must be at least 3");
  std::vector<std::string> unreadable, names = a.images;
  const auto imgs = camera_id ? board_views_from_camera(a, *camera_id, names) : read_images(a.images, "image", &unreadable);
  CameraCalibrationResult r;
  try {
    r = calibrate_camera(
        imgs, spec,
        [](int done, int total) {
          std::cerr << "calibrate camera: finding the board " << done << "/" << total << (done == total ? "\n" : "\r");
        },
        names);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  save_camera_calibration(r.camera, a.out);
  std::cout << "rms_reprojection_error_px," << fmt(r.rms_px, "%.4f") << "\n";
  std::cout << "views_used," << r.used.size() << "\n";
  std::cout << "fx_px," << fmt(r.camera.fx_px, "%.3f") << "\nfy_px," << fmt(r.camera.fy_px, "%.3f") << "\ncx_px,"
            << fmt(r.camera.cx_px, "%.3f") << "\ncy_px," << fmt(r.camera.cy_px, "%.3f") << "\n";
  std::cout << "distortion," << fmt(r.camera.dist[0], "%.6f") << " " << fmt(r.camera.dist[1], "%.6f") << " "
            << fmt(r.camera.dist[2], "%.6f") << " " << fmt(r.camera.dist[3], "%.6f") << " "
            << fmt(r.camera.dist[4], "%.6f") << "\n";
  for (size_t i = 0; i < r.used.size() && i < r.per_view_rms_px.size(); ++i)
    std::cout << "view," << csv_field(names[size_t(r.used[i])]) << "," << fmt(r.per_view_rms_px[i], "%.4f") << "\n";
  // OpenCV's own log is off: a file it could not read is named here instead.
  for (int k : r.not_found) {
    const std::string& name = names[size_t(k)];
    const bool unread = std::find(unreadable.begin(), unreadable.end(), name) != unreadable.end();
    std::cout << (unread ? "unreadable," : "board_not_found,") << csv_field(name) << "\n";
  }
  std::cout << "written," << csv_field(a.out) << "\n";
  if (a.store) store_in_state(a.out, site::stored_camera_file_path(loaded_site()));
}

struct CalStageArgs {
  std::string camera, out, out_camera, grid = "19x19", phi_range_deg = "-10,10";
  bool store = false;  // keep the files also in the state folder (site_cli.hpp)
  double pitch_mm = 10, gain = -1;
  bool no_refine = false;
  std::vector<std::string> plate, home, check;
  int frames = 12;  // taken from a camera for each of --plate, --home, --check given as aravis:ID
  camera_cli::CameraOptions camera_options;
};

// The frames of one of calibrate stage's sets: image files, or `frames` taken from a camera
// (aravis:ID, opened once for every set that names it). From a terminal it waits for Enter
// first, so that the plate or the platform can be put in place.
class StageFrames {
 public:
  StageFrames(const CalStageArgs& a, const CameraCalibration& cam) : a_(a), cam_(cam) {}
  std::vector<cv::Mat> get(const std::vector<std::string>& list, const char* what, const char* put) {
    std::optional<std::string> id;
    try {
      for (const auto& e : list)
        if (camera_cli::aravis_id(e) && list.size() != 1)
          throw std::invalid_argument("aravis:ID must be the only entry of its set");
      if (list.size() == 1) id = camera_cli::aravis_id(list[0]);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string(what) + ": " + e.what());
    }
    if (!id) return read_images(list, what);
    if (!src_ || src_->id() != *id) {
      try {
        src_ = camera_cli::open_camera(*id, camera_cli::acquisition_settings(a_.camera, a_.camera_options), cam_,
                                       std::cerr);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    if (isatty(STDIN_FILENO)) {
      std::cerr << "calibrate stage: " << put << ", then press Enter" << std::flush;
      std::string line;
      std::getline(std::cin, line);
    }
    return camera_cli::take_frames(*src_, a_.frames, what, std::cerr);
  }
  // The camera's bit depth if frames came from one, else 0.
  int camera_bits() const { return src_ ? camera_cli::detector_bits(cam_, *src_) : 0; }

 private:
  const CalStageArgs& a_;
  const CameraCalibration& cam_;
  std::unique_ptr<AravisSource> src_;
};

void run_calibrate_stage(const CalStageArgs& a) {
  CameraCalibration cam;
  try {
    cam = load_camera_calibration(a.camera);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  if (!a.no_refine && a.out_camera.empty())
    throw UsageError("--out-camera is needed: the stage calibration refines the lens distortion on the plate "
                     "(or pass --no-refine-distortion)");
  const auto [cols, rows] = parse_grid(a.grid, "--plate-grid");
  PlateSpec plate{cols, rows, a.pitch_mm};
  DetectorConfig det;
  det.gain_e_per_dn = a.gain >= 0 ? a.gain : cam.gain_e_per_dn;
  const auto range = split_csv(a.phi_range_deg);
  double phi_min_deg = 0, phi_max_deg = 0;
  if (range.size() != 2 || !parse_double(range[0], phi_min_deg) || !parse_double(range[1], phi_max_deg))
    throw UsageError("--phi-range-deg must be two numbers 'min,max', got '" + a.phi_range_deg + "'");
  std::string why;
  if (phi_range_fault(phi_min_deg, phi_max_deg, why) >= 0) throw UsageError("--phi-range-deg: " + why);
  if (a.frames < 1) throw UsageError("--frames must be at least 1");
  StageFrames sets(a, cam);
  const auto plate_frames = sets.get(a.plate, "plate image", "put the reference dot plate in the marker plane");
  const auto home_frames = sets.get(a.home, "home frame", "put the platform at home");
  const auto check_frames = sets.get(a.check, "check frame", "move the platform to the check pose");
  std::cerr << "calibrate stage: " << plate_frames.size() << " plate, " << home_frames.size() << " home, "
            << check_frames.size() << " check frames\n";
  // Mono12 from a camera whose file says no depth: the frames say it, and the camera file
  // written records it.
  if (cam.sensor_bits == 0 && sets.camera_bits() != 8) cam.sensor_bits = sets.camera_bits();
  StageCalibrationResult r;
  try {
    r = calibrate_stage(cam, plate, plate_frames, home_frames, check_frames, det, !a.no_refine, phi_min_deg,
                        phi_max_deg);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  save_stage_calibration(r.stage, a.out);
  // The camera file also carries the gain the home frames measured, if it had none.
  if (!a.out_camera.empty()) save_camera_calibration(r.camera, a.out_camera);
  const auto& M = r.stage.pixel_to_stage;
  std::cout << "plate_dots," << r.stage.plate_dots << "\n";
  if (r.gain.ok)
    std::cout << "sensor_gain_e_per_dn_measured," << fmt(r.gain.gain_e_per_dn, "%.4f") << " +- "
              << fmt(r.gain.gain_rel_sigma * 100, "%.1f") << " %\n";
  else if (!r.gain.reason.empty())
    std::cerr << "calibrate stage: gain not measured: " << r.gain.reason << "\n";
  std::cout << "plate_residual_rms_um_before_refinement," << fmt(r.plate_residual_rms_before_mm * 1e3, "%.3f") << "\n";
  std::cout << "plate_residual_rms_um," << fmt(r.stage.plate_residual_rms_mm * 1e3, "%.3f") << "\n";
  std::cout << "plate_residual_max_um," << fmt(r.plate_residual_max_mm * 1e3, "%.3f") << "\n";
  std::cout << "mm_per_px," << fmt(mm_per_px(r.stage), "%.8f") << "\n";
  std::cout << "rotation_rad," << fmt(std::atan2(M(1, 0), M(0, 0)), "%.8f") << "\n";
  std::cout << "home_x_mm," << fmt(r.home_mm.x(), "%.6f") << "\nhome_y_mm," << fmt(r.home_mm.y(), "%.6f") << "\n";
  for (size_t k = 0; k < r.stage.marker_layout_mm.size(); ++k)
    std::cout << "marker_" << k + 1 << "_mm," << fmt(r.stage.marker_layout_mm[k].x(), "%.6f") << " "
              << fmt(r.stage.marker_layout_mm[k].y(), "%.6f") << "\n";
  for (size_t k = 0; k < r.check_residual_rms_mm.size(); ++k)
    std::cout << "check," << csv_field(a.check[k]) << "," << fmt(r.check_residual_rms_mm[k] * 1e3, "%.3f") << "\n";
  std::cout << "layout_residual_rms_um," << fmt(r.stage.layout_residual_rms_mm * 1e3, "%.3f") << "\n";
  std::cout << "phi_range_deg," << fmt(r.stage.phi_min_deg) << " " << fmt(r.stage.phi_max_deg) << "\n";
  std::cout << "written," << csv_field(a.out) << "\n";
  if (!a.out_camera.empty()) std::cout << "written," << csv_field(a.out_camera) << "\n";
  if (a.store) {
    store_in_state(a.out, site::stored_stage_file_path(loaded_site()));
    if (!a.out_camera.empty()) store_in_state(a.out_camera, site::stored_camera_file_path(loaded_site()));
  }
}

}  // namespace

void register_vision_commands(CLI::App& app) {
  // OpenCV's log lines ("[ WARN:0@0.1] global loadsave.cpp ...") would interleave with rrr's own
  // one-line errors; every failure they report is reported by rrr itself, naming the file.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  auto ra = std::make_shared<RenderArgs>();
  auto* c_r = app.add_subcommand("render",
                                 "Render a synthetic camera frame (LEDs at a pose, the dot plate, or board views) "
                                 "and write the camera and stage files that describe it");
  c_r->add_option("--pose", ra->pose, "Platform pose x_mm,y_mm,phi_rad")->capture_default_str();
  c_r->add_option("--seed", ra->seed, "Noise seed (frame k of --count uses seed + k)")->capture_default_str();
  c_r->add_option("--count", ra->count, "Frames to write (FILE-0000.png ...)")->capture_default_str();
  c_r->add_option("--bits", ra->bits, "Output depth, 8, 12 (right-aligned in 16-bit images) or 16")->capture_default_str();
  c_r->add_option("--target", ra->target, "leds, plate (reference dot plate) or board (chessboard views)")
      ->capture_default_str();
  c_r->add_option("--hide", ra->hide, "Markers (1..3) not drawn");
  c_r->add_option("--stray", ra->strays, "Stray reflection u_px,v_px,flux_e (repeatable)");
  c_r->add_option("--vignetting", ra->vignetting, "0 off, 1 natural cos^4")->capture_default_str();
  c_r->add_option("--blur-px", ra->blur_px, "Gaussian blur sigma, px (default 1)");
  c_r->add_option("--flux-e", ra->flux_e, "Electrons per LED per exposure (default 3.2e5)");
  c_r->add_option("--background-e", ra->background_e, "Background electrons per pixel (default 100)");
  c_r->add_option("--views", ra->views, "Board views for --target board")->capture_default_str();
  c_r->add_option("--board", ra->board, "Board inner corners COLSxROWS")->capture_default_str();
  c_r->add_option("--square-mm", ra->square_mm, "Board square side, mm")->capture_default_str();
  c_r->add_option("--out", ra->out, "Image to write (.png, .tif, .bmp)")->required();
  c_r->add_option("--camera-out", ra->camera_out, "Camera file (default: OUT stem + -camera.yaml)");
  c_r->add_option("--stage-out", ra->stage_out, "Stage file (default: OUT stem + -stage.yaml)");
  c_r->callback([ra] { run_render(*ra); });

  auto ma = std::make_shared<MeasureArgs>();
  auto* c_m = app.add_subcommand("measure", "Measure the platform pose in frames (CSV on stdout)");
  c_m->add_option("--camera", ma->camera, "Camera calibration (OpenCV YAML)")->required();
  c_m->add_option("--stage", ma->stage, "Stage calibration (OpenCV YAML)")->required();
  c_m->add_flag("--track", ma->track, "Tracking mode: search windows around the last positions");
  c_m->add_option("--gain-e-per-dn", ma->gain, "Sensor gain for the centroid weights (default: camera file)");
  auto* est = c_m->add_flag("--estimate-gain", ma->estimate_gain,
                            "The sensor's gain estimated from still frames (photon transfer) and used once usable "
                            "(default: when neither --gain-e-per-dn nor the camera file gives one)");
  c_m->add_flag("--no-estimate-gain", ma->no_estimate_gain, "No gain estimate, whatever the camera file says")
      ->excludes(est);
  c_m->add_option("--threshold", ma->threshold, "Fixed threshold, counts (default: automatic)");
  c_m->add_option("--video", ma->video, "Video file or V4L2 device (/dev/videoN) instead of IMAGES");
  c_m->add_option("--source", ma->source, "aravis:ID: an industrial camera instead of IMAGES (needs --frames)");
  camera_cli::add_camera_options(*c_m, ma->camera_options);
  c_m->add_option("--frames", ma->frames, "Stop after this many frames");
  c_m->add_option("--out", ma->out, "CSV file to write (default: stdout)");
  c_m->add_option("--plot", ma->plot, "Repeatability figure (PNG) of the frames, needs --out");
  c_m->add_option("--true-x-mm", ma->true_x_mm, "True x for the figure (default: the mean)");
  c_m->add_option("--true-y-mm", ma->true_y_mm, "True y for the figure (default: the mean)");
  c_m->add_option("IMAGES", ma->images, "Image files (PNG, TIFF, BMP; 8- or 16-bit mono)");
  c_m->callback([ma] { run_measure(*ma); });

  auto* c_cal = app.add_subcommand("calibrate", "Camera and stage calibration");
  c_cal->require_subcommand(1);
  register_calibrate_kinematics(*c_cal);
  auto ca = std::make_shared<CalCameraArgs>();
  auto* c_cc = c_cal->add_subcommand("camera", "Camera intrinsics by Zhang's method from board images");
  c_cc->add_option("--board", ca->board, "Inner corners (or circles) COLSxROWS")->capture_default_str();
  c_cc->add_option("--square-mm", ca->square_mm, "Square side (or circle pitch), mm")->capture_default_str();
  c_cc->add_flag("--circles", ca->circles, "Symmetric circle grid instead of a chessboard");
  c_cc->add_option("--out", ca->out, "Camera file to write (OpenCV YAML)")->required();
  c_cc->add_flag("--store", ca->store,
                 "Keep the file written also in the site's state folder as calibration/camera.yaml (docs/site.md)");
  c_cc->add_option("IMAGES", ca->images, "Board images");
  c_cc->add_option("--source", ca->source, "aravis:ID: take the board views from a camera instead of IMAGES");
  c_cc->add_option("--views", ca->views, "Board views taken with --source (Enter between them)")->capture_default_str();
  camera_cli::add_camera_options(*c_cc, ca->camera_options);
  c_cc->callback([ca] { run_calibrate_camera(*ca); });

  auto sa = std::make_shared<CalStageArgs>();
  auto* c_cs = c_cal->add_subcommand(
      "stage", "Stage calibration: pixel_to_stage from the reference dot plate, marker layout from home frames");
  c_cs->add_option("--camera", sa->camera, "Camera calibration (OpenCV YAML)")->required();
  c_cs->add_option("--plate", sa->plate, "Frames of the reference dot plate in the marker plane (or aravis:ID)")->required();
  c_cs->add_option("--plate-grid", sa->grid, "Plate dots COLSxROWS")->capture_default_str();
  c_cs->add_option("--pitch-mm", sa->pitch_mm, "Plate pitch, mm")->capture_default_str();
  c_cs->add_option("--home", sa->home, "Frames of the platform at its home position (or aravis:ID)")->required();
  c_cs->add_option("--check", sa->check, "Frames at other poses (rigid-fit residual check; or aravis:ID)");
  c_cs->add_option("--gain-e-per-dn", sa->gain,
                   "Sensor gain for the centroid weights (default: camera file; neither: measured from the home "
                   "frames by photon transfer)");
  c_cs->add_flag("--no-refine-distortion", sa->no_refine, "Keep the camera's distortion as it is");
  c_cs->add_option("--phi-range-deg", sa->phi_range_deg,
                   "The stage's rotation range about home, deg, 'min,max' (written to the stage file; it tells "
                   "the LEDs of a symmetric plate apart). Default: what the shipped geometry reaches over the "
                   "test square")
      ->capture_default_str();
  c_cs->add_option("--frames", sa->frames, "Frames taken for each set given as aravis:ID")->capture_default_str();
  camera_cli::add_camera_options(*c_cs, sa->camera_options);
  c_cs->add_option("--out", sa->out, "Stage file to write (OpenCV YAML)")->required();
  c_cs->add_flag("--store", sa->store,
                 "Keep the files written also in the site's state folder as calibration/stage.yaml (and "
                 "--out-camera's as calibration/camera.yaml; docs/site.md)");
  c_cs->add_option("--out-camera", sa->out_camera,
                   "Camera file with the distortion refined on the plate and, if none was given, the gain the "
                   "home frames measured");
  c_cs->callback([sa] { run_calibrate_stage(*sa); });
}

}  // namespace rrr::cli
