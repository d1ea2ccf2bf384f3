// The detector's per-pixel loops, each in two versions: vector code through Google Highway,
// compiled for every instruction set Highway targets on this architecture (SSE2 to AVX-512 on
// x86, NEON and SVE on aarch64) and chosen at run time for the CPU, and the plain scalar code
// the vector code is tested against. Raw pointers and counts only: no OpenCV, no allocation.
#pragma once

#include <cstdint>

namespace rrr::vision::kernels {

// Index of the first pixel of row[0, n) above thr (any int: below 0 every pixel is above,
// beyond full scale none), or n.
int first_above(const std::uint8_t* row, int n, int thr);
int first_above(const std::uint16_t* row, int n, int thr);
// Largest pixel of the width x height window (width, height >= 1) whose top-left pixel is
// `top_left`, rows `stride_px` apart.
std::uint8_t window_max(const std::uint8_t* top_left, long stride_px, int width, int height);
std::uint16_t window_max(const std::uint16_t* top_left, long stride_px, int width, int height);

// The Gaussian spot fit's sums over its n x n window (detector.cpp, fit_gaussian_spot). Per
// pixel (r, c), with g = gx[c] gy[r], mu = amplitude g, inv_var = 1 / (noise_var + max(mu, 0)
// inv_gain), w = g inv_var, d = the pixel less the background:
//   amp_num += w d, amp_den += w g, score_x += w (d - mu) dx[c], score_y += w (d - mu) dy[r],
//   slope_x += w mu dx[c]^2, slope_y += w mu dy[r]^2, fisher_x += inv_var mu^2 dx[c]^2,
//   fisher_y += inv_var mu^2 dy[r]^2.
// d is given as doubles, rows d_stride apart, d_stride a multiple of fit_lanes() and at least n;
// columns n .. d_stride - 1 of d, gx and dx are 0 (they then add nothing). The scalar version
// adds pixel by pixel, row by row over columns 0 .. n - 1; the vector one lane-wise: the same
// sums to rounding.
struct FitSums {
  double amp_num = 0, amp_den = 0, score_x = 0, score_y = 0;
  double slope_x = 0, slope_y = 0, fisher_x = 0, fisher_y = 0;
};
struct FitWindow {
  const double *gx, *dx;  // per column, d_stride each
  const double *gy, *dy;  // per row, n each
  const double* d_dn;     // n rows of d_stride
  long d_stride = 0;
  int n = 0;
  double amplitude_dn = 0, noise_var = 0, inv_gain = 0;
};
FitSums fit_sums(const FitWindow& w);
// Doubles per vector of the vector code on this CPU: the padding fit_sums needs.
int fit_lanes();

// The spot model's profile: out[k] = exp(-0.5 offset[k]^2 inv_sigma2) for k < n. The vector
// version writes whole vectors (offset and out must hold n rounded up to fit_lanes()) with
// Highway's exp (within 1 ulp of std::exp), then sets out[n .. rounded up) to 0; the scalar one
// is std::exp's.
void gaussian_profile(const double* offset, int n, double inv_sigma2, double* out);

namespace scalar {
int first_above(const std::uint8_t* row, int n, int thr);
int first_above(const std::uint16_t* row, int n, int thr);
std::uint8_t window_max(const std::uint8_t* top_left, long stride_px, int width, int height);
std::uint16_t window_max(const std::uint16_t* top_left, long stride_px, int width, int height);
FitSums fit_sums(const FitWindow& w);
void gaussian_profile(const double* offset, int n, double inv_sigma2, double* out);
}  // namespace scalar

// The instruction set the vector code runs with on this CPU ("AVX2", "AVX3", "NEON", ...).
const char* vector_target();

}  // namespace rrr::vision::kernels
