#include "rrr/vision/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace rrr::vision {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Counter-based noise: every pixel draws from its own stream keyed by (seed, stream, index), so
// a sub-window reproduces the full frame exactly and rendering order does not matter.
struct PixelRng {
  std::uint64_t s;
  PixelRng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index)
      : s(seed * 0x9E3779B97F4A7C15ull ^ (stream * 0xD1B54A32D192ED03ull) ^
          (index * 0xC2B2AE3D27D4EB4Full)) {
    next();
  }
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }
  double normal() {
    const double a = uniform(), b = uniform();
    return std::sqrt(-2.0 * std::log(a)) * std::cos(2 * kPi * b);
  }
  // Exact inversion below 20 e- (the mean's cost); above, the normal with the same variance.
  double poisson(double lambda) {
    if (lambda <= 0) return 0;
    if (lambda < 20) {
      const double u = uniform();
      double p = std::exp(-lambda), F = p;
      int k = 0;
      while (u > F && k < 200) {
        ++k;
        p *= lambda / k;
        F += p;
      }
      return k;
    }
    return std::max(0.0, std::round(lambda + std::sqrt(lambda) * normal()));
  }
};

Eigen::Matrix3d R_cam_stage(const CameraMount& m) {
  const double c = std::cos(m.yaw_rad), s = std::sin(m.yaw_rad);
  Eigen::Matrix3d R0;
  R0 << c, s, 0,   // camera x in stage coordinates
      s, -c, 0,    // camera y (image down)
      0, 0, -1;    // optical axis, looking down
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(m.tilt_x_rad, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(m.tilt_y_rad, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  return tilt * R0;
}

Eigen::Vector3d to_camera(const RenderConfig& cfg, const Eigen::Vector2d& p_stage_mm) {
  const Eigen::Vector3d C(cfg.mount.x_mm, cfg.mount.y_mm, cfg.mount.height_mm);
  return R_cam_stage(cfg.mount) * (Eigen::Vector3d(p_stage_mm.x(), p_stage_mm.y(), 0) - C);
}

cv::Rect full_or(const RenderConfig& cfg, const cv::Rect& roi) {
  const cv::Rect full(0, 0, cfg.camera.image_width, cfg.camera.image_height);
  if (roi.area() == 0) return full;
  if ((roi & full) != roi) throw std::invalid_argument("render roi outside the frame");
  return roi;
}

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Adds a pixel-integrated isotropic Gaussian (total `flux`) centred at (u, v) into E (CV_64F,
// covering `roi`). Separable: each pixel gets flux * (Phi difference in u) * (in v).
void add_gaussian_spot(cv::Mat& E, const cv::Rect& roi, double u, double v, double sigma,
                       double flux) {
  const int r = static_cast<int>(std::ceil(7 * sigma)) + 1;
  const int u0 = std::max(roi.x, static_cast<int>(std::floor(u)) - r);
  const int u1 = std::min(roi.x + roi.width - 1, static_cast<int>(std::floor(u)) + r);
  const int v0 = std::max(roi.y, static_cast<int>(std::floor(v)) - r);
  const int v1 = std::min(roi.y + roi.height - 1, static_cast<int>(std::floor(v)) + r);
  if (u0 > u1 || v0 > v1) return;
  std::vector<double> gu(static_cast<size_t>(u1 - u0 + 1)), gv(static_cast<size_t>(v1 - v0 + 1));
  for (int i = u0; i <= u1; ++i)
    gu[static_cast<size_t>(i - u0)] = Phi((i + 0.5 - u) / sigma) - Phi((i - 0.5 - u) / sigma);
  for (int j = v0; j <= v1; ++j)
    gv[static_cast<size_t>(j - v0)] = Phi((j + 0.5 - v) / sigma) - Phi((j - 0.5 - v) / sigma);
  for (int j = v0; j <= v1; ++j) {
    double* row = E.ptr<double>(j - roi.y);
    const double fv = flux * gv[static_cast<size_t>(j - v0)];
    for (int i = u0; i <= u1; ++i) row[i - roi.x] += fv * gu[static_cast<size_t>(i - u0)];
  }
}

// Elongated Gaussian, sampled 4 x 4 per pixel (strays need no exact integral).
void add_stray(cv::Mat& E, const cv::Rect& roi, const StrayBlob& s) {
  const double smax = std::max(s.sigma_major_px, s.sigma_minor_px);
  const int r = static_cast<int>(std::ceil(5 * smax)) + 1;
  const int u0 = std::max(roi.x, static_cast<int>(s.u_px) - r);
  const int u1 = std::min(roi.x + roi.width - 1, static_cast<int>(s.u_px) + r);
  const int v0 = std::max(roi.y, static_cast<int>(s.v_px) - r);
  const int v1 = std::min(roi.y + roi.height - 1, static_cast<int>(s.v_px) + r);
  const double c = std::cos(s.angle_rad), sn = std::sin(s.angle_rad);
  const double norm = s.flux_e / (2 * kPi * s.sigma_major_px * s.sigma_minor_px) / 16.0;
  for (int j = v0; j <= v1; ++j) {
    double* row = E.ptr<double>(j - roi.y);
    for (int i = u0; i <= u1; ++i) {
      double acc = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          const double du = i - 0.375 + 0.25 * a - s.u_px, dv = j - 0.375 + 0.25 * b - s.v_px;
          const double p = (c * du + sn * dv) / s.sigma_major_px;
          const double q = (-sn * du + c * dv) / s.sigma_minor_px;
          acc += std::exp(-0.5 * (p * p + q * q));
        }
      row[i - roi.x] += norm * acc;
    }
  }
}

void apply_vignetting(const RenderConfig& cfg, cv::Mat& E, const cv::Rect& roi) {
  if (cfg.scene.vignetting <= 0) return;
  for (int j = 0; j < roi.height; ++j) {
    double* row = E.ptr<double>(j);
    for (int i = 0; i < roi.width; ++i) {
      const double x = (roi.x + i - cfg.camera.cx_px) / cfg.camera.fx_px;
      const double y = (roi.y + j - cfg.camera.cy_px) / cfg.camera.fy_px;
      const double cos2 = 1.0 / (1.0 + x * x + y * y);
      row[i] *= 1.0 - cfg.scene.vignetting * (1.0 - cos2 * cos2);
    }
  }
}

// Electrons -> output counts: shot noise, full well, read noise, gain, offset, quantisation.
cv::Mat apply_sensor(const RenderConfig& cfg, const cv::Mat& E, const cv::Rect& roi,
                     std::uint64_t seed, std::uint64_t stream) {
  const SensorModel& s = cfg.sensor;
  if (s.bit_depth != 8 && s.bit_depth != 10 && s.bit_depth != 12 && s.bit_depth != 14 && s.bit_depth != 16)
    throw std::invalid_argument("sensor bit_depth must be 8, 10, 12, 14 or 16");
  const double max_dn = std::ldexp(1.0, s.bit_depth) - 1;  // right-aligned in CV_16U above 8
  cv::Mat out(roi.height, roi.width, s.bit_depth == 8 ? CV_8U : CV_16U);
  const std::uint64_t W = static_cast<std::uint64_t>(cfg.camera.image_width);
  for (int j = 0; j < roi.height; ++j) {
    const double* e = E.ptr<double>(j);
    for (int i = 0; i < roi.width; ++i) {
      PixelRng rng(seed, stream,
                   static_cast<std::uint64_t>(roi.y + j) * W + static_cast<std::uint64_t>(roi.x + i));
      double electrons = std::min(rng.poisson(e[i]), s.full_well_e);
      electrons += s.read_noise_e * rng.normal();
      const double dn = std::clamp(std::round(electrons / s.gain_e_per_dn + s.black_level_dn), 0.0, max_dn);
      if (s.bit_depth == 8)
        out.at<std::uint8_t>(j, i) = static_cast<std::uint8_t>(dn);
      else
        out.at<std::uint16_t>(j, i) = static_cast<std::uint16_t>(dn);
    }
  }
  return out;
}

}  // namespace

RenderConfig default_render_config() {
  RenderConfig cfg;
  const double f_mm = 16.0, pixel_mm = 5.5e-3;
  cfg.camera.image_width = cfg.camera.image_height = 2048;
  cfg.camera.fx_px = cfg.camera.fy_px = f_mm / pixel_mm;
  cfg.camera.cx_px = 1027.3;
  cfg.camera.cy_px = 1019.6;
  cfg.camera.dist = {-0.05, 0.01, 2e-4, -1e-4, 0.0};
  cfg.camera.avg_reprojection_error_px = 0;
  // 21-28-35 mm right triangle (sides 3-4-5 x 7), centroid at the origin, in canonical order
  // (marker k opposite the k-th longest side: see canonical_marker_order).
  cfg.scene.marker_layout_mm = {{-28.0 / 3, -7.0}, {-28.0 / 3, 14.0}, {56.0 / 3, -7.0}};
  return cfg;
}

Eigen::Vector2d stage_to_image(const RenderConfig& cfg, const Eigen::Vector2d& p_stage_mm) {
  const Eigen::Vector3d pc = to_camera(cfg, p_stage_mm);
  return project_normalized(cfg.camera, {pc.x() / pc.z(), pc.y() / pc.z()});
}

std::vector<Eigen::Vector2d> marker_stage_truth(const RenderConfig& cfg, const Pose& X) {
  std::vector<Eigen::Vector2d> out;
  const double c = std::cos(X.phi_rad), s = std::sin(X.phi_rad);
  for (const auto& l : cfg.scene.marker_layout_mm)
    out.emplace_back(X.x_mm + c * l.x() - s * l.y(), X.y_mm + s * l.x() + c * l.y());
  return out;
}

std::vector<Eigen::Vector2d> marker_image_truth(const RenderConfig& cfg, const Pose& X) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : marker_stage_truth(cfg, X)) out.push_back(stage_to_image(cfg, p));
  return out;
}

double led_sigma_px(const RenderConfig& cfg) {
  const double s = cfg.scene.led_sigma_mm * cfg.camera.fx_px / cfg.mount.height_mm;
  return std::sqrt(s * s + cfg.scene.blur_sigma_px * cfg.scene.blur_sigma_px);
}

cv::Mat expected_electrons(const RenderConfig& cfg, const Pose& X, const cv::Rect& roi_in) {
  const cv::Rect roi = full_or(cfg, roi_in);
  cv::Mat E(roi.height, roi.width, CV_64F, cv::Scalar(cfg.scene.background_e));
  const auto img = marker_image_truth(cfg, X);
  const double sigma = led_sigma_px(cfg);
  for (size_t k = 0; k < img.size(); ++k) {
    const auto& h = cfg.scene.hidden_markers;
    if (std::find(h.begin(), h.end(), static_cast<int>(k)) != h.end()) continue;
    add_gaussian_spot(E, roi, img[k].x(), img[k].y(), sigma, cfg.scene.led_flux_e);
  }
  for (const auto& s : cfg.scene.strays) add_stray(E, roi, s);
  apply_vignetting(cfg, E, roi);
  return E;
}

cv::Mat render_frame(const RenderConfig& cfg, const Pose& X, std::uint64_t seed, const cv::Rect& roi_in) {
  const cv::Rect roi = full_or(cfg, roi_in);
  return apply_sensor(cfg, expected_electrons(cfg, X, roi), roi, seed, 1);
}

double centroid_crb_px(const RenderConfig& cfg, const Pose& X, int marker) {
  const Eigen::Vector2d c = marker_image_truth(cfg, X).at(static_cast<size_t>(marker));
  const double sigma = led_sigma_px(cfg);
  const int r = static_cast<int>(std::ceil(7 * sigma)) + 1;
  const cv::Rect roi(static_cast<int>(c.x()) - r, static_cast<int>(c.y()) - r, 2 * r + 1, 2 * r + 1);
  const cv::Mat E = expected_electrons(cfg, X, roi);
  const double g = cfg.sensor.gain_e_per_dn;
  const double add_var = cfg.sensor.read_noise_e * cfg.sensor.read_noise_e + g * g / 12.0;
  double fisher = 0;
  for (int j = 0; j < roi.height; ++j)
    for (int i = 0; i < roi.width; ++i) {
      const double uu = roi.x + i - c.x(), vv = roi.y + j - c.y();
      const double gv = Phi((vv + 0.5) / sigma) - Phi((vv - 0.5) / sigma);
      const double dgu = -(std::exp(-0.5 * std::pow((uu + 0.5) / sigma, 2)) -
                           std::exp(-0.5 * std::pow((uu - 0.5) / sigma, 2))) /
                         (sigma * std::sqrt(2 * kPi));
      const double dmu = cfg.scene.led_flux_e * dgu * gv;  // d mu / d u0
      fisher += dmu * dmu / (E.at<double>(j, i) + add_var);
    }
  return 1.0 / std::sqrt(fisher);
}

CameraCalibration true_camera_calibration(const RenderConfig& cfg) {
  CameraCalibration cam = cfg.camera;
  cam.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  // Only a depth narrower than its container needs saying (0: the image's, 8 or 16 bits).
  cam.sensor_bits = cfg.sensor.bit_depth == 8 || cfg.sensor.bit_depth == 16 ? 0 : cfg.sensor.bit_depth;
  return cam;
}

StageCalibration true_stage_calibration(const RenderConfig& cfg) {
  // Undistorted pixel -> ray -> marker plane. Affine (and a similarity for fx = fy) when the
  // camera is not tilted; with tilt pixel_to_stage is the tangent map at the principal point
  // and the homography is exact.
  const Eigen::Matrix3d Rt = R_cam_stage(cfg.mount).transpose();
  const Eigen::Vector3d C(cfg.mount.x_mm, cfg.mount.y_mm, cfg.mount.height_mm);
  auto plane = [&](double u, double v) {
    const Eigen::Vector3d d = Rt * Eigen::Vector3d((u - cfg.camera.cx_px) / cfg.camera.fx_px,
                                                   (v - cfg.camera.cy_px) / cfg.camera.fy_px, 1);
    const Eigen::Vector3d p = C - (C.z() / d.z()) * d;
    return Eigen::Vector2d(p.x(), p.y());
  };
  const double u = cfg.camera.cx_px, v = cfg.camera.cy_px;
  const Eigen::Vector2d p0 = plane(u, v), pu = plane(u + 1, v) - p0, pv = plane(u, v + 1) - p0;
  StageCalibration st;
  st.pixel_to_stage.col(0) = pu;
  st.pixel_to_stage.col(1) = pv;
  st.pixel_to_stage.col(2) = p0 - pu * u - pv * v;
  // Exact with tilt too: the plane homography through the corners and centre of the frame.
  std::vector<Eigen::Vector2d> q_px, q_mm;
  for (double a : {0.0, 0.5, 1.0})
    for (double b : {0.0, 0.5, 1.0}) {
      q_px.emplace_back(a * cfg.camera.image_width, b * cfg.camera.image_height);
      q_mm.push_back(plane(q_px.back().x(), q_px.back().y()));
    }
  st.homography = fit_homography(q_px, q_mm);
  st.has_homography = true;
  st.marker_layout_mm = cfg.scene.marker_layout_mm;
  st.reference = "synthetic camera: exact";
  return st;
}

cv::Mat render_chessboard(const RenderConfig& cfg, int cols, int rows, double square_mm,
                          const BoardPose& pose, std::uint64_t seed) {
  const int W = cfg.camera.image_width, H = cfg.camera.image_height;
  Eigen::Matrix3d Hb;  // board (X, Y, 1) -> normalized ray
  Hb.col(0) = pose.R_cam_board.col(0);
  Hb.col(1) = pose.R_cam_board.col(1);
  Hb.col(2) = pose.t_cam_board_mm;
  const Eigen::Matrix3d Hinv = Hb.inverse();
  // The board: (cols + 1) x (rows + 1) squares with inner corner (0, 0) at the origin, plus
  // one square of white margin; outside it the dark stage.
  const double x_lo = -2 * square_mm, x_hi = (cols + 1) * square_mm;
  const double y_lo = -2 * square_mm, y_hi = (rows + 1) * square_mm;
  const double white = 0.8 * cfg.sensor.full_well_e, black = 0.08 * cfg.sensor.full_well_e;
  const double dark = cfg.scene.background_e;
  // Rays of every pixel: exact on an 8 px lattice, bilinear between (the lens map is smooth:
  // the interpolation error is below 1e-3 px, far under the corner detector's).
  constexpr int kStep = 8;
  const int gw = W / kStep + 2, gh = H / kStep + 2;
  std::vector<Eigen::Vector2d> lattice(size_t(gw) * size_t(gh));
  for (int b = 0; b < gh; ++b)
    for (int a = 0; a < gw; ++a)
      lattice[size_t(b) * size_t(gw) + size_t(a)] = normalize_pixel(cfg.camera, {double(a * kStep), double(b * kStep)});
  cv::Mat E(H, W, CV_64F);
  for (int j = 0; j < H; ++j) {
    double* row = E.ptr<double>(j);
    const int b = j / kStep;
    const double fb = double(j - b * kStep) / kStep;
    for (int i = 0; i < W; ++i) {
      const int a = i / kStep;
      const double fa = double(i - a * kStep) / kStep;
      const auto& p00 = lattice[size_t(b) * size_t(gw) + size_t(a)];
      const auto& p10 = lattice[size_t(b) * size_t(gw) + size_t(a + 1)];
      const auto& p01 = lattice[size_t(b + 1) * size_t(gw) + size_t(a)];
      const auto& p11 = lattice[size_t(b + 1) * size_t(gw) + size_t(a + 1)];
      const Eigen::Vector2d xn = (1 - fb) * ((1 - fa) * p00 + fa * p10) + fb * ((1 - fa) * p01 + fa * p11);
      double acc = 0;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const Eigen::Vector3d r(xn.x() + (a - 1) / (3 * cfg.camera.fx_px),
                                  xn.y() + (b - 1) / (3 * cfg.camera.fy_px), 1);
          const Eigen::Vector3d q = Hinv * r;
          const double X = q.x() / q.z(), Y = q.y() / q.z();
          double val = dark;
          if (q.z() > 0 && X > x_lo && X < x_hi && Y > y_lo && Y < y_hi) {
            const long ix = static_cast<long>(std::floor(X / square_mm));
            const long iy = static_cast<long>(std::floor(Y / square_mm));
            const bool inner = X > -square_mm && X < cols * square_mm && Y > -square_mm &&
                               Y < rows * square_mm;
            val = (inner && ((ix + iy) % 2 == 0)) ? black : white;
          }
          acc += val;
        }
      row[i] = acc / 9.0;
    }
  }
  if (cfg.scene.blur_sigma_px > 0) cv::GaussianBlur(E, E, cv::Size(0, 0), cfg.scene.blur_sigma_px);
  apply_vignetting(cfg, E, cv::Rect(0, 0, W, H));
  return apply_sensor(cfg, E, cv::Rect(0, 0, W, H), seed, 2);
}

std::vector<BoardPose> chessboard_views(const RenderConfig& cfg, int cols, int rows,
                                        double square_mm, int count) {
  std::vector<BoardPose> views;
  const double bw = (cols - 1) * square_mm, bh = (rows - 1) * square_mm;
  // Distance that makes the board (with its margin) span about 60 % of the frame's width.
  const double z = cfg.camera.fx_px * (bw + 4 * square_mm) / (0.6 * cfg.camera.image_width);
  // Board centres on a 3 x 3 pattern over the frame (distortion is strongest in the corners,
  // where the markers at the corners of the test square sit), tilted up to 25 deg.
  const double half_w = 0.5 * cfg.camera.image_width / cfg.camera.fx_px * z;
  const double half_h = 0.5 * cfg.camera.image_height / cfg.camera.fy_px * z;
  for (int k = 0; k < count; ++k) {
    const int gx = k % 3 - 1, gy = (k / 3) % 3 - 1;
    const double ax = 0.42 * std::sin(2.4 * k + 0.3) - 0.15 * gy;
    const double ay = 0.42 * std::cos(1.9 * k + 0.1) + 0.15 * gx;
    const double az = 0.2 * std::sin(3.0 * k);
    BoardPose p;
    p.R_cam_board = (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()))
                        .toRotationMatrix();
    const Eigen::Vector3d centre(gx * 0.36 * half_w, gy * 0.45 * half_h, z);
    p.t_cam_board_mm = centre - p.R_cam_board * Eigen::Vector3d(bw / 2, bh / 2, 0);
    views.push_back(p);
  }
  return views;
}

std::vector<Eigen::Vector2d> dot_plate_points_mm(const DotPlate& plate) {
  std::vector<Eigen::Vector2d> pts;
  for (int j = 0; j < plate.rows; ++j)
    for (int i = 0; i < plate.cols; ++i)
      pts.emplace_back((i - (plate.cols - 1) / 2.0) * plate.pitch_mm,
                       (j - (plate.rows - 1) / 2.0) * plate.pitch_mm);
  return pts;
}

cv::Mat render_dot_plate(const RenderConfig& cfg, const DotPlate& plate, std::uint64_t seed) {
  const cv::Rect roi(0, 0, cfg.camera.image_width, cfg.camera.image_height);
  cv::Mat E(roi.height, roi.width, CV_64F, cv::Scalar(cfg.scene.background_e));
  const double s = plate.dot_sigma_mm * cfg.camera.fx_px / cfg.mount.height_mm;
  const double sigma = std::sqrt(s * s + cfg.scene.blur_sigma_px * cfg.scene.blur_sigma_px);
  for (const auto& p : dot_plate_points_mm(plate)) {
    const Eigen::Vector2d uv = stage_to_image(cfg, p);
    add_gaussian_spot(E, roi, uv.x(), uv.y(), sigma, plate.dot_flux_e);
  }
  apply_vignetting(cfg, E, roi);
  return apply_sensor(cfg, E, roi, seed, 3);
}

}  // namespace rrr::vision
