// Model files with one fault each, written to disk and loaded by path as the processes do: every
// field of every chain missing, NaN, infinite, negative; wrong chain counts; unknown and repeated
// keys. Each is refused with a ModelError naming the file and the field.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "rrr/stage_model.hpp"

namespace rrr {
namespace {

const char* kFields[] = {"a_mm", "b_mm", "h_mm", "d_mm", "alpha_deg", "beta_deg", "zero_offset_deg", "elbow"};
const char* kLengths[] = {"a_mm", "b_mm", "h_mm", "d_mm"};

// The theoretical model, one field per line so that a fault can replace one line.
std::string good_model(int fault_chain = -1, const std::string& field = "", const std::string& value = "") {
  const double alpha[3] = {210, 330, 90};
  std::string y = "name: faulty\ndescription: one fault\nchains:\n";
  for (int i = 0; i < 3; ++i) {
    const std::pair<std::string, std::string> kv[] = {
        {"a_mm", "245.0"}, {"b_mm", "242.0"}, {"h_mm", "112.0"}, {"d_mm", "400.0"},
        {"alpha_deg", std::to_string(alpha[i])}, {"beta_deg", std::to_string(alpha[i])},
        {"zero_offset_deg", "0.0"}, {"elbow", "1"}};
    bool first = true;
    for (const auto& [k, v] : kv) {
      std::string line = k + ": " + (i == fault_chain && k == field ? value : v);
      if (i == fault_chain && k == field && value == "<missing>") continue;
      y += (first ? "  - " : "    ") + line + "\n";
      first = false;
    }
  }
  return y;
}

class StageModelFileFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("rrr_model_faults_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // Loads `text` from a file; expects a ModelError naming the file and holding every needle.
  void expect_refused(const std::string& text, std::initializer_list<std::string> needles) {
    const std::string p = write("bad.yaml", text);
    try {
      load_model(p);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ModelError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p), std::string::npos) << msg << " does not name " << p;
      for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << msg << " lacks '" << n << "'";
    }
  }

  std::filesystem::path dir_;
};

TEST_F(StageModelFileFaults, TheFaultFreeFileLoads) {
  const StageModel m = load_model(write("good.yaml", good_model()));
  EXPECT_EQ(m.chains[2].a_mm, 245.0);
  EXPECT_EQ(m.chains[1].elbow, 1);
}

TEST_F(StageModelFileFaults, EveryMissingFieldIsNamed) {
  for (int i = 0; i < 3; ++i)
    for (const char* f : kFields) {
      SCOPED_TRACE(f);
      expect_refused(good_model(i, f, "<missing>"), {"chains[" + std::to_string(i + 1) + "]." + f, "missing"});
    }
  expect_refused("description: x\nchains: []\n", {"name", "missing"});
  expect_refused("name: x\n", {"chains", "missing"});
}

TEST_F(StageModelFileFaults, EveryNanAndInfinityIsNamed) {
  for (int i = 0; i < 3; ++i)
    for (const char* f : kFields) {
      const std::string field = "chains[" + std::to_string(i + 1) + "]." + f;
      SCOPED_TRACE(field);
      expect_refused(good_model(i, f, ".nan"), {field, "NaN"});
      expect_refused(good_model(i, f, ".inf"), {field, "infinite"});
      expect_refused(good_model(i, f, "-.inf"), {field, "infinite"});
      expect_refused(good_model(i, f, "1e999"), {field});
      expect_refused(good_model(i, f, "twelve"), {field, "not a number"});
      expect_refused(good_model(i, f, "[1, 2]"), {field, "not a number"});
    }
}

TEST_F(StageModelFileFaults, NegativeAndZeroLengthsAreNamed) {
  for (int i = 0; i < 3; ++i)
    for (const char* f : kLengths) {
      const std::string field = "chains[" + std::to_string(i + 1) + "]." + f;
      SCOPED_TRACE(field);
      expect_refused(good_model(i, f, "-245.0"), {field, "negative"});
      expect_refused(good_model(i, f, "0"), {field, "zero"});
      expect_refused(good_model(i, f, "-0.0"), {field});
    }
}

TEST_F(StageModelFileFaults, WrongChainCountOrShapeIsNamed) {
  std::string two = good_model();
  two = two.substr(0, two.rfind("  - "));
  expect_refused(two, {"chains", "exactly 3"});
  std::string four = good_model();
  four += four.substr(four.rfind("  - "));
  expect_refused(four, {"chains", "exactly 3"});
  expect_refused("name: x\nchains: {a_mm: 1}\n", {"chains", "exactly 3"});
  expect_refused("name: x\nchains: [[1, 2], [3], [4]]\n", {"chains[1]", "not a mapping"});
}

TEST_F(StageModelFileFaults, UnknownAndRepeatedKeysAreNamed) {
  std::string typo = good_model();
  typo.replace(typo.find("zero_offset_deg: 0.0"), 20, "zero_offset_deg: 0.0\n    zero_ofset_deg: 5.0");
  expect_refused(typo, {"chains[1].zero_ofset_deg", "unknown"});
  std::string twice = good_model();
  twice.replace(twice.find("b_mm: 242.0"), 11, "b_mm: 242.0\n    b_mm: 300.0");
  expect_refused(twice, {"chains[1].b_mm", "twice"});
  expect_refused("name: x\nnotes: y\n" + good_model().substr(good_model().find("chains:")), {"notes", "unknown"});
  expect_refused(good_model() + "name: other\n", {"name", "twice"});
  expect_refused("name: x\ndescription: [1]\n" + good_model().substr(good_model().find("chains:")),
                 {"description", "not a text"});
}

TEST_F(StageModelFileFaults, NotYamlOrNotAFileIsNamed) {
  expect_refused("name: [unclosed\n", {"not valid YAML"});
  expect_refused("", {"mapping"});
  try {
    load_model((dir_ / "absent.yaml").string());
    ADD_FAILURE() << "accepted a missing file";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rrr
