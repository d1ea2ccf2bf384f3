// rrr-vision: the vision service. Frames from the synthetic camera (the simulator's scene
// channel), an industrial camera through Aravis (GigE Vision, USB3 Vision), image files, a video
// file or a V4L2 device; poses out on RRR_POSE, its health on RRR_VISION_STATUS, what the camera
// sees for a person on RRR_VISION_PREVIEW (--preview-hz).
#include <iostream>

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "camera_options.hpp"
#include "rrr/sim/scene_camera.hpp"
#include "rrr/vision/detector.hpp"
#include "rrr/vision_service/vision_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rrr-vision: LED marker measurement of the platform pose on LCM"};
  rrr::apps::CommonOptions common;
  rrr::apps::add_common_options(app, common, rrr::apps::kVisionRealtime);
  std::string camera_file, stage_file, source = "synthetic";
  std::vector<std::string> images;
  bool no_track = false;
  std::string scene_channel = rrr::channels::kSimScene, pose_channel = rrr::channels::kPose;
  app.add_option("--camera", camera_file, "Camera calibration (OpenCV YAML); default: the synthetic camera's");
  app.add_option("--stage", stage_file, "Stage calibration (OpenCV YAML); default: the synthetic scene's");
  app.add_option("--source", source, "synthetic | aravis:ID | video:PATH | device:/dev/videoN | files")
      ->capture_default_str();
  rrr::camera_cli::CameraOptions camera_options;
  rrr::camera_cli::add_camera_options(app, camera_options);
  app.add_option("--images", images, "Image files, with --source files");
  app.add_flag("--no-track", no_track, "Measure every frame over the whole frame");
  app.add_option("--scene-channel", scene_channel, "Channel of the synthetic camera's scenes")->capture_default_str();
  app.add_option("--pose-channel", pose_channel, "Channel the poses are published on")->capture_default_str();
  double preview_hz = 4;
  app.add_option("--preview-hz", preview_hz,
                 "Rate of the preview for the operator's view (reduced frame, marker crops) on " +
                     std::string(rrr::channels::kVisionPreview) + "; 0: none")
      ->check(CLI::Range(0.0, rrr::vision_service::kMaxPreviewHz))
      ->capture_default_str();
  rrr::apps::ReadyInfo ready;
  return rrr::apps::run_app(app, argc, argv, common, ready, [&](lcm::LCM& lcm) -> std::unique_ptr<rrr::runtime::Node> {
    auto p = rrr::vision_service::default_sim_params();
    if (!camera_file.empty()) {
      p.model.camera = rrr::vision::load_camera_calibration(camera_file);
      // The file's gain (given, or measured by `rrr calibrate stage` from its home frames) and
      // bit depth: the centroid's weights and the saturation checks need them.
      p.model.config.detector.gain_e_per_dn = p.model.camera.gain_e_per_dn;
      p.model.config.detector.sensor_bits = p.model.camera.sensor_bits;
    }
    if (!stage_file.empty()) p.model.stage = rrr::vision::load_stage_calibration(stage_file);
    p.track = !no_track;
    p.pose_channel = pose_channel;
    p.source_name = source;
    p.preview_hz = preview_hz;
    if (!common.lockstep) p.wall_clock_us = rrr::runtime::wall_clock_us;
    std::unique_ptr<rrr::vision::FrameSource> src;
    const int w = p.model.camera.image_width, h = p.model.camera.image_height;
    if (source == "synthetic") {
      rrr::sim::SceneCameraParams cam = p.camera;
      cam.scene_channel = scene_channel;
      src = std::make_unique<rrr::sim::SceneCamera>(lcm, cam);
      ready.in.push_back(scene_channel);
    } else if (const auto id = rrr::camera_cli::aravis_id(source)) {
      auto cam = rrr::camera_cli::open_camera(*id, rrr::camera_cli::acquisition_settings(camera_file, camera_options),
                                              p.model.camera, std::cerr);
      src = std::move(cam);
    } else if (source == "files") {
      src = std::make_unique<rrr::vision::ImageFileSource>(images, w, h);
    } else if (source.rfind("video:", 0) == 0 || source.rfind("device:", 0) == 0) {
      auto v = std::make_unique<rrr::vision::VideoSource>(source.substr(source.find(':') + 1), w, h);
      if (!v->is_open()) throw std::runtime_error("cannot open " + source);
      src = std::move(v);
    } else {
      throw std::runtime_error("unknown --source '" + source + "'");
    }
    ready.out = {p.pose_channel, p.status_channel};
    if (p.preview_hz > 0) ready.out.push_back(p.preview_channel);
    ready.what = "source " + source + (source == "files" ? " (" + std::to_string(images.size()) + " images)" : "") +
                 ", vector code " + rrr::vision::detector_vector_code();
    return std::make_unique<rrr::vision_service::VisionNode>(lcm, p, std::move(src));
  });
}
