#include "rrr/vision/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "rrr/vision/pose.hpp"

namespace rrr::vision {
namespace {

std::string size_text(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height) + " px"; }

std::string image_name(const std::vector<std::string>& names, size_t k) {
  return k < names.size() ? names[k] : "image " + std::to_string(k + 1);
}

}  // namespace

CameraCalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const BoardSpec& board,
                                         const Progress& progress, const std::vector<std::string>& names) {
  CameraCalibrationResult res;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<cv::Point3f> grid;
  for (int j = 0; j < board.rows; ++j)
    for (int i = 0; i < board.cols; ++i)
      grid.emplace_back(float(i * board.square_mm), float(j * board.square_mm), 0.f);
  cv::Size size;
  size_t first = 0;  // the image that set the size
  const cv::Size pattern(board.cols, board.rows);
  for (size_t k = 0; k < images.size(); ++k) {
    if (progress) progress(int(k), int(images.size()));
    cv::Mat g = images[k];
    if (g.empty()) {
      res.not_found.push_back(int(k));
      continue;
    }
    if (size.area() == 0) {
      size = g.size();
      first = k;
    }
    if (g.size() != size) {
      throw std::runtime_error("calibration images differ in size: " + image_name(names, k) + " is " +
                               size_text(g.size()) + ", " + image_name(names, first) + " is " + size_text(size));
    }
    if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
    if (g.depth() == CV_16U) {
      // Scaled by the frame's own maximum: a 12-bit sensor's 0..4095 would otherwise be 0..16.
      double mx = 0;
      cv::minMaxLoc(g, nullptr, &mx);
      g.convertTo(g, CV_8U, 255.0 / std::max(mx, 1.0));
    }
    std::vector<cv::Point2f> corners;
    bool found = false;
    if (board.kind == BoardSpec::Kind::chessboard) {
      // The classic detector finds a 2048 x 2048 board in ~10 ms where the sector-based one
      // takes seconds; cornerSubPix then refines to a few hundredths of a pixel.
      found = cv::findChessboardCorners(g, pattern, corners,
                                        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (found)
        cv::cornerSubPix(g, corners, cv::Size(11, 11), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    } else {
      found = cv::findCirclesGrid(g, pattern, corners, cv::CALIB_CB_SYMMETRIC_GRID);
    }
    if (!found) {
      res.not_found.push_back(int(k));
      continue;
    }
    res.used.push_back(int(k));
    object.push_back(grid);
    image.push_back(corners);
  }
  if (progress) progress(int(images.size()), int(images.size()));
  if (object.size() < 3)
    throw std::runtime_error("board found in " + std::to_string(object.size()) +
                             " images; Zhang's method needs at least 3");
  cv::Mat K, D, std_in, std_ex, per_view;
  std::vector<cv::Mat> rv, tv;
  res.rms_px = cv::calibrateCamera(object, image, size, K, D, rv, tv, std_in, std_ex, per_view, 0,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  res.camera.image_width = size.width;
  res.camera.image_height = size.height;
  res.camera.fx_px = K.at<double>(0, 0);
  res.camera.fy_px = K.at<double>(1, 1);
  res.camera.cx_px = K.at<double>(0, 2);
  res.camera.cy_px = K.at<double>(1, 2);
  for (int i = 0; i < 5 && i < int(D.total()); ++i) res.camera.dist[size_t(i)] = D.at<double>(i);
  res.camera.avg_reprojection_error_px = res.rms_px;
  for (int i = 0; i < per_view.rows; ++i) res.per_view_rms_px.push_back(per_view.at<double>(i));
  return res;
}

namespace {

std::vector<Blob> detect_all(const cv::Mat& img, DetectorConfig cfg, int max_blobs) {
  cfg.max_candidates = max_blobs;
  DetectScratch s;
  Detection d;
  detect_blobs(img, cfg, s, d);
  if (d.check == FrameCheck::empty) throw std::runtime_error("empty image");
  if (d.check == FrameCheck::bad_type) throw std::runtime_error("not a mono 8- or 16-bit image");
  if (d.check == FrameCheck::saturated) throw std::runtime_error("saturated image");
  if (d.too_many) throw std::runtime_error("more than " + std::to_string(max_blobs) + " blobs");
  return d.blobs;
}

}  // namespace

// The plate's dots in grid order (slot = row * cols + col, row 0 at -y), distorted pixels.
std::vector<Eigen::Vector2d> index_plate(const CameraCalibration& camera, const PlateSpec& plate,
                                         const cv::Mat& image, const DetectorConfig& detector,
                                         const std::string& what) {
  const int n_dots = plate.cols * plate.rows;
  std::vector<Blob> dots;
  try {
    dots = detect_all(image, detector, n_dots + 8);
  } catch (const std::exception& e) {
    throw std::runtime_error(what + ": " + e.what());
  }
  if (int(dots.size()) != n_dots)
    throw std::runtime_error(what + ": found " + std::to_string(dots.size()) + " dots, the plate has " +
                             std::to_string(n_dots) + " (the whole plate must be in view)");
  std::vector<Eigen::Vector2d> pu;
  Eigen::Vector2d mean(0, 0);
  for (const auto& b : dots) {
    pu.push_back(undistort_pixel(camera, b.p_image_px));
    mean += pu.back();
  }
  mean /= double(pu.size());
  size_t c0 = 0;
  for (size_t i = 0; i < pu.size(); ++i)
    if ((pu[i] - mean).norm() < (pu[c0] - mean).norm()) c0 = i;
  // The four neighbours of the centre dot; +x nearest image +u, +y nearest image -v.
  std::vector<std::pair<double, size_t>> nb;
  for (size_t i = 0; i < pu.size(); ++i)
    if (i != c0) nb.emplace_back((pu[i] - pu[c0]).norm(), i);
  std::sort(nb.begin(), nb.end());
  Eigen::Vector2d ax(0, 0), ay(0, 0);
  double best_x = -2, best_y = -2;
  for (size_t k = 0; k < 4 && k < nb.size(); ++k) {
    const Eigen::Vector2d d = pu[nb[k].second] - pu[c0];
    const double cx = d.normalized().x(), cy = -d.normalized().y();
    if (cx > best_x) {
      best_x = cx;
      ax = d;
    }
    if (cy > best_y) {
      best_y = cy;
      ay = d;
    }
  }
  Eigen::Matrix2d A;
  A.col(0) = ax;
  A.col(1) = ay;
  if (std::abs(A.determinant()) < 1e-6 * ax.squaredNorm())
    throw std::runtime_error(what + ": cannot find the grid directions");
  const Eigen::Matrix2d Ainv = A.inverse();
  const int hc = (plate.cols - 1) / 2, hr = (plate.rows - 1) / 2;
  std::vector<Eigen::Vector2d> out(size_t(n_dots), Eigen::Vector2d(-1, -1));
  std::vector<char> taken(size_t(n_dots), 0);
  for (size_t i = 0; i < pu.size(); ++i) {
    // With the distortion removed the grid is affine in pixels: rounding the index is exact.
    const Eigen::Vector2d k = Ainv * (pu[i] - pu[c0]);
    const long ki = std::lround(k.x()), kj = std::lround(k.y());
    if (std::abs(k.x() - double(ki)) > 0.25 || std::abs(k.y() - double(kj)) > 0.25 || std::abs(ki) > hc ||
        std::abs(kj) > hr)
      throw std::runtime_error(what + ": a dot is off the grid");
    const size_t slot = size_t((kj + hr) * plate.cols + (ki + hc));
    if (taken[slot]) throw std::runtime_error(what + ": two dots on one grid node");
    taken[slot] = 1;
    out[slot] = dots[i].p_image_px;
  }
  return out;
}

namespace {

// 1. Plate: the dot centroids averaged over the plate frames, in grid order (distorted pixels).
std::vector<Eigen::Vector2d> mean_plate_dots(const CameraCalibration& camera, const PlateSpec& plate,
                                             const std::vector<cv::Mat>& plate_images, const DetectorConfig& detector) {
  if (plate_images.empty()) throw std::runtime_error("no plate image");
  std::vector<Eigen::Vector2d> raw(size_t(plate.cols * plate.rows), Eigen::Vector2d::Zero());
  for (size_t f = 0; f < plate_images.size(); ++f) {
    const auto one = index_plate(camera, plate, plate_images[f], detector, "plate image " + std::to_string(f));
    for (size_t i = 0; i < raw.size(); ++i) raw[i] += one[i] / double(plate_images.size());
  }
  return raw;
}

// The plate's dots against its nominal grid (mm, origin the centre dot), with the undistorted
// dots of the last plane_fit().
struct PlateFit {
  const std::vector<Eigen::Vector2d>& raw;  // mean distorted dots, grid order
  int n_dots;
  Eigen::MatrixXd Y;                        // nominal grid, one row per dot
  std::vector<Eigen::Vector2d> grid, und;

  PlateFit(const PlateSpec& plate, const std::vector<Eigen::Vector2d>& raw_dots)
      : raw(raw_dots), n_dots(plate.cols * plate.rows), Y(n_dots, 2), grid(size_t(n_dots)), und(size_t(n_dots)) {
    const int hc = (plate.cols - 1) / 2, hr = (plate.rows - 1) / 2;
    for (int slot = 0; slot < n_dots; ++slot)
      Y.row(slot) << double(slot % plate.cols - hc) * plate.pitch_mm, double(slot / plate.cols - hr) * plate.pitch_mm;
    for (int i = 0; i < n_dots; ++i) grid[size_t(i)] = Y.row(i).transpose();
  }

  // The plane map from the undistorted dots to the nominal grid: a homography (the affine map
  // of eq. 11 when the camera is not tilted), and its best affine approximation for the 2x3
  // pixel_to_stage key. Returns the homography's residuals, all x then all y, mm.
  Eigen::VectorXd plane_fit(const CameraCalibration& cam, Eigen::Matrix3d& Hout) {
    for (size_t i = 0; i < raw.size(); ++i) und[i] = undistort_pixel(cam, raw[i]);
    Hout = fit_homography(und, grid);
    Eigen::VectorXd r(2 * n_dots);
    for (int i = 0; i < n_dots; ++i) {
      const Eigen::Vector3d q = Hout * Eigen::Vector3d(und[size_t(i)].x(), und[size_t(i)].y(), 1);
      r(i) = q.x() / q.z() - grid[size_t(i)].x();
      r(i + n_dots) = q.y() / q.z() - grid[size_t(i)].y();
    }
    return r;
  }

  // Residuals of the best affine map (eq. 11), for the distortion refinement.
  Eigen::VectorXd affine_residual(const CameraCalibration& cam) const {
    Eigen::MatrixXd Xc(n_dots, 3);
    for (int i = 0; i < n_dots; ++i) {
      const Eigen::Vector2d q = undistort_pixel(cam, raw[size_t(i)]);
      Xc.row(i) << q.x(), q.y(), 1;
    }
    const Eigen::MatrixXd Mt = Xc.colPivHouseholderQr().solve(Y);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>((Xc * Mt - Y).eval().data(), 2 * n_dots));
  }

  // Gauss-Newton on k1, k2, p1, p2 with the affine map solved linearly inside (variable
  // projection), numeric Jacobian. (Refining against the homography instead lets its two tilt
  // terms trade off against the distortion: 1.7 um instead of 0.4 um worst pose error on the
  // synthetic scene.)
  CameraCalibration refine_distortion(const CameraCalibration& camera) const {
    CameraCalibration cam = camera;
    const double h[4] = {1e-6, 1e-6, 1e-7, 1e-7};
    Eigen::VectorXd ra = affine_residual(cam);
    for (int it = 0; it < 15; ++it) {
      Eigen::MatrixXd J(ra.size(), 4);
      for (int k = 0; k < 4; ++k) {
        CameraCalibration c2 = cam;
        c2.dist[size_t(k)] += h[k];
        J.col(k) = (affine_residual(c2) - ra) / h[k];
      }
      const Eigen::Vector4d step = J.colPivHouseholderQr().solve(-ra);
      for (int k = 0; k < 4; ++k) cam.dist[size_t(k)] += step[k];
      const double before = ra.squaredNorm();
      ra = affine_residual(cam);
      if (std::abs(before - ra.squaredNorm()) < 1e-12 * before) break;
    }
    return cam;
  }
};

// The plate's maps into res.stage (pixel_to_stage, homography, residuals) and, with the
// refinement, the refined camera into res.camera; the homography is fitted after the
// refinement, on the refined camera.
void fit_plate_maps(StageCalibrationResult& res, const PlateSpec& plate, const std::vector<Eigen::Vector2d>& raw,
                    bool refine_distortion) {
  PlateFit fit(plate, raw);
  const int n_dots = fit.n_dots;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  Eigen::VectorXd r = fit.plane_fit(res.camera, H);
  res.plate_residual_rms_before_mm = std::sqrt(r.squaredNorm() / double(n_dots));
  if (refine_distortion) {
    res.camera = fit.refine_distortion(res.camera);
    r = fit.plane_fit(res.camera, H);
  }
  Eigen::MatrixXd X(n_dots, 3);
  for (int i = 0; i < n_dots; ++i) X.row(i) << fit.und[size_t(i)].x(), fit.und[size_t(i)].y(), 1;
  StageCalibration& st = res.stage;
  st.pixel_to_stage = X.colPivHouseholderQr().solve(fit.Y).transpose();
  st.homography = H;
  st.has_homography = true;
  double ss = 0;
  for (long i = 0; i < n_dots; ++i) {
    const double e = std::hypot(r[i], r[i + n_dots]);
    res.plate_residual_mm.push_back(e);
    res.plate_residual_max_mm = std::max(res.plate_residual_max_mm, e);
    ss += e * e;
  }
  st.plate_residual_rms_mm = std::sqrt(ss / double(n_dots));
  st.plate_dots = n_dots;
  st.reference = "dot plate " + std::to_string(plate.cols) + "x" + std::to_string(plate.rows) + " pitch " +
                 std::to_string(plate.pitch_mm) + " mm: origin its centre dot, +x its rows";
}

// The three markers of home frame f in the stage frame, in the order of home frame 0 (`first`,
// set by frame 0 from the canonical order).
std::vector<Eigen::Vector2d> home_markers(const cv::Mat& frame, size_t f, const StageCalibrationResult& res,
                                          const DetectorConfig& detector, std::vector<Eigen::Vector2d>& first) {
  std::vector<Blob> b;
  try {
    b = detect_all(frame, detector, 8);
  } catch (const std::exception& e) {
    throw std::runtime_error("home frame " + std::to_string(f) + ": " + e.what());
  }
  if (b.size() != 3)
    throw std::runtime_error("home frame " + std::to_string(f) + ": found " + std::to_string(b.size()) +
                             " marker-like blobs, need exactly 3");
  std::vector<Eigen::Vector2d> p;
  for (const auto& x : b) p.push_back(pixel_to_stage(res.stage, undistort_pixel(res.camera, x.p_image_px)));
  std::vector<int> order{0, 1, 2};
  if (f == 0) {
    order = canonical_marker_order(p);
    for (size_t k = 0; k < 3; ++k) first[k] = p[size_t(order[k])];
  } else {
    // Every home frame sees the LEDs where the first did (to the noise, ~1 um): each marker is
    // the blob nearest its place there. On a plate with equal sides the canonical order is
    // decided by noise and may differ between frames; averaging across orders would mix LEDs.
    for (size_t k = 0; k < 3; ++k) {
      size_t best = 0;
      for (size_t i = 1; i < 3; ++i)
        if ((p[i] - first[k]).norm() < (p[best] - first[k]).norm()) best = i;
      order[k] = int(best);
    }
    if (order[0] == order[1] || order[0] == order[2] || order[1] == order[2])
      throw std::runtime_error("home frame " + std::to_string(f) + ": the LEDs are not where home frame 0 saw them");
  }
  return {p[size_t(order[0])], p[size_t(order[1])], p[size_t(order[2])]};
}

// 2. Layout from the home frames. They are frames of one static scene, so when the gain is not
// given they measure it too (photon transfer): the centroid's weights need it.
void fit_marker_layout(StageCalibrationResult& res, const std::vector<cv::Mat>& home_frames,
                       DetectorConfig& detector, double phi_min_deg, double phi_max_deg) {
  if (home_frames.empty()) throw std::runtime_error("no home frames: the layout needs at least one");
  if (detector.gain_e_per_dn <= 0 && home_frames.size() >= 2) {
    res.gain = estimate_gain_photon_transfer(home_frames, detector.sensor_bits);
    if (res.gain.ok) {
      detector.gain_e_per_dn = res.gain.gain_e_per_dn;
      res.camera.gain_e_per_dn = res.gain.gain_e_per_dn;
    }
  }
  std::vector<Eigen::Vector2d> acc(3, Eigen::Vector2d::Zero()), first(3, Eigen::Vector2d::Zero());
  for (size_t f = 0; f < home_frames.size(); ++f) {
    const std::vector<Eigen::Vector2d> p = home_markers(home_frames[f], f, res, detector, first);
    for (size_t k = 0; k < 3; ++k) acc[k] += p[k];
  }
  Eigen::Vector2d centre(0, 0);
  for (auto& a : acc) {
    a /= double(home_frames.size());
    centre += a / 3.0;
  }
  StageCalibration& st = res.stage;
  st.marker_layout_mm.clear();
  for (const auto& a : acc) st.marker_layout_mm.push_back(a - centre);
  st.layout_frames = int(home_frames.size());
  st.phi_min_deg = phi_min_deg;
  st.phi_max_deg = phi_max_deg;
  res.home_mm = centre;
}

// 3. Check frames: the layout must fit rigidly everywhere.
void check_rigid_fit(StageCalibrationResult& res, const std::vector<cv::Mat>& check_frames,
                     const DetectorConfig& detector) {
  VisionModel model{res.camera, res.stage, MeasureConfig{}};
  model.config.detector = detector;
  MeasureState state;
  double ss2 = 0;
  for (size_t f = 0; f < check_frames.size(); ++f) {
    const Measurement m = measure_frame(check_frames[f], model, state);
    if (m.status != MeasureStatus::ok)
      throw std::runtime_error("check frame " + std::to_string(f) + ": " + m.status_text());
    res.check_residual_rms_mm.push_back(m.residual_rms_mm);
    ss2 += m.residual_rms_mm * m.residual_rms_mm;
  }
  res.stage.layout_residual_rms_mm = check_frames.empty() ? 0 : std::sqrt(ss2 / double(check_frames.size()));
}

}  // namespace

StageCalibrationResult calibrate_stage(const CameraCalibration& camera, const PlateSpec& plate,
                                       const std::vector<cv::Mat>& plate_images,
                                       const std::vector<cv::Mat>& home_frames,
                                       const std::vector<cv::Mat>& check_frames,
                                       DetectorConfig detector, bool refine_distortion,
                                       double phi_min_deg, double phi_max_deg) {
  StageCalibrationResult res;
  res.camera = camera;
  if (detector.sensor_bits == 0) detector.sensor_bits = camera.sensor_bits;
  std::string why;
  if (phi_range_fault(phi_min_deg, phi_max_deg, why) >= 0) throw std::runtime_error("rotation range: " + why);
  const std::vector<Eigen::Vector2d> raw = mean_plate_dots(camera, plate, plate_images, detector);
  fit_plate_maps(res, plate, raw, refine_distortion);
  fit_marker_layout(res, home_frames, detector, phi_min_deg, phi_max_deg);
  check_rigid_fit(res, check_frames, detector);
  return res;
}

}  // namespace rrr::vision
