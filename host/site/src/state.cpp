// The state folder's writes and the settings as a person reads them.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rrr/site/site.hpp"
#include "rrr/system/records.hpp"

namespace fs = std::filesystem;

namespace rrr::site {
namespace {

// The rename that put a file in place is on disk only once its folder is synced.
void sync_folder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open folder '" + dir.string() + "': " + std::strerror(errno));
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (r != 0) throw std::runtime_error("cannot sync folder '" + dir.string() + "': " + std::strerror(err));
}

std::string read_whole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "' to keep it as '" + path + ".prev'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

void store_state_file(const std::string& path, const std::string& text) {
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the state folder '" + dir.string() + "': " + ec.message());
  // The previous version first, whole (write_file_atomic), so that `path` always names a whole
  // file: the old one until the new one is renamed over it.
  if (fs::exists(path)) system::write_file_atomic(path + ".prev", read_whole(path));
  system::write_file_atomic(path, text);
  sync_folder(dir);
}

std::string describe(const Site& s) {
  std::ostringstream os;
  auto line = [&](const std::string& key, const std::string& value) {
    os << key << " = " << (value.empty() ? "(none)" : value) << "  ("
       << (s.from_file(key) ? "file " + s.path : std::string("default")) << ")\n";
  };
  auto num = [](const std::optional<double>& v) {
    if (!v) return std::string("(the camera file's, else the camera's)");
    std::ostringstream o;
    o << *v;
    return o.str();
  };
  os << "site " << (s.path.empty() ? "none (built-in defaults)" : s.path) << "\n";
  line("lcm.url", s.lcm_url);
  line("camera.source", s.camera_source);
  line("camera.exposure_us", num(s.exposure_us));
  line("camera.gain", num(s.gain));
  line("camera.frame_rate_hz", num(s.frame_rate_hz));
  line("camera.preview_hz", s.preview_hz ? num(s.preview_hz) : std::string("4 (rrr-vision's)"));
  line("camera.calibration", s.camera_file.empty() ? "(the synthetic camera's)" : s.camera_file);
  line("stage.calibration", s.stage_file.empty() ? "(the synthetic scene's)" : s.stage_file);
  line("control.model", s.control_model == "identified" ? "identified (" + identified_model_path(s) + ")"
                                                        : s.control_model);
  line("firmware.device", s.serial_device);
  line("firmware.baud", std::to_string(s.serial_baud));
  for (const std::string& p : realtime_processes()) {
    const auto it = s.realtime.find(p);
    const RealtimeSite rt = it == s.realtime.end() ? RealtimeSite{} : it->second;
    const std::string k = "realtime." + p + ".";
    line(k + "cpu", rt.cpu ? std::to_string(*rt.cpu) : "(the process's default)");
    line(k + "rt_priority", rt.rt_priority ? std::to_string(*rt.rt_priority) : "(the process's default)");
    line(k + "lock_memory", rt.lock_memory ? (*rt.lock_memory ? "true" : "false") : "(the process's default)");
  }
  line("state_dir", s.state_dir);
  return os.str();
}

}  // namespace rrr::site
