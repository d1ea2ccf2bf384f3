// The files a site names, each read by the loader its process uses: what refuses them here
// refuses them there.
#include <exception>
#include <filesystem>

#include "probes.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/vision/aravis_source.hpp"
#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::doctor {

namespace {

template <class Load>
Check file_check(const std::string& name, const std::string& path, Load&& load, const std::string& todo) {
  try {
    return Check{Verdict::ok, name, load(), {}};
  } catch (const std::exception& e) {
    return Check{Verdict::fail, name, std::string(e.what()), todo + " (" + path + ")"};
  }
}

}  // namespace

Check check_camera_file(const std::string& path, bool aravis) {
  return file_check(
      "camera file", path,
      [&] {
        const vision::CameraCalibration cam = vision::load_camera_calibration(path);
        std::string figure = path + " parses (" + std::to_string(cam.image_width) + " x " +
                             std::to_string(cam.image_height) + " px)";
        if (aravis) {
          vision::load_acquisition_settings(path);
          figure += ", acquisition settings too";
        }
        return figure;
      },
      "recalibrate (rrr calibrate camera) or restore the file");
}

Check check_stage_file(const std::string& path) {
  return file_check(
      "stage file", path,
      [&] {
        const vision::StageCalibration st = vision::load_stage_calibration(path);
        return path + " parses (" + std::to_string(st.marker_layout_mm.size()) + " markers)";
      },
      "recalibrate (rrr calibrate stage) or restore the file");
}

Check check_control_model(const std::string& name_or_path) {
  return file_check(
      "control model", name_or_path,
      [&] {
        const StageModel m = load_model(name_or_path);
        return name_or_path + " loads (model " + m.name + ")";
      },
      "name a shipped model (theoretical, modified-1, ...) or a model file that loads");
}

Check check_identified_model(const std::string& path) {
  const std::string todo = "identify it: rrr calibrate kinematics --store (docs/site.md), or name another model";
  if (!std::filesystem::is_regular_file(path)) {
    return Check{Verdict::fail, "control model", "identified: no identified model at " + path, todo};
  }
  return file_check(
      "control model", path,
      [&] {
        const StageModel m = load_model(path);
        return "identified: " + path + " loads (model " + m.name + ")";
      },
      todo);
}

}  // namespace rrr::doctor
