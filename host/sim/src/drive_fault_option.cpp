#include <CLI/CLI.hpp>

#include "rrr/sim/drive_faults.hpp"

namespace rrr::sim {

void add_drive_fault_option(CLI::App& app, DriveFault& fault) {
  app.add_option_function<std::string>(
         "--break",
         [&fault](const std::string& name) {
           const std::optional<DriveFault> f = parse_drive_fault(name);
           if (!f) throw CLI::ValidationError("--break", name + " is not a fault (allowed: " + drive_fault_names() + ")");
           fault = *f;
         },
         "Fault injection for testing the drive check (docs/drives.md): break one requirement of the drive "
         "contract (" + drive_fault_names() + "); off by default")
      ->group("Fault injection");
}

}  // namespace rrr::sim
