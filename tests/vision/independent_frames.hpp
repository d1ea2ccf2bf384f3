// Frames of the LED plate made without the project's renderer, for measuring the detector on
// pixels it was not written against: each LED a pixel-integrated circular Gaussian (erf over the
// pixel's square, sigma 2.5 px), photon noise drawn from the Poisson law, Gaussian read noise, a
// black level and the ADC's rounding and clipping. Only the LEDs' image positions come from the
// project (renderer.hpp's geometry), so the measurement's pose model still applies.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rrr::vision::testing {

struct IndependentSensor {
  int bit_depth = 8;            // 8 (CV_8U), 12 or 16 (CV_16U, right-aligned)
  double gain_e_per_dn = 40;    // electrons per count
  double read_noise_e = 12;
  double black_level_dn = 6;
  double background_e = 300;    // per pixel
  double led_flux_e = 2.5e5;    // per LED per exposure
  double led_sigma_px = 2.5;
};

// One sensor's frame of LEDs at `centres_px`, size cols x rows, noise from `seed`.
cv::Mat independent_frame(const IndependentSensor& s, const std::vector<Eigen::Vector2d>& centres_px, int cols,
                          int rows, std::uint64_t seed);

// The same sensor at another bit depth: gain scaled so that the same light fills the same
// fraction of full scale.
IndependentSensor at_bit_depth(IndependentSensor s, int bits);

}  // namespace rrr::vision::testing
