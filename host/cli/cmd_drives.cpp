// rrr drives check: whatever answers on the drive channels exercised against the drive contract
// (docs/drives.md). The procedure is host/drive_check's; this file parses, refuses and prints.
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/drive_check/drive_check.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"

namespace rrr::cli {
namespace {

struct DrivesCheckOpts {
  std::string lcm_url = channels::kDefaultUrl;
  bool allow_motion = false;
  int64_t period_us = 1000;
  drive_check::CheckOptions check{};
};

void run_drives_check(DrivesCheckOpts& o) {
  namespace dc = drive_check;
  if (!o.allow_motion) {
    throw UsageError("drives check moves the drives: give --allow-motion and --range-deg D (at most " +
                     std::to_string(dc::kMaxRangeDeg) + " deg) once the stage is free to move that far");
  }
  o.check.req = dc::default_requirements(o.period_us);
  if (const std::string why = dc::check_options_error(o.check); !why.empty()) {
    throw UsageError("drives check: " + why + " (see --help)");
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw ExitError(ExitCode::error, "cannot open LCM at " + o.lcm_url);
  runtime::install_stop_handlers();
  dc::DriveCheckNode node(lcm, o.check, [](const std::string& s) { std::cerr << "rrr drives check: " << s << std::endl; });
  dc::run_on_real_clock(lcm, node, o.period_us);
  if (runtime::stop_requested()) {
    throw ExitError(ExitCode::interrupted, "drives check interrupted: setpoints stopped, the drives hold where they stand");
  }
  if (node.outcome() == dc::Outcome::servo_busy) {
    throw ExitError(ExitCode::servo_busy,
                    "another publisher on RRR_SERVO (a controller running?): nothing sent (stop rrr-controller or "
                    "rrr-serial-bridge first)");
  }
  for (const dc::Verdict& v : dc::evaluate(node.record(), o.check)) std::cout << dc::format_verdict(v) << "\n";
  std::cout << std::flush;
  if (const auto off = dc::offset_from_start(node.record(), node.start()); !off.empty() && !node.record().moves.empty()) {
    std::cerr << "rrr drives check: back where they started: drives 1, 2, 3 at " << off[0] << ", " << off[1] << ", "
              << off[2] << " counts from it\n";
  }
  if (node.outcome() == dc::Outcome::foreign_publisher) {
    throw ExitError(ExitCode::servo_busy,
                    "another publisher appeared on RRR_SERVO during the check: it stopped sending at once (the drives "
                    "hold where they stood); the figures above are of the part that ran");
  }
  bool all_met = true;
  for (const dc::Verdict& v : dc::evaluate(node.record(), o.check)) all_met = all_met && v.checked && v.met;
  if (!all_met) throw ExitError(ExitCode::drives_not_met, "the drives do not keep the contract of docs/drives.md (lines NOT MET above)");
}

}  // namespace

void register_drives_commands(CLI::App& app) {
  auto* drives = app.add_subcommand("drives", "The servo drives behind RRR_SERVO / RRR_ENCODER (docs/drives.md)");
  drives->require_subcommand(1);
  auto o = std::make_shared<DrivesCheckOpts>();
  auto* c = drives->add_subcommand(
      "check",
      "MOVES the drives: checks whatever answers on RRR_SERVO / RRR_ENCODER against the drive contract, one line per "
      "requirement (met | NOT MET), then returns them to where they started. Refuses while a controller publishes "
      "setpoints. Exit 0: every requirement met; " +
          std::to_string(code_of(ExitCode::drives_not_met)) + ": one not met; " +
          std::to_string(code_of(ExitCode::servo_busy)) + ": RRR_SERVO busy");
  c->add_flag("--allow-motion", o->allow_motion, "Required: the check moves each drive by +-range");
  c->add_option("--range-deg", o->check.range_deg,
                "How far each drive moves either way, deg (required; at most " + std::to_string(drive_check::kMaxRangeDeg) + ")");
  c->add_option("--speed-deg-s", o->check.speed_deg_s, "The ramps' joint speed, deg/s")->capture_default_str();
  c->add_option("--duration-s", o->check.duration_s, "The still phase before the moves (feedback rate and jitter), s")
      ->capture_default_str();
  c->add_flag("--expect-restart", o->check.expect_restart,
              "At the end, wait for the drives to be restarted and check that their boot id changes");
  c->add_option("--restart-wait-s", o->check.restart_wait_s, "With --expect-restart: how long to wait for it, s")
      ->capture_default_str();
  c->add_option("--period-us", o->period_us, "The servo period the drives publish at, us")->capture_default_str();
  c->add_option("--lcm-url", o->lcm_url, "LCM URL of the drives")->capture_default_str();
  c->callback([o] { run_drives_check(*o); });
}

}  // namespace rrr::cli
