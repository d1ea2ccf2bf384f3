#include "cli_common.hpp"

#include "rrr/install_paths.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>


extern char** environ;

namespace rrr::cli {

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

int32_t fresh_message_id() {
  const int64_t ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                         std::chrono::system_clock::now().time_since_epoch()).count();
  return static_cast<int32_t>(ms % 2000000000) + 1;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  for (auto& f : out) {
    const auto b = f.find_first_not_of(" \t");
    const auto e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
  }
  return out;
}

bool parse_double(const std::string& field, double& out) {
  if (field.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size() || errno == ERANGE || !std::isfinite(v)) return false;
  out = v;
  return true;
}

std::vector<double> parse_triplet(const std::string& text, const std::string& what) {
  const auto f = split_csv(text);
  std::vector<double> v(3);
  if (f.size() != 3 || !parse_double(f[0], v[0]) || !parse_double(f[1], v[1]) ||
      !parse_double(f[2], v[2])) {
    throw UsageError(what + " must be three finite numbers 'a,b,c', got '" + text + "'");
  }
  return v;
}

bool looks_like_header(const std::string& line) {
  const auto f = split_csv(line);
  double v;
  return !f.empty() && !f[0].empty() && !parse_double(f[0], v);
}

Input::Input(const std::string& path) : in_(&std::cin) {
  if (!path.empty() && path != "-") {
    auto f = std::make_unique<std::ifstream>(path);
    if (!*f) throw UsageError("cannot open input file '" + path + "'");
    in_ = f.get();
    owned_ = std::move(f);
  }
}

void run_plot_script(const std::string& script, const std::vector<std::string>& args) {
  const char* py = std::getenv("RRR_PYTHON");
  const std::string python = (py != nullptr && *py != '\0') ? py : "/usr/bin/python3";
  const char* dir = std::getenv("RRR_SCRIPTS_DIR");
  const std::string path =
      ((dir != nullptr && *dir != '\0') ? std::string(dir) : rrr::data_dir() + "/scripts") + "/" + script;
  std::vector<std::string> argv_s = {python, path};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    throw std::runtime_error("cannot start " + python + ": " + std::strerror(rc));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid failed for " + script);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("plot script " + path + " failed (status " + std::to_string(status) +
                             ")");
  }
}

void check_output_file(const std::string& option, const std::string& path) {
  const std::filesystem::path p(path);
  const std::filesystem::path dir = p.parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir)) {
    throw UsageError(option + " " + path + ": the folder '" + dir.string() + "' does not exist");
  }
  if (std::filesystem::is_directory(p)) throw UsageError(option + " " + path + ": is a folder");
}

}  // namespace rrr::cli
