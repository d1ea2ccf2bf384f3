#include "rrr/stage_model.hpp"

#include "rrr/install_paths.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "rrr/kinematics.hpp"


namespace rrr {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kMaxBacklashRad = kDegToRad;  // 1 degree

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& why) {
  throw ModelError("model '" + source + "': field " + field + ": " + why);
}

double read_number(const YAML::Node& parent, const std::string& key, const std::string& source,
                   const std::string& path) {
  const std::string field = path + key;
  const YAML::Node n = parent[key];
  if (!n) fail(source, field, "missing");
  if (!n.IsScalar()) fail(source, field, "not a number");
  double v = 0;
  const std::string& text = n.Scalar();
  // yaml-cpp reads ".nan"/".inf" as numbers; so do strtod's "nan"/"inf". Both are refused below.
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(source, field, "not a number: '" + text + "'");
  }
  if (std::isnan(v)) fail(source, field, "is NaN");
  if (std::isinf(v)) fail(source, field, "is infinite");
  return v;
}

double read_length(const YAML::Node& parent, const std::string& key, const std::string& source,
                   const std::string& path) {
  const double v = read_number(parent, key, source, path);
  if (v < 0) fail(source, path + key, "is negative (" + std::to_string(v) + ")");
  if (v == 0) fail(source, path + key, "is zero");
  return v;
}

// A misspelt key is refused, not ignored, and so is a key given twice (yaml-cpp keeps the first
// silently, so the file would not mean what one of its lines says).
void check_keys(const YAML::Node& map, std::initializer_list<const char*> known, const std::string& source,
                const std::string& path) {
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(source, path + "?", "a field name is not a plain name");
    const std::string& k = kv.first.Scalar();
    if (!seen.insert(k).second) fail(source, path + k, "given twice");
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    if (!ok) fail(source, path + k, "unknown field");
  }
}

}  // namespace

double StageModel::characteristic_length_mm() const {
  return (chains[0].h_mm + chains[1].h_mm + chains[2].h_mm) / 3.0;
}

const std::vector<std::string>& builtin_model_names() {
  static const std::vector<std::string> names = {"theoretical", "modified-1", "modified-2",
                                                 "modified-3", "modified-4"};
  return names;
}

std::string models_dir() {
  if (const char* env = std::getenv("RRR_MODELS_DIR"); env != nullptr && *env != '\0') return env;
  return data_dir() + "/models";
}

StageModel load_model(const std::string& name_or_path) {
  for (const auto& n : builtin_model_names()) {
    if (n != name_or_path) continue;
    const std::string path = models_dir() + "/" + n + ".yaml";
    if (!std::ifstream(path)) {
      throw ModelError("model '" + n + "': its shipped file " + path +
                       " cannot be opened (an incomplete installation? RRR_MODELS_DIR names another folder)");
    }
    return load_model_file(path);
  }
  return load_model_file(name_or_path);
}

StageModel load_model_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::string names;
    for (const auto& n : builtin_model_names()) names += (names.empty() ? "" : ", ") + n;
    throw ModelError("model '" + path + "': cannot open (not a file, and not one of: " + names + ")");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_model_yaml(ss.str(), path);
}

StageModel parse_model_yaml(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ModelError("model '" + source + "': not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw ModelError("model '" + source + "': not a YAML mapping");
  check_keys(root, {"name", "description", "chains"}, source, "");
  StageModel m;
  const YAML::Node name = root["name"];
  if (!name || !name.IsScalar() || name.Scalar().empty()) fail(source, "name", "missing");
  m.name = name.Scalar();
  if (const YAML::Node d = root["description"]; d) {
    if (!d.IsScalar()) fail(source, "description", "not a text");
    m.description = d.Scalar();
  }
  const YAML::Node chains = root["chains"];
  if (!chains) fail(source, "chains", "missing");
  if (!chains.IsSequence() || chains.size() != 3) {
    fail(source, "chains", "must be a list of exactly 3 chains");
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const YAML::Node c = chains[i];
    const std::string path = "chains[" + std::to_string(i + 1) + "].";
    if (!c.IsMap()) fail(source, "chains[" + std::to_string(i + 1) + "]", "not a mapping");
    check_keys(c, {"a_mm", "b_mm", "h_mm", "d_mm", "alpha_deg", "beta_deg", "zero_offset_deg", "elbow", "backlash_deg"},
               source, path);
    Chain& ch = m.chains[i];
    ch.a_mm = read_length(c, "a_mm", source, path);
    ch.b_mm = read_length(c, "b_mm", source, path);
    ch.h_mm = read_length(c, "h_mm", source, path);
    ch.d_mm = read_length(c, "d_mm", source, path);
    ch.alpha_rad = read_number(c, "alpha_deg", source, path) * kDegToRad;
    ch.beta_rad = read_number(c, "beta_deg", source, path) * kDegToRad;
    ch.zero_offset_rad = read_number(c, "zero_offset_deg", source, path) * kDegToRad;
    const double elbow = read_number(c, "elbow", source, path);
    if (elbow != 1.0 && elbow != -1.0) fail(source, path + "elbow", "must be +1 or -1");
    ch.elbow = static_cast<int>(elbow);
    // The one optional field: a model from before the play was identified has none.
    if (c["backlash_deg"]) ch.backlash_rad = read_number(c, "backlash_deg", source, path) * kDegToRad;
  }
  validate_model(m, source);
  return m;
}

void validate_model(const StageModel& m, const std::string& source) {
  for (int i = 0; i < 3; ++i) {
    const Chain& c = m.chains[i];
    const std::string path = "chains[" + std::to_string(i + 1) + "].";
    const std::pair<const char*, double> lengths[] = {
        {"a_mm", c.a_mm}, {"b_mm", c.b_mm}, {"h_mm", c.h_mm}, {"d_mm", c.d_mm}};
    for (const auto& [key, v] : lengths) {
      if (!std::isfinite(v)) fail(source, path + key, "is not finite");
      if (!(v > 0)) fail(source, path + key, "must be positive");
    }
    const std::pair<const char*, double> angles[] = {
        {"alpha_deg", c.alpha_rad}, {"beta_deg", c.beta_rad}, {"zero_offset_deg", c.zero_offset_rad}};
    for (const auto& [key, v] : angles) {
      if (!std::isfinite(v)) fail(source, path + key, "is not finite");
    }
    if (c.elbow != 1 && c.elbow != -1) fail(source, path + "elbow", "must be +1 or -1");
    if (!std::isfinite(c.backlash_rad)) fail(source, path + "backlash_deg", "is not finite");
    if (c.backlash_rad < 0) fail(source, path + "backlash_deg", "is negative");
    if (c.backlash_rad > kMaxBacklashRad) {
      fail(source, path + "backlash_deg", "exceeds 1 degree (a drive with that much play is not a precision drive)");
    }
    // A chain assembles at home when |C_i - A_i| lies within [|a - b|, a + b].
    double theta = 0;
    if (!chain_ik(c, Pose{}, theta)) {
      const double bx = c.h_mm * std::cos(c.beta_rad) - c.d_mm * std::cos(c.alpha_rad);
      const double by = c.h_mm * std::sin(c.beta_rad) - c.d_mm * std::sin(c.alpha_rad);
      std::ostringstream os;
      os << "chain " << (i + 1) << " cannot assemble at home (0, 0, 0): |C - A| = "
         << std::hypot(bx, by) << " mm is outside [|a - b|, a + b] = [" << std::abs(c.a_mm - c.b_mm)
         << ", " << (c.a_mm + c.b_mm) << "] mm";
      fail(source, "chains[" + std::to_string(i + 1) + "]", os.str());
    }
  }
}

std::string to_yaml(const StageModel& m) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << m.name;
  if (!m.description.empty()) out << YAML::Key << "description" << YAML::Value << m.description;
  out << YAML::Key << "chains" << YAML::Value << YAML::BeginSeq;
  for (const Chain& c : m.chains) {
    out << YAML::BeginMap << YAML::Key << "a_mm" << YAML::Value << c.a_mm << YAML::Key << "b_mm"
        << YAML::Value << c.b_mm << YAML::Key << "h_mm" << YAML::Value << c.h_mm << YAML::Key
        << "d_mm" << YAML::Value << c.d_mm << YAML::Key << "alpha_deg" << YAML::Value
        << c.alpha_rad / kDegToRad << YAML::Key << "beta_deg" << YAML::Value
        << c.beta_rad / kDegToRad << YAML::Key << "zero_offset_deg" << YAML::Value
        << c.zero_offset_rad / kDegToRad << YAML::Key << "elbow" << YAML::Value << c.elbow
        << YAML::Key << "backlash_deg" << YAML::Value << c.backlash_rad / kDegToRad << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace rrr
