#include "rrr/sim/drive_faults.hpp"

namespace rrr::sim {
namespace {
constexpr DriveFault kAll[] = {DriveFault::late_feedback, DriveFault::no_feedback, DriveFault::wrong_sign,
                               DriveFault::no_hold,       DriveFault::same_boot_id, DriveFault::seq_repeat,
                               DriveFault::wrong_scale};
}  // namespace

const char* drive_fault_name(DriveFault f) noexcept {
  switch (f) {
    case DriveFault::none: return "none";
    case DriveFault::late_feedback: return "late-feedback";
    case DriveFault::no_feedback: return "no-feedback";
    case DriveFault::wrong_sign: return "wrong-sign";
    case DriveFault::no_hold: return "no-hold";
    case DriveFault::same_boot_id: return "same-boot-id";
    case DriveFault::seq_repeat: return "seq-repeat";
    case DriveFault::wrong_scale: return "wrong-scale";
  }
  return "none";
}

std::optional<DriveFault> parse_drive_fault(const std::string& name) {
  if (name == "none") return DriveFault::none;
  for (DriveFault f : kAll) {
    if (name == drive_fault_name(f)) return f;
  }
  return std::nullopt;
}

std::string drive_fault_names() {
  std::string s;
  for (DriveFault f : kAll) s += (s.empty() ? "" : "|") + std::string(drive_fault_name(f));
  return s;
}

}  // namespace rrr::sim
