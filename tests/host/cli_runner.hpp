// Runs the `rrr` binary with arguments and a given stdin; captures stdout, stderr and status.
#pragma once

#include <string>
#include <vector>

namespace rrr::test {

struct RunResult {
  int status = -1;  // exit code, or -1 if it did not exit normally
  std::string out, err;
};

RunResult run_rrr(const std::vector<std::string>& args, const std::string& stdin_text = "");

// Lines of a text, without the newline.
std::vector<std::string> lines(const std::string& text);

}  // namespace rrr::test
