#include "rrr/vision/frame_source.hpp"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace rrr::vision {

std::string check_frame(const cv::Mat& image, int width, int height) {
  if (image.empty()) return "empty frame";
  if (image.channels() != 1) return "not a mono image (" + std::to_string(image.channels()) + " channels)";
  if (image.depth() != CV_8U && image.depth() != CV_16U) return "not an 8- or 16-bit image";
  if ((width > 0 && image.cols != width) || (height > 0 && image.rows != height))
    return "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) + ", expected " +
           std::to_string(width) + "x" + std::to_string(height);
  return "";
}

Frame load_frame_file(const std::string& path, int width, int height) {
  Frame f;
  f.name = path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    f.reason = "no such file";
    return f;
  }
  try {
    f.image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    f.image.release();
  }
  if (f.image.empty()) {
    f.reason = "not a readable image";
    return f;
  }
  f.reason = check_frame(f.image, width, height);
  return f;
}

ImageFileSource::ImageFileSource(std::vector<std::string> paths, int width, int height)
    : paths_(std::move(paths)), width_(width), height_(height) {}

bool ImageFileSource::next(Frame& out) {
  if (i_ >= paths_.size()) return false;
  out = load_frame_file(paths_[i_], width_, height_);
  out.index = static_cast<std::int64_t>(i_++);
  return true;
}

VideoSource::VideoSource(const std::string& s, int width, int height)
    : name_(s), width_(width), height_(height) {
  bool numeric = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
  if (numeric || s.rfind("/dev/video", 0) == 0) {
    const int idx = numeric ? std::stoi(s) : std::stoi(s.substr(10));
    cap_.open(idx, cv::CAP_V4L2);
    if (cap_.isOpened()) {
      cap_.set(cv::CAP_PROP_CONVERT_RGB, 0);
      if (width > 0) cap_.set(cv::CAP_PROP_FRAME_WIDTH, width);
      if (height > 0) cap_.set(cv::CAP_PROP_FRAME_HEIGHT, height);
    }
  } else {
    cap_.open(s);
  }
}

bool VideoSource::next(Frame& out) {
  out = Frame{};
  cv::Mat img;
  if (!cap_.isOpened() || !cap_.read(img)) return false;
  out.index = n_++;
  out.name = name_ + ":" + std::to_string(out.index);
  if (img.channels() == 3) {
    cv::cvtColor(img, out.image, cv::COLOR_BGR2GRAY);
    out.name += " (luminance)";
  } else {
    out.image = img;
  }
  out.reason = check_frame(out.image, width_, height_);
  return true;
}

SyntheticSource::SyntheticSource(RenderConfig cfg, std::function<Pose(std::int64_t)> pose_at,
                                 std::uint64_t seed0, std::int64_t count)
    : cfg_(std::move(cfg)), pose_at_(std::move(pose_at)), seed0_(seed0), count_(count) {}

bool SyntheticSource::next(Frame& out) {
  if (count_ >= 0 && n_ >= count_) return false;
  out = Frame{};
  out.index = n_;
  out.name = "synthetic:" + std::to_string(n_);
  out.image = render_frame(cfg_, pose_at_(n_), seed0_ + static_cast<std::uint64_t>(n_));
  out.sensor_bits = cfg_.sensor.bit_depth > 8 && cfg_.sensor.bit_depth < 16 ? cfg_.sensor.bit_depth : 0;
  out.camera_gain = cfg_.sensor.gain_e_per_dn;
  ++n_;
  return true;
}

}  // namespace rrr::vision
