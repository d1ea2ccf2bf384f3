// `rrr`: the host command line of the 3-RRR positioning stage.
#include <iostream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/version.hpp"
#include "exit_codes.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rrr: host tools of the vision-guided 3-RRR positioning stage"};
  app.require_subcommand(1);
  app.set_version_flag("--version", [&app] { return rrr::version_line(app.get_name()); });
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("rrr: error: ") + e.what() + " (see --help)\n";
  });
  rrr::cli::register_kinematics_commands(app);
  rrr::cli::register_core_commands(app);
  rrr::cli::register_system_commands(app);
  rrr::cli::register_vision_commands(app);
  rrr::cli::register_site_commands(app);
  rrr::cli::register_doctor_commands(app);
  rrr::cli::register_drives_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is a ParseError that exits 0; every bad argument is a usage error, status 2
    // (CLI11's own codes, 104-114, would tell a script nothing more).
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const rrr::cli::ExitError& e) {
    std::cerr << "rrr: error: " << e.what() << "\n";
    return rrr::cli::code_of(e.code());
  } catch (const rrr::cli::UsageError& e) {
    std::cerr << "rrr: error: " << e.what() << "\n";
    return 2;
  } catch (const rrr::ModelError& e) {
    std::cerr << "rrr: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rrr: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
