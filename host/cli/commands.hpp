// The `rrr` subcommands, each registered on the top-level app by its layer.
#pragma once

#include <CLI/CLI.hpp>

namespace rrr::cli {

// ik, fk, workspace, points: the reference kinematics of common/.
void register_kinematics_commands(CLI::App& app);

}  // namespace rrr::cli
