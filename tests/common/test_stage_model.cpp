// Model files: the shipped ones load with the paper's numbers; bad ones are refused at load with
// an error naming the file and the field.
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const char* kGood = R"(name: t
chains:
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 210.0, beta_deg: 210.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 330.0, beta_deg: 330.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 90.0, beta_deg: 90.0, zero_offset_deg: 0.0, elbow: 1}
)";

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p == std::string::npos) ADD_FAILURE() << "pattern not found: " << from;
  else s.replace(p, from.size(), to);
  return s;
}

// Expects parse to throw ModelError whose message holds every needle.
void expect_refused(const std::string& yaml, std::initializer_list<const char*> needles) {
  try {
    parse_model_yaml(yaml, "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << yaml;
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    for (const char* n : needles) EXPECT_NE(msg.find(n), std::string::npos) << msg << " lacks " << n;
  }
}

TEST(StageModel, ShippedModelsHoldThePapersTables) {
  const StageModel t = load_model("theoretical");
  for (const Chain& c : t.chains) {
    EXPECT_EQ(c.a_mm, 245.0);
    EXPECT_EQ(c.b_mm, 242.0);
    EXPECT_EQ(c.h_mm, 112.0);
    EXPECT_EQ(c.d_mm, 400.0);
    EXPECT_EQ(c.elbow, 1);
  }
  EXPECT_NEAR(t.chains[0].alpha_rad, 7 * 3.14159265358979323846 / 6, 1e-15);
  EXPECT_NEAR(t.chains[1].beta_rad, 11 * 3.14159265358979323846 / 6, 1e-15);
  const StageModel m1 = load_model("modified-1");
  EXPECT_EQ(m1.chains[0].a_mm, 243.0);
  EXPECT_EQ(m1.chains[1].b_mm, 241.0);
  const StageModel m4 = load_model("modified-4");
  EXPECT_EQ(m4.chains[0].d_mm, 399.0);
  EXPECT_EQ(m4.chains[2].b_mm, 240.0);
  // Table 5 prints control models 2 and 3 identically; they ship as printed.
  const StageModel m2 = load_model("modified-2"), m3 = load_model("modified-3");
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m2.chains[i].a_mm, m3.chains[i].a_mm);
    EXPECT_EQ(m2.chains[i].b_mm, m3.chains[i].b_mm);
  }
}

TEST(StageModel, YamlRoundTrip) {
  const StageModel a = load_model("modified-4");
  const StageModel b = parse_model_yaml(to_yaml(a), "roundtrip");
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.chains[i].a_mm, b.chains[i].a_mm);
    EXPECT_EQ(a.chains[i].d_mm, b.chains[i].d_mm);
    EXPECT_NEAR(a.chains[i].alpha_rad, b.chains[i].alpha_rad, 1e-15);
  }
  EXPECT_EQ(a.name, b.name);
}

TEST(StageModel, MissingFieldIsNamed) {
  expect_refused(replace_once(kGood, "b_mm: 242.0, ", ""), {"chains[1].b_mm", "missing"});
  expect_refused(replace_once(kGood, ", elbow: 1}\n  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 330.0",
                              "}\n  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 330.0"),
                 {"chains[1].elbow", "missing"});
  expect_refused(replace_once(kGood, "name: t\n", ""), {"name", "missing"});
}

TEST(StageModel, NegativeZeroNanInfiniteAreNamed) {
  expect_refused(replace_once(kGood, "h_mm: 112.0", "h_mm: -112.0"), {"chains[1].h_mm", "negative"});
  expect_refused(replace_once(kGood, "d_mm: 400.0", "d_mm: 0"), {"chains[1].d_mm", "zero"});
  expect_refused(replace_once(kGood, "a_mm: 245.0", "a_mm: .nan"), {"chains[1].a_mm", "NaN"});
  expect_refused(replace_once(kGood, "a_mm: 245.0", "a_mm: nan"), {"chains[1].a_mm"});
  expect_refused(replace_once(kGood, "b_mm: 242.0", "b_mm: .inf"), {"chains[1].b_mm", "infinite"});
  expect_refused(replace_once(kGood, "alpha_deg: 90.0", "alpha_deg: -.inf"), {"chains[3].alpha_deg", "infinite"});
  expect_refused(replace_once(kGood, "a_mm: 245.0", "a_mm: long"), {"chains[1].a_mm", "not a number"});
  expect_refused(replace_once(kGood, "elbow: 1}", "elbow: 0}"), {"chains[1].elbow", "+1 or -1"});
}

TEST(StageModel, WrongShapeIsRefused) {
  expect_refused("name: t\nchains: []\n", {"chains", "exactly 3"});
  expect_refused("just text", {"mapping"});
  expect_refused("name: t\nchains: [1, 2, 3]\n", {"chains[1]", "not a mapping"});
  expect_refused("{unclosed: [", {"YAML"});
}

TEST(StageModel, ChainsThatCannotAssembleAreRefused) {
  // |C_3 - A_3| = d - h = 288 mm at home; links of 100 + 100 mm cannot span it.
  std::string y = replace_once(kGood, "a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 90.0",
                               "a_mm: 100.0, b_mm: 100.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 90.0");
  expect_refused(y, {"chains[3]", "cannot assemble", "288"});
}

TEST(StageModel, ValidateCatchesModelsBuiltInCode) {
  StageModel m = load_model("theoretical");
  m.chains[1].b_mm = std::nan("");
  EXPECT_THROW(validate_model(m, "sim"), ModelError);
  m = load_model("theoretical");
  m.chains[2].elbow = 3;
  EXPECT_THROW(validate_model(m, "sim"), ModelError);
}

TEST(StageModel, UnknownNameOrMissingFileIsNamed) {
  try {
    load_model("/nonexistent/model.yaml");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.yaml"), std::string::npos);
  }
}

TEST(StageModel, CharacteristicLengthIsMeanPlatformRadius) {
  EXPECT_DOUBLE_EQ(load_model("theoretical").characteristic_length_mm(), 112.0);
  EXPECT_DOUBLE_EQ(load_model("modified-1").characteristic_length_mm(), 110.0);
  (void)kDeg;
}

}  // namespace
}  // namespace rrr
