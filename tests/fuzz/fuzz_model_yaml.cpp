// The model file loader on arbitrary text: rrr::parse_model_yaml must throw ModelError (naming
// the source) or return a model that passes validate_model; any other exception, crash, hang or
// sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "rrr/stage_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rrr::StageModel m;
  try {
    m = rrr::parse_model_yaml(text, "fuzz");
  } catch (const rrr::ModelError& e) {
    if (std::string(e.what()).find("fuzz") == std::string::npos) {
      std::fprintf(stderr, "ModelError does not name the source: %s\n", e.what());
      std::abort();
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_model_yaml threw something other than ModelError: %s\n", e.what());
    std::abort();
  }
  try {
    rrr::validate_model(m, "fuzz");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_model_yaml returned a model validate_model refuses: %s\n", e.what());
    std::abort();
  }
  return 0;
}
