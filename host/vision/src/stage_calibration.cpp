// The stage calibration's map (stage_calibration.hpp): undistorted pixels to the stage frame,
// its scale, and the homography fit that calibration.cpp and the synthetic camera's truth use.
// Its file I/O is in calibration_file.cpp.
#include "rrr/vision/stage_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace rrr::vision {

double mm_per_px(const StageCalibration& stage) {
  return std::sqrt(std::abs(stage.pixel_to_stage.leftCols<2>().determinant()));
}

Eigen::Vector2d pixel_to_stage(const StageCalibration& stage, const Eigen::Vector2d& p) {
  if (stage.has_homography) {
    const Eigen::Vector3d q = stage.homography * Eigen::Vector3d(p.x(), p.y(), 1);
    return {q.x() / q.z(), q.y() / q.z()};
  }
  return stage.pixel_to_stage * Eigen::Vector3d(p.x(), p.y(), 1);
}

int phi_range_fault(double lo, double hi, std::string& why) {
  // The layout is read at home (phi 0), so the range holds 0; phi is reported in (-180, 180]
  // deg, and a range past that would wrap onto itself.
  auto show = [](double v) {
    std::ostringstream o;
    o.precision(17);
    o << v;
    return o.str();
  };
  if (!(std::isfinite(lo) && lo >= -180 && lo <= 0)) {
    why = "the minimum must lie in [-180, 0] deg (the range holds home, 0), is " + show(lo);
    return 0;
  }
  if (!(std::isfinite(hi) && hi >= 0 && hi <= 180)) {
    why = "the maximum must lie in [0, 180] deg (the range holds home, 0), is " + show(hi);
    return 1;
  }
  why.clear();
  return -1;
}

Eigen::Matrix3d fit_homography(const std::vector<Eigen::Vector2d>& pu, const std::vector<Eigen::Vector2d>& ps) {
  const size_t n = pu.size();
  if (n < 4 || ps.size() != n) throw std::invalid_argument("fit_homography needs n >= 4 pairs");
  // Normalise both sides (centroid, RMS scale) for conditioning.
  auto norm = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d c(0, 0);
    for (const auto& q : p) c += q;
    c /= double(p.size());
    double r = 0;
    for (const auto& q : p) r += (q - c).squaredNorm();
    const double s = std::sqrt(2.0 * double(p.size()) / std::max(r, 1e-30));
    Eigen::Matrix3d T;
    T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return T;
  };
  const Eigen::Matrix3d Tu = norm(pu), Ts = norm(ps);
  Eigen::MatrixXd A(2 * long(n), 8);
  Eigen::VectorXd b(2 * long(n));
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d u = Tu * Eigen::Vector3d(pu[i].x(), pu[i].y(), 1);
    const Eigen::Vector3d x = Ts * Eigen::Vector3d(ps[i].x(), ps[i].y(), 1);
    const long r = 2 * long(i);
    A.row(r) << u.x(), u.y(), 1, 0, 0, 0, -x.x() * u.x(), -x.x() * u.y();
    A.row(r + 1) << 0, 0, 0, u.x(), u.y(), 1, -x.y() * u.x(), -x.y() * u.y();
    b(r) = x.x();
    b(r + 1) = x.y();
  }
  const Eigen::VectorXd h = A.colPivHouseholderQr().solve(b);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1;
  Eigen::Matrix3d H = Ts.inverse() * Hn * Tu;
  return H / H(2, 2);
}

}  // namespace rrr::vision
