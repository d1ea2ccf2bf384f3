// The photon transfer line, shared by the offline estimate over stored frames
// (photon_transfer.cpp) and the running one (online_gain.cpp): points of (mean, variance) of
// pixels grouped by level, and the weighted fit of variance = a + mean / gain through them.
// Allocates nothing: the online estimate fits while the camera runs.
#pragma once

#include <cmath>
#include <cstddef>

namespace rrr::vision::detail {

// Pixels of one level. Each pixel counts with the degrees of freedom of its variance (frames
// - 1): the means and variances are summed weighted by them, so pixels of still segments of
// different lengths combine.
struct PtcPoint {
  double px = 0;   // pixels
  double dof = 0;  // sum of their degrees of freedom
  double sm = 0;   // sum of dof x mean, DN
  double sv = 0;   // sum of dof x unbiased variance, DN^2
  void add(double mean_dn, double var_dn2, double pixel_dof) {
    px += 1;
    dof += pixel_dof;
    sm += pixel_dof * mean_dn;
    sv += pixel_dof * var_dn2;
  }
};

// The background's cut: a pixel whose mean over n_frames lies above it is signal; one below it
// and at or above 2 mean - cut (as far below the background's level) is background.
inline double signal_cut_dn(double background_mean_dn, double background_var_dn2, double n_frames) {
  return background_mean_dn + 6 * std::sqrt(background_var_dn2 / n_frames) + 0.5;
}
inline bool in_background(double mean_dn, double background_mean_dn, double cut_dn) {
  return mean_dn <= cut_dn && mean_dn >= 2 * background_mean_dn - cut_dn;
}

struct PtcLine {
  double gain_e_per_dn = 0, gain_rel_sigma = 0, offset_var_dn2 = 0;
  double mean_min_dn = 0, mean_max_dn = 0;
  int pixels = 0;
};

// Weighted least squares of var = a + b mean over points[0..n), the last one the background
// (its variance starts the iteration; background_var_dn2 if it is empty). Full scale fs_dn.
// nullptr on success, else why not (a string literal).
const char* fit_ptc_line(const PtcPoint* points, std::size_t n, double background_var_dn2, double fs_dn,
                         PtcLine& out);

}  // namespace rrr::vision::detail
