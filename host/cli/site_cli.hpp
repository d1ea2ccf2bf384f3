// The site as `rrr` reads it: the one loaded for this run (after parsing; register_site_commands
// in commands.hpp reads it and fills the subcommands' options from it), and the state folder's
// writes the calibrations' --store options make.
#pragma once

#include <string>

#include "rrr/site/site.hpp"

namespace rrr::cli {

// The site of this run: --site, $RRR_SITE, /etc/rrr/site.yaml, or none (built-in defaults).
const site::Site& loaded_site();
// Under `rrr doctor` only: the loader's refusal of the site file ("" when it loaded); the site is
// then the built-in defaults. Every other command stops on a refused site (exit 2).
const std::string& site_refusal();

// --store: `written` (the file a calibration has just written) kept in the state folder at
// `stored` (site::stored_*_path), the previous one as .prev; prints where.
void store_in_state(const std::string& written, const std::string& stored);

}  // namespace rrr::cli
