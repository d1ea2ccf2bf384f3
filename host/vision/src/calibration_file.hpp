// The camera and stage calibration files (OpenCV FileStorage YAML), private to host/vision: the
// load_* / save_* functions of camera_model.hpp and stage_calibration.hpp live in
// calibration_file.cpp. Files are written by cv::FileStorage (OpenCV's own format, readable by
// OpenCV tools) but read by yaml-cpp: OpenCV 4.6's YAML parser never returns on some malformed
// texts, so untrusted text never reaches it. Every refusal is a std::runtime_error of the form
// "<file>: field '<key>' [<index>]: <why>".
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

namespace rrr::vision::detail {

// One calibration file parsed, with typed accessors that refuse what the loaders cannot use:
// a missing required field, a number that is not finite, a matrix of the wrong size or type.
class CalibrationFile {
 public:
  // Reads and parses `path` as an OpenCV YAML `what` ("camera calibration", ...): refuses a
  // missing file, a file over 1 MiB, a NUL byte, text that is not YAML, and a top level that is
  // not a mapping or repeats a key. The "%YAML:1.0" line OpenCV writes first is skipped.
  CalibrationFile(const std::string& path, const std::string& what);

  // Refuses every top-level key not in `known` (a misspelt optional key is not silently dropped).
  void refuse_unknown_keys(const std::vector<std::string>& known) const;

  bool has(const std::string& key) const;
  // The raw node of a top-level key (empty if absent), for a map that its reader walks itself
  // (host/vision_aravis's `acquisition:`).
  YAML::Node node(const std::string& key) const { return root_[key]; }
  // A finite number. The optional form returns `fallback` when the key is absent.
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  // An integer in [min, max].
  int integer(const std::string& key, int min, int max) const;
  int integer(const std::string& key, int min, int max, int fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  // An !!opencv-matrix map (rows, cols, dt d or f, data of rows * cols finite numbers) of
  // exactly rows x cols; -1 leaves that dimension free within [1, max_free].
  Eigen::MatrixXd matrix(const std::string& key, int rows, int cols, int max_free = 1024) const;
  // An !!opencv-matrix of 1 x n or n x 1, n in [min_n, max_n].
  Eigen::VectorXd vector(const std::string& key, int min_n, int max_n) const;
  // A plain YAML list of exactly n finite numbers ("key: [ a, b ]", as cv::FileStorage writes
  // a "[:" sequence).
  Eigen::VectorXd list(const std::string& key, int n) const;

  [[noreturn]] void fail(const std::string& key, const std::string& why) const;
  [[noreturn]] void fail(const std::string& key, const std::string& index, const std::string& why) const;
  const std::string& path() const { return path_; }

 private:
  YAML::Node need(const std::string& key) const;
  double element(const YAML::Node& n, const std::string& key, const std::string& index) const;
  // Checks the matrix map's shape and type; returns its data sequence.
  YAML::Node matrix_data(const std::string& key, int& rows, int& cols, int max_dim) const;

  std::string path_;
  std::string what_;
  YAML::Node root_;
};

}  // namespace rrr::vision::detail
