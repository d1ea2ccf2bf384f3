#include "calibration_file.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace rrr::vision::detail {

cv::FileStorage open_calibration_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error(path + ": no such file");
  {
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.find('\0') != std::string::npos) throw std::runtime_error(path + ": not a text file (NUL byte)");
  }
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw std::runtime_error(path + ": not an OpenCV YAML " + what);
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot open " + what);
  return fs;
}

void check_matrix_node(const cv::FileNode& n, const std::string& path, const std::string& key) {
  if (!n.isMap() || !n["rows"].isInt() || !n["cols"].isInt() || static_cast<int>(n["rows"]) < 0 ||
      static_cast<int>(n["rows"]) > 1024 || static_cast<int>(n["cols"]) < 0 || static_cast<int>(n["cols"]) > 1024)
    throw std::runtime_error(path + ": '" + key + "' is not a matrix of at most 1024 x 1024");
}

void report_malformed(const std::string& path, const std::string& what, const std::function<void()>& read) {
  try {
    read();
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": malformed " + what + ": " + e.err);
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": malformed " + what + ": " + e.what());
  }
}

}  // namespace rrr::vision::detail
