#include "rrr/install_paths.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace rrr {

std::string find_data_dir(const std::string& exe_path, int levels) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path dir = fs::path(exe_path).parent_path();
  for (int i = 0; i < levels && !dir.empty(); ++i) {
    const fs::path candidate = dir / "share" / "rrr";
    if (fs::is_directory(candidate, ec)) return candidate.string();
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

std::string data_dir() {
  if (const char* env = std::getenv("RRR_DATA_DIR"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the data folder: /proc/self/exe: " + ec.message() + " (set RRR_DATA_DIR)");
  const std::string found = find_data_dir(exe.string());
  if (found.empty()) {
    throw std::runtime_error("cannot find the data folder share/rrr/ in any folder above " + exe.string() +
                             " (a program is installed as <prefix>/bin/NAME beside <prefix>/share/rrr; set "
                             "RRR_DATA_DIR to use another)");
  }
  return found;
}

}  // namespace rrr
