// The `rrr` subcommands, each registered on the top-level app by its layer.
#pragma once

#include <CLI/CLI.hpp>

#include "rrr/kinematics.hpp"

namespace rrr::cli {

// ik, fk, workspace, points: the reference kinematics of common/.
void register_kinematics_commands(CLI::App& app);

// fuzzy (and the core's fixed-point tools): target/'s control core. cmd_core.cpp.
void register_core_commands(CLI::App& app);
// The core's fixed-point IK behind `rrr ik --fixed`: same result type as the double reference,
// angles converted back to rad for output. cmd_core.cpp.
IkResult fixed_point_ik(const StageModel& model, const Pose& pose);

// move, stop, experiment, robustness: the running system (host/system). cmd_system.cpp.
void register_system_commands(CLI::App& app);

// render, measure, calibrate: host/vision. cmd_vision.cpp.
void register_vision_commands(CLI::App& app);

// calibrate kinematics (under `calibrate`): host/calibration's procedure on the simulated stage or
// the running processes (host/system's calibration stage). cmd_calibrate_kinematics.cpp.
void register_calibrate_kinematics(CLI::App& calibrate);

// --site and `site show`: the site file that fills the other commands' options. cmd_site.cpp.
void register_site_commands(CLI::App& app);
// doctor: checks this PC's stage system (host/doctor). cmd_doctor.cpp.
void register_doctor_commands(CLI::App& app);
// drives check: the drive contract checked against whatever answers on the drive channels
// (host/drive_check). cmd_drives.cpp.
void register_drives_commands(CLI::App& app);

}  // namespace rrr::cli
