// The geometry of a 3-RRR stage: three chains, each a base joint A_i, a drive link a_i, a
// follower link b_i and a platform joint C_i. Loaded from YAML and validated at load, so that
// every later computation may assume finite, positive lengths and a stage that assembles.
// Never silently fills a missing field with a default.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace rrr {

// One kinematic chain (paper Fig. 2). Frames: the base joint sits at
// d_mm * (cos alpha_rad, sin alpha_rad) in the stage frame; the platform joint at
// h_mm * (cos beta_rad, sin beta_rad) in the platform frame.
struct Chain {
  double a_mm = 0;             // drive rod A_i B_i
  double b_mm = 0;             // follower rod B_i C_i
  double h_mm = 0;             // platform centroid O' to platform joint C_i
  double d_mm = 0;             // base centroid O to base joint A_i
  double alpha_rad = 0;        // direction of A_i seen from O, stage frame
  double beta_rad = 0;         // direction of C_i seen from O', platform frame
  double zero_offset_rad = 0;  // theta_stage = theta_joint + zero_offset (encoder zero)
  int elbow = +1;              // working mode: +1 or -1, the sign of eq. (6) (see kinematics.hpp)
  // Total play between the drive's motor (encoder) and its drive rod, rad, >= 0. A rod dragged
  // in the + direction lags the motor by half of it: theta_rod = theta_motor - backlash / 2 after
  // a + approach, + backlash / 2 after a - one. Not geometry: the kinematics above use the rod
  // angle; the controller adds the half play on the side it approaches from. Optional in a model
  // file (`backlash_deg`): absent means none known, and none is compensated.
  double backlash_rad = 0;
};

struct StageModel {
  std::string name;              // e.g. "theoretical", "modified-1"
  std::string description;       // free text, where the numbers come from
  std::array<Chain, 3> chains{};
  // Characteristic length that makes the Jacobian dimensionally homogeneous (rotation of the
  // platform times this length is a displacement). The mean of h_i.
  double characteristic_length_mm() const;
};

// A model file or name that cannot be used. what() names the source and the field.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The five control models of the paper, shipped as data files: "theoretical" (Table 4) and
// "modified-1" ... "modified-4" (Table 5, as printed: models 2 and 3 are identical).
const std::vector<std::string>& builtin_model_names();

// Directory holding the shipped model files (compiled in; RRR_MODELS_DIR overrides it).
std::string models_dir();

// NAME is one of builtin_model_names(); anything else is read as a file path.
StageModel load_model(const std::string& name_or_path);
StageModel load_model_file(const std::string& path);
// Parses YAML text; `source` is what error messages call it (a file name).
StageModel parse_model_yaml(const std::string& yaml_text, const std::string& source);
// The same checks load_model applies, for a model built in code (a simulator's perturbed
// geometry, a calibration result). Throws ModelError naming `source` and the field.
void validate_model(const StageModel& model, const std::string& source);
std::string to_yaml(const StageModel& model);

}  // namespace rrr
