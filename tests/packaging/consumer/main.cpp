// A program of another project, built against an installed rrr: the core's fixed-point inverse
// kinematics of a pose beside the double-precision reference, on the installed theoretical model.
// Exits 0 when the two agree within 1e-6 rad on every joint, and prints both.
#include <cmath>
#include <cstdio>

#include "rrr/convert/convert.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/runtime/heartbeat.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/version.hpp"

int main() {
  const rrr::StageModel model = rrr::load_model_file(RRR_CONSUMER_MODEL);
  rrr::core::PreparedModel prepared{};
  if (rrr::core::prepare_model(rrr::convert::to_fixed(model), prepared) != rrr::core::ModelStatus::ok) {
    std::fprintf(stderr, "consumer: the core refused the installed model\n");
    return 1;
  }
  const rrr::Pose pose{1.5, -2.0, 0.05};
  const rrr::IkResult ref = rrr::inverse_kinematics(model, pose);
  const rrr::core::IkFx fx = rrr::core::inverse_kinematics(prepared, rrr::convert::to_fixed(pose));
  if (fx.status != rrr::core::IkStatus::ok || ref.status == rrr::IkStatus::unreachable) {
    std::fprintf(stderr, "consumer: the pose is unreachable\n");
    return 1;
  }
  double worst_rad = 0;
  for (int i = 0; i < 3; ++i) {
    const double core_rad = rrr::convert::rad_from_bam(fx.theta[static_cast<size_t>(i)]);
    const double ref_rad = ref.theta_rad[static_cast<size_t>(i)];
    std::printf("joint %d: core %.9f rad, reference %.9f rad\n", i + 1, core_rad, ref_rad);
    worst_rad = std::fmax(worst_rad, std::fabs(std::remainder(core_rad - ref_rad, 2 * M_PI)));
  }
  std::printf("rrr %s, heartbeat period %lld us, worst joint difference %.3g rad\n", rrr::version(),
              static_cast<long long>(rrr::runtime::kHeartbeatPeriodUs), worst_rad);
  return worst_rad < 1e-6 ? 0 : 1;
}
