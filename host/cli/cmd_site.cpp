// rrr --site FILE and `rrr site show`: the site file read once per run, after parsing, filling
// every option of the chosen subcommand that the command line did not give (command line > site
// file > built-in default), and the state folder's writes of the calibrations' --store.
#include <iostream>
#include <memory>
#include <utility>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/site/site_options.hpp"
#include "site_cli.hpp"

namespace rrr::cli {
namespace {

site::Site& the_site() {
  static site::Site s = site::default_site();
  return s;
}

std::string& the_refusal() {
  static std::string r;
  return r;
}

// What each subcommand takes from the site (docs/site.md). The acquisition settings apply to a
// camera given as --source aravis:ID; the source itself stays the command line's (IMAGES or
// --source), as a calibration's frames are.
const std::vector<std::pair<std::string, std::vector<site::OptionFill>>>& command_fills() {
  const site::OptionFill url{"--lcm-url", "lcm.url"}, model{"--model", "control.model"},
      camera{"--camera", "camera.calibration"}, stage{"--stage", "stage.calibration"},
      exposure{"--exposure-us", "camera.exposure_us"}, gain{"--gain", "camera.gain"},
      rate{"--frame-rate-hz", "camera.frame_rate_hz"};
  static const std::vector<std::pair<std::string, std::vector<site::OptionFill>>> f = {
      {"move", {url}},
      {"stop", {url}},
      {"experiment", {model}},
      {"ik", {model}},
      {"fk", {model}},
      {"workspace", {model}},
      {"calibrate kinematics", {url, {"--start-model", "control.model"}}},
      {"calibrate camera", {exposure, gain, rate}},
      {"calibrate stage", {camera, exposure, gain, rate}},
      {"measure", {camera, stage, exposure, gain, rate}},
  };
  return f;
}

// "calibrate stage" -> that subcommand of `root`, or nullptr.
CLI::App* find_command(CLI::App& root, const std::string& path) {
  CLI::App* a = &root;
  size_t from = 0;
  while (a != nullptr && from <= path.size()) {
    const size_t space = path.find(' ', from);
    const std::string name = path.substr(from, space == std::string::npos ? std::string::npos : space - from);
    CLI::App* next = nullptr;
    for (CLI::App* s : a->get_subcommands([](CLI::App*) { return true; })) {
      if (s->get_name() == name) next = s;
    }
    a = next;
    if (space == std::string::npos) break;
    from = space + 1;
  }
  return a;
}

// Options that are required on the command line unless the site gives them: made optional
// before parsing and checked after the site has filled what it gives.
using Relaxed = std::vector<std::pair<CLI::App*, CLI::Option*>>;

void relax_required(CLI::App& root, Relaxed& relaxed) {
  for (const auto& [path, fills] : command_fills()) {
    CLI::App* c = find_command(root, path);
    if (c == nullptr) continue;
    for (const site::OptionFill& f : fills) {
      CLI::Option* o = c->get_option_no_throw(f.option);
      if (o == nullptr || !o->get_required()) continue;
      o->required(false);
      relaxed.emplace_back(c, o);
    }
  }
}

void read_site(CLI::App& root, const std::string& given, const Relaxed& relaxed) {
  try {
    the_site() = site::find_site(given);
    for (const auto& [path, fills] : command_fills()) {
      CLI::App* c = find_command(root, path);
      if (c != nullptr && c->parsed()) site::fill_options(*c, the_site(), fills);
    }
  } catch (const site::SiteError& e) {
    // `rrr doctor` reports a refused site as its first check, and goes on with the defaults.
    CLI::App* doctor = find_command(root, "doctor");
    if (doctor == nullptr || !doctor->parsed()) throw UsageError(e.what());
    the_refusal() = e.what();
    the_site() = site::default_site();
  }
  for (const auto& [c, o] : relaxed) {
    if (c->parsed() && o->count() == 0) {
      std::string key;
      for (const auto& [path, fills] : command_fills()) {
        for (const site::OptionFill& f : fills) key = f.option == o->get_name() ? f.key : key;
      }
      throw UsageError(o->get_name() + " is required (or " + key + " in the site file: docs/site.md)");
    }
  }
}

}  // namespace

const site::Site& loaded_site() { return the_site(); }
const std::string& site_refusal() { return the_refusal(); }

void store_in_state(const std::string& written, const std::string& stored) {
  Input in(written);
  std::string text((std::istreambuf_iterator<char>(in.stream())), std::istreambuf_iterator<char>());
  site::store_state_file(stored, text);
  std::cout << "stored," << csv_field(stored) << "\n";
}

void register_site_commands(CLI::App& app) {
  auto given = std::make_shared<std::string>();
  auto relaxed = std::make_shared<Relaxed>();
  app.add_option("--site", *given,
                 std::string("Site file: fills the options a command does not give (default $RRR_SITE, else ") +
                     site::kDefaultSitePath + " if it exists; none: no site; docs/site.md)");
  // Before parsing, when every command has registered its options.
  app.preparse_callback([&app, relaxed](size_t) { relax_required(app, *relaxed); });
  // After parsing, before any command runs.
  app.parse_complete_callback([&app, given, relaxed] { read_site(app, *given, *relaxed); });
  auto* c = app.add_subcommand("site", "The site file (docs/site.md)");
  c->require_subcommand(1);
  c->add_subcommand("show", "Print the settings of the site, each with where it came from (file or default)")
      ->callback([] { std::cout << site::describe(loaded_site()); });
}

}  // namespace rrr::cli
