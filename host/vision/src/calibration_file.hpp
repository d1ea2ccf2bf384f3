// Reading the OpenCV YAML calibration files safely, shared by the camera and stage loaders
// (private to host/vision). Every failure is a std::runtime_error naming the file.
#pragma once

#include <functional>
#include <string>

#include <opencv2/core.hpp>

namespace rrr::vision::detail {

// Opens `path` for reading as an OpenCV YAML `what` ("camera calibration", ...): refuses a
// missing file and a file with a NUL byte (OpenCV 4.6's YAML parser never returns on some).
cv::FileStorage open_calibration_file(const std::string& path, const std::string& what);

// Refuses a matrix node whose declared size exceeds 1024 x 1024, before OpenCV allocates it
// (rows: 2000000000 would otherwise ask for gigabytes before the data count is compared).
void check_matrix_node(const cv::FileNode& n, const std::string& path, const std::string& key);

// Runs `read`, turning OpenCV's cv::Exception (a node of the wrong shape) and other
// std::exceptions (std::length_error on some malformed text) into the same one-line
// std::runtime_error as every other malformed entry.
void report_malformed(const std::string& path, const std::string& what, const std::function<void()>& read);

}  // namespace rrr::vision::detail
