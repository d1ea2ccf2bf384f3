#include "calibration_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/core/persistence.hpp>

#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace rrr::vision {
namespace detail {
namespace {

constexpr std::uintmax_t kMaxFileBytes = 1u << 20;

std::string quoted_excerpt(const std::string& s) {
  return "'" + (s.size() > 40 ? s.substr(0, 40) + "..." : s) + "'";
}

std::string show(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

// Built in place: GCC 12 at -O3 warns on `"[" + std::to_string(i)` (a false -Wrestrict,
// GCC PR105651), which -Werror makes a failed Release build.
std::string idx(int i) {
  std::string s(1, '[');
  s += std::to_string(i);
  s += ']';
  return s;
}
std::string idx(int r, int c) { return idx(r) + idx(c); }

}  // namespace

CalibrationFile::CalibrationFile(const std::string& path, const std::string& what) : path_(path), what_(what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error(path + ": no such file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxFileBytes)
    throw std::runtime_error(path + ": not a " + what + " (larger than 1 MiB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open " + what);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.find('\0') != std::string::npos) throw std::runtime_error(path + ": not a text file (NUL byte)");
  // OpenCV opens its files with "%YAML:1.0", which is not a YAML 1.2 directive; blanking the
  // line (not removing it) keeps yaml-cpp's line numbers those of the file.
  if (text.rfind("%YAML", 0) == 0) text.erase(0, text.find('\n') == std::string::npos ? text.size() : text.find('\n'));
  try {
    root_ = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": not an OpenCV YAML " + what + ": " + e.what());
  }
  if (!root_.IsMap()) throw std::runtime_error(path + ": not an OpenCV YAML " + what + " (not a mapping of fields)");
  std::set<std::string> seen;
  for (const auto& kv : root_) {
    if (!kv.first.IsScalar()) throw std::runtime_error(path + ": a field name is not a plain name");
    if (!seen.insert(kv.first.Scalar()).second) fail(kv.first.Scalar(), "given twice");
  }
}

void CalibrationFile::refuse_unknown_keys(const std::vector<std::string>& known) const {
  for (const auto& kv : root_) {
    const std::string& k = kv.first.Scalar();
    bool ok = false;
    for (const auto& n : known) ok = ok || n == k;
    if (!ok) fail(k, "unknown field of a " + what_);
  }
}

void CalibrationFile::fail(const std::string& key, const std::string& why) const {
  throw std::runtime_error(path_ + ": field '" + key + "': " + why);
}

void CalibrationFile::fail(const std::string& key, const std::string& index, const std::string& why) const {
  throw std::runtime_error(path_ + ": field '" + key + "' " + index + ": " + why);
}

bool CalibrationFile::has(const std::string& key) const { return static_cast<bool>(root_[key]); }

YAML::Node CalibrationFile::need(const std::string& key) const {
  const YAML::Node n = root_[key];
  if (!n) fail(key, "missing");
  return n;
}

double CalibrationFile::element(const YAML::Node& n, const std::string& key, const std::string& index) const {
  auto bad = [&](const std::string& why) {
    if (index.empty()) fail(key, why);
    fail(key, index, why);
  };
  if (!n.IsScalar()) bad("not a number");
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    bad("not a number: " + quoted_excerpt(n.Scalar()));
  }
  // yaml-cpp reads .nan and .inf as numbers; no field of a calibration may be either.
  if (!std::isfinite(v)) bad("not finite (" + n.Scalar() + ")");
  return v;
}

double CalibrationFile::number(const std::string& key) const { return element(need(key), key, ""); }

double CalibrationFile::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

int CalibrationFile::integer(const std::string& key, int min, int max) const {
  const YAML::Node n = need(key);
  if (!n.IsScalar()) fail(key, "not an integer");
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    fail(key, "not an integer: " + quoted_excerpt(n.Scalar()));
  }
  if (v < min || v > max)
    fail(key, std::to_string(v) + " is outside [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return static_cast<int>(v);
}

int CalibrationFile::integer(const std::string& key, int min, int max, int fallback) const {
  return has(key) ? integer(key, min, max) : fallback;
}

std::string CalibrationFile::text(const std::string& key, const std::string& fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = root_[key];
  if (!n.IsScalar()) fail(key, "not a text");
  return n.Scalar();
}

YAML::Node CalibrationFile::matrix_data(const std::string& key, int& rows, int& cols, int max_dim) const {
  const YAML::Node m = need(key);
  const std::string& tag = m.Tag();
  if (!m.IsMap() || (!tag.empty() && tag != "?" && tag != "!" &&
                     (tag.size() < 13 || tag.compare(tag.size() - 13, 13, "opencv-matrix") != 0)))
    fail(key, "not an !!opencv-matrix (rows, cols, dt, data)");
  for (const auto& kv : m) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    if (k != "rows" && k != "cols" && k != "dt" && k != "data") fail(key, "unknown matrix entry " + quoted_excerpt(k));
  }
  auto dim = [&](const char* name) {
    const YAML::Node d = m[name];
    if (!d) fail(key, std::string("matrix without '") + name + "'");
    long long v = -1;
    try {
      if (d.IsScalar()) v = d.as<long long>();
    } catch (const YAML::Exception&) {
    }
    if (v < 1 || v > max_dim)
      fail(key, std::string(name) + " is not an integer in [1, " + std::to_string(max_dim) + "]");
    return static_cast<int>(v);
  };
  rows = dim("rows");
  cols = dim("cols");
  const YAML::Node dt = m["dt"];
  if (!dt) fail(key, "matrix without 'dt'");
  if (!dt.IsScalar() || (dt.Scalar() != "d" && dt.Scalar() != "f"))
    fail(key, "dt " + (dt.IsScalar() ? quoted_excerpt(dt.Scalar()) : std::string("?")) +
                  " is not d or f (a one-channel floating-point matrix)");
  const YAML::Node data = m["data"];
  if (!data) fail(key, "matrix without 'data'");
  if (!data.IsSequence()) fail(key, "matrix 'data' is not a list");
  const std::size_t want = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  if (data.size() != want)
    fail(key, "data has " + std::to_string(data.size()) + " numbers, rows x cols = " + std::to_string(rows) + " x " +
                  std::to_string(cols) + " needs " + std::to_string(want));
  return data;
}

Eigen::MatrixXd CalibrationFile::matrix(const std::string& key, int rows, int cols, int max_free) const {
  int r = 0, c = 0;
  // Sizes are compared before the data is read: a 3x3 field given as 1024 x 1024 is refused
  // without reading a million numbers.
  const YAML::Node data = matrix_data(key, r, c, 1024);
  const std::string want = (rows < 0 ? std::string("N") : std::to_string(rows)) + "x" +
                           (cols < 0 ? std::string("N") : std::to_string(cols));
  if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols) || (rows < 0 && r > max_free) || (cols < 0 && c > max_free))
    fail(key, "is " + std::to_string(r) + "x" + std::to_string(c) + ", expected " + want +
                  (rows < 0 || cols < 0 ? " (N <= " + std::to_string(max_free) + ")" : ""));
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = element(data[static_cast<std::size_t>(i * c + j)], key, idx(i, j));
  return M;
}

Eigen::VectorXd CalibrationFile::vector(const std::string& key, int min_n, int max_n) const {
  int r = 0, c = 0;
  const YAML::Node data = matrix_data(key, r, c, 1024);
  const int n = r * c;
  if ((r != 1 && c != 1) || n < min_n || n > max_n)
    fail(key, "is " + std::to_string(r) + "x" + std::to_string(c) + ", expected a 1xN or Nx1 vector, N in [" +
                  std::to_string(min_n) + ", " + std::to_string(max_n) + "]");
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = element(data[static_cast<std::size_t>(i)], key, idx(i));
  return v;
}

Eigen::VectorXd CalibrationFile::list(const std::string& key, int n) const {
  const YAML::Node l = need(key);
  if (!l.IsSequence() || l.size() != static_cast<std::size_t>(n))
    fail(key, "not a list of " + std::to_string(n) + " numbers ([ a, b ])");
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = element(l[static_cast<std::size_t>(i)], key, idx(i));
  return v;
}

namespace {

// Every exception a load can raise becomes one std::runtime_error naming the file.
template <class Read>
auto guarded(const std::string& path, const std::string& what, Read&& read) {
  try {
    return read();
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": malformed " + what + ": " + e.what());
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": malformed " + what + ": " + e.what());
  }
}

}  // namespace
}  // namespace detail

// ---- camera calibration file ----

CameraCalibration load_camera_calibration(const std::string& path) {
  return detail::guarded(path, "camera calibration", [&] {
    const detail::CalibrationFile f(path, "camera calibration");
    // Other keys of OpenCV's calibration sample (calibration_time, per_view_reprojection_errors,
    // extrinsic_parameters, ...) are allowed and not read.
    CameraCalibration cam;
    cam.image_width = f.integer("image_width", 1, 65536);
    cam.image_height = f.integer("image_height", 1, 65536);
    const Eigen::MatrixXd K = f.matrix("camera_matrix", 3, 3);
    cam.fx_px = K(0, 0);
    cam.fy_px = K(1, 1);
    cam.cx_px = K(0, 2);
    cam.cy_px = K(1, 2);
    if (!(cam.fx_px > 0)) f.fail("camera_matrix", "[0][0]", "focal length fx_px must be positive, is " + detail::show(cam.fx_px));
    if (!(cam.fy_px > 0)) f.fail("camera_matrix", "[1][1]", "focal length fy_px must be positive, is " + detail::show(cam.fy_px));
    // The camera model has no skew: a file with one would be misread, not approximated.
    if (K(0, 1) != 0) f.fail("camera_matrix", "[0][1]", "skew must be 0 (the camera model has none), is " + detail::show(K(0, 1)));
    const double last[4][3] = {{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {2, 2, 1}};
    for (const auto& e : last) {
      const int r = int(e[0]), c = int(e[1]);
      if (K(r, c) != e[2])
        f.fail("camera_matrix", detail::idx(r, c), "must be " + detail::show(e[2]) + ", is " + detail::show(K(r, c)));
    }
    const Eigen::VectorXd D = f.vector("distortion_coefficients", 4, 5);
    for (int i = 0; i < D.size(); ++i) cam.dist[size_t(i)] = D(i);
    cam.avg_reprojection_error_px = f.number("avg_reprojection_error", 0.0);
    if (cam.avg_reprojection_error_px < 0) f.fail("avg_reprojection_error", "negative");
    cam.gain_e_per_dn = f.number("sensor_gain_e_per_dn", 0.0);
    if (cam.gain_e_per_dn < 0) f.fail("sensor_gain_e_per_dn", "negative");
    const double bits = f.number("sensor_bit_depth", 0.0);
    if (bits != std::floor(bits) || bits < 0 || bits > 16)
      f.fail("sensor_bit_depth", "must be a whole number of bits, 1..16 (0: the image's), is " + detail::show(bits));
    cam.sensor_bits = static_cast<int>(bits);
    return cam;
  });
}

void save_camera_calibration(const CameraCalibration& cam, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write camera calibration");
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx_px, 0, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1);
  cv::Mat D(5, 1, CV_64F);
  for (int i = 0; i < 5; ++i) D.at<double>(i) = cam.dist[static_cast<size_t>(i)];
  fs << "image_width" << cam.image_width << "image_height" << cam.image_height
     << "camera_matrix" << K << "distortion_coefficients" << D
     << "avg_reprojection_error" << cam.avg_reprojection_error_px;
  if (cam.gain_e_per_dn > 0) fs << "sensor_gain_e_per_dn" << cam.gain_e_per_dn;
  if (cam.sensor_bits > 0) fs << "sensor_bit_depth" << cam.sensor_bits;
}

// ---- stage calibration file ----

StageCalibration load_stage_calibration(const std::string& path) {
  return detail::guarded(path, "stage calibration", [&] {
    const detail::CalibrationFile f(path, "stage calibration");
    // Only this project writes the format: a misspelt stage_homography must not silently fall
    // back to the affine map.
    f.refuse_unknown_keys({"pixel_to_stage", "marker_layout", "stage_homography", "phi_range_deg", "mm_per_px",
                           "reference", "plate_residual_rms_mm", "layout_residual_rms_mm", "plate_dots",
                           "layout_frames"});
    StageCalibration st;
    st.pixel_to_stage = f.matrix("pixel_to_stage", 2, 3);
    if (!(std::abs(st.pixel_to_stage.leftCols<2>().determinant()) > 0))
      f.fail("pixel_to_stage", "singular (its 2x2 part has determinant 0)");
    const Eigen::MatrixXd L = f.matrix("marker_layout", -1, 2, 64);
    if (L.rows() < 2) f.fail("marker_layout", "has " + std::to_string(L.rows()) + " marker, at least 2 are needed");
    for (int r = 0; r < L.rows(); ++r) {
      for (int q = 0; q < r; ++q)
        if (L.row(r) == L.row(q))
          f.fail("marker_layout", detail::idx(r), "the same position as marker " + detail::idx(q));
      st.marker_layout_mm.emplace_back(L(r, 0), L(r, 1));
    }
    if (f.has("stage_homography")) {
      st.homography = f.matrix("stage_homography", 3, 3);
      if (!(std::abs(st.homography.determinant()) > 0)) f.fail("stage_homography", "singular (determinant 0)");
      st.has_homography = true;
    }
    // Absent: the range is not known, and the whole turn keeps the file measuring as before.
    if (f.has("phi_range_deg")) {
      const Eigen::VectorXd r = f.list("phi_range_deg", 2);
      std::string why;
      const int bad = phi_range_fault(r(0), r(1), why);
      if (bad >= 0) f.fail("phi_range_deg", detail::idx(bad), why);
      st.phi_min_deg = r(0);
      st.phi_max_deg = r(1);
    }
    // Written for the reader; derived from pixel_to_stage, so only checked for sense.
    if (f.has("mm_per_px") && !(f.number("mm_per_px") > 0)) f.fail("mm_per_px", "must be positive");
    st.reference = f.text("reference", "");
    st.plate_residual_rms_mm = f.number("plate_residual_rms_mm", 0.0);
    if (st.plate_residual_rms_mm < 0) f.fail("plate_residual_rms_mm", "negative");
    st.layout_residual_rms_mm = f.number("layout_residual_rms_mm", 0.0);
    if (st.layout_residual_rms_mm < 0) f.fail("layout_residual_rms_mm", "negative");
    st.plate_dots = f.integer("plate_dots", 0, 1 << 20, 0);
    st.layout_frames = f.integer("layout_frames", 0, 1 << 20, 0);
    return st;
  });
}

void save_stage_calibration(const StageCalibration& st, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write stage calibration");
  cv::Mat M(2, 3, CV_64F), L(static_cast<int>(st.marker_layout_mm.size()), 2, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) M.at<double>(r, c) = st.pixel_to_stage(r, c);
  for (int r = 0; r < L.rows; ++r) {
    L.at<double>(r, 0) = st.marker_layout_mm[size_t(r)].x();
    L.at<double>(r, 1) = st.marker_layout_mm[size_t(r)].y();
  }
  fs.writeComment("[x_mm y_mm]^T = pixel_to_stage [u v 1]^T, undistorted pixel, marker plane");
  fs << "pixel_to_stage" << M;
  fs.writeComment("LEDs in the platform frame, mm, in measurement order");
  fs << "marker_layout" << L;
  if (st.has_homography) {
    cv::Mat H(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H.at<double>(r, c) = st.homography(r, c);
    fs.writeComment("[x y w]^T = stage_homography [u v 1]^T: used instead of pixel_to_stage (camera tilt)");
    fs << "stage_homography" << H;
  }
  fs.writeComment("the platform's rotation range about home, deg: which marker is which on a symmetric plate");
  fs << "phi_range_deg" << "[:" << st.phi_min_deg << st.phi_max_deg << "]";
  fs << "mm_per_px" << mm_per_px(st);
  fs << "reference" << st.reference;
  fs << "plate_residual_rms_mm" << st.plate_residual_rms_mm;
  fs << "layout_residual_rms_mm" << st.layout_residual_rms_mm;
  fs << "plate_dots" << st.plate_dots << "layout_frames" << st.layout_frames;
}

}  // namespace rrr::vision
