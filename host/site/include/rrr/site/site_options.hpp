// The site on a command line: after CLI11 has parsed it, each option the user did not give takes
// the site file's value (command line > site file > built-in default), and a model option that
// says `identified` names the state folder's model. The processes and `rrr` both use it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rrr/site/site.hpp"

namespace rrr::site {

// An option a site key fills: the option's name ("--lcm-url") and the dotted key ("lcm.url").
struct OptionFill {
  std::string option;
  std::string key;
};

// The value the site file gives for `key` as an option's text; nothing when the file does not
// give it (the option keeps its own default).
std::optional<std::string> file_value(const Site& s, const std::string& key);

// A process's fills: --lcm-url, its real-time options from realtime.<process>, and what it
// takes (the vision's camera, the controller's model, the bridge's line).
std::vector<OptionFill> process_fills(const std::string& process);

// On `app`, parsed: each of `fills` that the command line did not give (option->count() == 0),
// and that excludes no option it did give, takes file_value(); then a --model or --start-model
// that says `identified` is given the state folder's model instead. Throws SiteError (no
// identified model yet; a stored calibration not yet written) or CLI11's error for a value its
// option refuses. Returns "--option key" for each option filled.
std::vector<std::string> fill_options(CLI::App& app, const Site& s, const std::vector<OptionFill>& fills);

}  // namespace rrr::site
