#include "rrr/sim/truth_options.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include <CLI/CLI.hpp>

namespace rrr::sim {
namespace {

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// The one rule for a flaw size (and the scale): finite and not negative. "" when it holds.
std::string flaw_size_error(double v) {
  if (!std::isfinite(v)) return "must be a finite number >= 0 (got " + shortest(v) + ")";
  if (v < 0) return "must be >= 0 (got " + shortest(v) + ")";
  return "";
}

void check_flaw_size(double v, const char* option) {
  const std::string why = flaw_size_error(v);
  if (!why.empty()) throw std::invalid_argument(std::string(option) + ": " + why);
}

// CLI11 parses the text after the validator: check the text as the number it will become.
CLI::Validator flaw_size() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return "not a number: '" + text + "'";
        return flaw_size_error(v);
      },
      "SIZE>=0");
}

// strtoull would take "-1" as 2^64 - 1.
CLI::Validator seed_digits() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
          return "must be a whole number >= 0 (got '" + text + "')";
        }
        return "";
      },
      "UINT64");
}

CLI::Validator loadable_model() {
  return CLI::Validator(
      [](std::string& name) -> std::string {
        try {
          load_model(name);
        } catch (const ModelError& e) {
          return e.what();
        }
        return "";
      },
      "NAME|FILE");
}

}  // namespace

void add_stage_truth_options(CLI::App& app, StageTruthOptions& o) {
  const std::string group = "Simulated stage truth";
  auto size = [&](const char* name, double& v, const std::string& help) {
    app.add_option(name, v, help)->check(flaw_size())->capture_default_str()->group(group);
  };
  app.add_option("--truth-model", o.truth_model,
                 "The true geometry before flaws: a model name or a StageModel YAML file (the file is "
                 "the truth exactly with --flaw-scale 0, or with the three geometric sigmas 0)")
      ->check(loadable_model())
      ->capture_default_str()
      ->group(group);
  app.add_option("--flaw-seed", o.flaw_seed, "Seed of every random flaw and of the camera's noise")
      ->check(seed_digits())
      ->capture_default_str()
      ->group(group);
  size("--link-sigma-mm", o.link_sigma_mm, "1 sigma of each link length a, b, h, d (machining: 0.01-0.05 mm)");
  size("--joint-sigma-rad", o.joint_sigma_rad, "1 sigma of each joint position angle alpha, beta");
  size("--zero-offset-sigma-rad", o.zero_offset_sigma_rad, "1 sigma of each encoder zero offset (homing)");
  size("--backlash-rad", o.backlash_rad,
       "Total play between motor and drive rod (precision gear heads 1-3 arcmin = 0.3-0.9 mrad, "
       "harmonic drives < 0.3 mrad)");
  size("--drift-ppm-per-hour", o.drift_ppm_per_hour, "Thermal growth of every length with time");
  size("--joint-clearance-mm", o.joint_clearance_mm,
       "Play of each follower rod's length, +- (passive joints on precision bearings: 0.001-0.005 mm)");
  size("--dead-band-rad", o.dead_band_rad,
       "Stiction: a drive at rest starts only beyond this error, and stops this much short of its setpoint");
  size("--compliance-s2", o.compliance_s2,
       "Drive rod wind-up per motor acceleration, 1/(2 pi f)^2 for a drive train resonating at f "
       "(200 Hz: 6.3e-7)");
  size("--rehome-shift-rad", o.rehome_shift_rad,
       "Every encoder zero moved by this since the stage was identified, + on chains 1 and 3, - on 2 "
       "(homed again)");
  size("--growth-ppm", o.growth_ppm, "Every length grown by this since the stage was identified (thermal)");
  size("--flaw-scale", o.flaw_scale, "Multiplies every flaw size (0: the truth model, rigid and ideal)");
}

PlantParams plant_params(const StageTruthOptions& o) {
  const double k = o.flaw_scale;
  check_flaw_size(k, "--flaw-scale");
  struct Size {
    double value;
    const char* option;
    double* into;
  };
  PlantParams p;
  p.nominal_model = o.truth_model;
  p.flaws.seed = o.flaw_seed;
  const Size sizes[] = {
      {o.link_sigma_mm, "--link-sigma-mm", &p.flaws.length_sigma_mm},
      {o.joint_sigma_rad, "--joint-sigma-rad", &p.flaws.angle_sigma_rad},
      {o.zero_offset_sigma_rad, "--zero-offset-sigma-rad", &p.flaws.zero_offset_sigma_rad},
      {o.backlash_rad, "--backlash-rad", &p.drive.backlash_rad},
      {o.drift_ppm_per_hour, "--drift-ppm-per-hour", &p.flaws.drift_ppm_per_hour},
      {o.joint_clearance_mm, "--joint-clearance-mm", &p.flaws.joint_clearance_mm},
      {o.dead_band_rad, "--dead-band-rad", &p.drive.dead_band_rad},
      {o.compliance_s2, "--compliance-s2", &p.drive.compliance_s2},
      {o.rehome_shift_rad, "--rehome-shift-rad", &p.flaws.rehome_shift_rad},
      {o.growth_ppm, "--growth-ppm", &p.flaws.growth_ppm},
  };
  for (const Size& s : sizes) {
    check_flaw_size(s.value, s.option);
    // A finite size times a finite scale can still overflow.
    if (!std::isfinite(k * s.value)) {
      throw std::invalid_argument(std::string(s.option) + ": times --flaw-scale is not finite");
    }
    *s.into = k * s.value;
  }
  StageModel truth;
  try {
    truth = load_model(o.truth_model);
  } catch (const ModelError& e) {
    throw std::invalid_argument(std::string("--truth-model: ") + e.what());
  }
  try {
    true_geometry(truth, p.flaws);
  } catch (const ModelError& e) {
    throw std::invalid_argument("--link-sigma-mm, --joint-sigma-rad, --zero-offset-sigma-rad, --flaw-scale: "
                                "the flawed geometry is not a stage: " + std::string(e.what()));
  }
  return p;
}

std::string stage_truth_args(const StageTruthOptions& o) {
  const StageTruthOptions d;
  std::string a;
  if (o.truth_model != d.truth_model) a += " --truth-model " + o.truth_model;
  if (o.flaw_seed != d.flaw_seed) a += " --flaw-seed " + std::to_string(o.flaw_seed);
  auto num = [&](const char* name, double v, double def) {
    if (v != def) a += std::string(" ") + name + " " + shortest(v);
  };
  num("--link-sigma-mm", o.link_sigma_mm, d.link_sigma_mm);
  num("--joint-sigma-rad", o.joint_sigma_rad, d.joint_sigma_rad);
  num("--zero-offset-sigma-rad", o.zero_offset_sigma_rad, d.zero_offset_sigma_rad);
  num("--backlash-rad", o.backlash_rad, d.backlash_rad);
  num("--drift-ppm-per-hour", o.drift_ppm_per_hour, d.drift_ppm_per_hour);
  num("--joint-clearance-mm", o.joint_clearance_mm, d.joint_clearance_mm);
  num("--dead-band-rad", o.dead_band_rad, d.dead_band_rad);
  num("--compliance-s2", o.compliance_s2, d.compliance_s2);
  num("--rehome-shift-rad", o.rehome_shift_rad, d.rehome_shift_rad);
  num("--growth-ppm", o.growth_ppm, d.growth_ppm);
  num("--flaw-scale", o.flaw_scale, d.flaw_scale);
  return a;
}

}  // namespace rrr::sim
