// The sensor's gain (electrons per count) measured from frames of a static scene by photon
// transfer (EMVA 1288's method): each pixel's temporal variance against its temporal mean is a
// line of slope 1 / gain, whatever the spot's shape, the lens or the pixels' response
// non-uniformity. An offline step (calibration): it allocates, and never runs per frame.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace rrr::vision {

struct GainEstimate {
  bool ok = false;
  double gain_e_per_dn = 0;           // 1 / slope of variance over mean
  double gain_rel_sigma = 0;          // 1-sigma of the gain, relative (from the fit)
  // Variance at zero mean, DN^2: read noise^2 / gain^2 + quantisation - black level / gain.
  double offset_var_dn2 = 0;
  double mean_min_dn = 0, mean_max_dn = 0;  // range of pixel means the line was fitted over
  int pixels = 0;                     // pixels used (unclipped in every frame)
  int frames = 0;
  std::string reason;                 // when !ok: why
};

// Photon transfer over `static_frames` (at least 2, same size, mono 8- or 16-bit, the scene
// and exposure unchanged: e.g. the stage calibration's home frames). sensor_bits: the ADC's
// depth, 0 for the container's (8 or 16); 12-bit frames are right-aligned in CV_16U (0..4095,
// GenICam Mono12 unpacked). Pixels within 4 sigma of 0 or of full scale in mean are left out:
// clipping there shrinks the variance. Needs a spread of levels (the LED spots over the
// background) of at least 10 sigma of the background; otherwise !ok with the reason.
GainEstimate estimate_gain_photon_transfer(const std::vector<cv::Mat>& static_frames, int sensor_bits = 0);

}  // namespace rrr::vision
