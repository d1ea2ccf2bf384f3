#include "independent_frames.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace rrr::vision::testing {

IndependentSensor at_bit_depth(IndependentSensor s, int bits) {
  const double scale = std::ldexp(1.0, bits - s.bit_depth);
  s.gain_e_per_dn /= scale;
  s.black_level_dn *= scale;
  s.bit_depth = bits;
  return s;
}

namespace {

// Fraction of a unit Gaussian's mass (centre c, sigma) over the pixel [k - 0.5, k + 0.5).
double pixel_mass(int k, double c, double sigma) {
  const double a = 1.0 / (std::sqrt(2.0) * sigma);
  return 0.5 * (std::erf((k + 0.5 - c) * a) - std::erf((k - 0.5 - c) * a));
}

template <typename T>
void fill(cv::Mat& f, const IndependentSensor& s, const std::vector<Eigen::Vector2d>& centres, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 1);
  std::normal_distribution<double> read(0.0, s.read_noise_e);
  const double fs = std::ldexp(1.0, s.bit_depth) - 1;
  // The expected electrons: background everywhere, each LED over +-6 sigma.
  cv::Mat e(f.rows, f.cols, CV_64F, cv::Scalar(s.background_e));
  const int r = static_cast<int>(std::ceil(6 * s.led_sigma_px));
  for (const Eigen::Vector2d& c : centres) {
    const int cx = static_cast<int>(std::lround(c.x())), cy = static_cast<int>(std::lround(c.y()));
    for (int y = std::max(0, cy - r); y <= std::min(f.rows - 1, cy + r); ++y) {
      const double my = pixel_mass(y, c.y(), s.led_sigma_px);
      for (int x = std::max(0, cx - r); x <= std::min(f.cols - 1, cx + r); ++x)
        e.at<double>(y, x) += s.led_flux_e * my * pixel_mass(x, c.x(), s.led_sigma_px);
    }
  }
  for (int y = 0; y < f.rows; ++y) {
    const double* ey = e.ptr<double>(y);
    T* out = f.ptr<T>(y);
    for (int x = 0; x < f.cols; ++x) {
      const double electrons = double(std::poisson_distribution<long>(ey[x])(rng)) + read(rng);
      const double dn = std::round(electrons / s.gain_e_per_dn + s.black_level_dn);
      out[x] = static_cast<T>(std::clamp(dn, 0.0, fs));
    }
  }
}

}  // namespace

cv::Mat independent_frame(const IndependentSensor& s, const std::vector<Eigen::Vector2d>& centres_px, int cols,
                          int rows, std::uint64_t seed) {
  cv::Mat f(rows, cols, s.bit_depth == 8 ? CV_8U : CV_16U);
  if (s.bit_depth == 8)
    fill<std::uint8_t>(f, s, centres_px, seed);
  else
    fill<std::uint16_t>(f, s, centres_px, seed);
  return f;
}

}  // namespace rrr::vision::testing
