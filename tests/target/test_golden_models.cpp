// The MCU image's built-in copies of the five control models equal what the host conversion
// makes of common/models/*.yaml, bit for bit: the golden scenarios run the real models.
#include <gtest/gtest.h>

#include "builtin_models.hpp"
#include "rrr/convert/convert.hpp"

namespace {

TEST(GoldenModels, BuiltinModelsEqualHostConversionOfYaml) {
  for (const rrr::golden::NamedModel& nm : rrr::golden::kBuiltinModels) {
    const rrr::core::ModelFx f = rrr::convert::to_fixed(rrr::load_model(nm.name));
    for (unsigned i = 0; i < 3; ++i) {
      const auto& a = f.chains[i];
      const auto& b = nm.model.chains[i];
      EXPECT_EQ(a.a_nm, b.a_nm) << nm.name << " chain " << i + 1;
      EXPECT_EQ(a.b_nm, b.b_nm) << nm.name;
      EXPECT_EQ(a.h_nm, b.h_nm) << nm.name;
      EXPECT_EQ(a.d_nm, b.d_nm) << nm.name;
      EXPECT_EQ(a.alpha.raw(), b.alpha.raw()) << nm.name;
      EXPECT_EQ(a.beta.raw(), b.beta.raw()) << nm.name;
      EXPECT_EQ(a.zero_offset.raw(), b.zero_offset.raw()) << nm.name;
      EXPECT_EQ(a.elbow, b.elbow) << nm.name;
    }
  }
}

}  // namespace
