// Fault injection for testing the drive check (`rrr drives check`, docs/drives.md): the simulated
// stage made to break one requirement of the drive contract at a time. Off by default; a stage
// running with one says so in its ready line. Never a model of a real stage: only a way to show
// that each of the check's requirements fails when it should.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace rrr::sim {

enum class DriveFault : uint8_t {
  none,
  late_feedback,  // every reading published kLateFeedbackUs after it was taken
  no_feedback,    // no reading at all on RRR_ENCODER
  wrong_sign,     // each drive turns the other way from where it started (its reading true)
  no_hold,        // setpoints stopped: the drives go on at the last setpoints' speed, never hold
  same_boot_id,   // the boot id is 1 whatever --boot-id says: a restart is not seen in it
  seq_repeat,     // every kSeqRepeatEvery-th reading carries the sequence number of the one before
  wrong_scale,    // each drive turns half the commanded angle (as if 2^23 counts per turn)
};

inline constexpr int64_t kLateFeedbackUs = 30000;
inline constexpr int64_t kSeqRepeatEvery = 50;

// "late-feedback", ... ("none" for none).
const char* drive_fault_name(DriveFault f) noexcept;
std::optional<DriveFault> parse_drive_fault(const std::string& name);
// Every name but "none", separated by '|': for help texts and errors.
std::string drive_fault_names();

// --break FAULT on a stage's command line (rrr_sim_options).
void add_drive_fault_option(CLI::App& app, DriveFault& fault);

}  // namespace rrr::sim
