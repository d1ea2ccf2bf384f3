// Helpers shared by the `rrr` subcommands: one-line errors, CSV in and out, running the
// plotting scripts. The subcommands themselves stay thin shells over the libraries.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "rrr/system/records.hpp"

namespace rrr::cli {

// An error the user can fix: printed as one line, exit status 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A number for CSV output: 15 significant digits, the shortest form.
std::string fmt(double v);

// An id for a request or a model sent to the controller: the wall clock's milliseconds, 1 to
// 2e9, so that a status about an earlier one is never taken for this one.
int32_t fresh_message_id();

// Splits a CSV line on commas (no quoted fields on input: the stage's CSV is numbers).
std::vector<std::string> split_csv(const std::string& line);
// Quotes a field if it holds a comma, a quote or a line break (rrr/system/records.hpp).
using system::csv_field;
// Strict number parse: the whole field must be a finite double.
bool parse_double(const std::string& field, double& out);
// "x,y,phi" -> three doubles, or UsageError naming `what`.
std::vector<double> parse_triplet(const std::string& text, const std::string& what);
// A header line is one whose first field is not a number.
bool looks_like_header(const std::string& line);

// An output file that can be created, checked before the work that makes it: its folder exists
// and it is not itself a folder (UsageError naming the option, the path and what is wrong).
void check_output_file(const std::string& option, const std::string& path);

// stdin when path is empty or "-", otherwise the file (UsageError if it cannot be opened).
class Input {
 public:
  explicit Input(const std::string& path);
  std::istream& stream() { return *in_; }

 private:
  std::unique_ptr<std::istream> owned_;
  std::istream* in_;
};

// Runs scripts/NAME with Debian's python3, /usr/bin/python3 (RRR_PYTHON overrides), arguments
// passed as an argv array (no shell). The scripts' shebang names the same Python, so that one run
// by hand finds the same matplotlib (ctest cli_plot_scripts_use_rrrs_python). Throws std::runtime_error if it cannot start or exits non-zero.
void run_plot_script(const std::string& script, const std::vector<std::string>& args);

// Files written whole or not at all, and rename(2) with the error in the exception: the
// records' own (rrr/system/records.hpp).
using system::rename_file;
using system::write_file_atomic;

}  // namespace rrr::cli
