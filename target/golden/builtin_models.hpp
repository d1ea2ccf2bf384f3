// The five control models of the paper (common/models/*.yaml) as the core holds them, for the
// MCU image and the golden scenarios, which cannot read YAML. tests/target/test_golden_models
// checks that these equal host::to_fixed(rrr::load_model(name)) bit for bit.
#pragma once

#include <array>

#include "rrr/core/kinematics.hpp"

namespace rrr::golden {

struct NamedModel {
  const char* name;
  core::ModelFx model;
};
extern const std::array<NamedModel, 5> kBuiltinModels;

}  // namespace rrr::golden
