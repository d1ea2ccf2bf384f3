// The detector's per-pixel loops (scan_kernels.hpp). Highway compiles the HWY_NAMESPACE part once
// per target by including this file again (foreach_target.h); HWY_ONCE marks the one pass that
// defines the dispatching functions and the scalar references.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "scan_kernels.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "scan_kernels.hpp"

// The scalar loops, defined once (this file is included again per target): the references, and
// the vector code's remainders and narrow cases.
#ifndef RRR_VISION_SCAN_KERNELS_SCALAR_ONCE
#define RRR_VISION_SCAN_KERNELS_SCALAR_ONCE
namespace rrr::vision::kernels::scalar_loops {

template <typename T>
int first_above(const T* row, int n, int thr) {
  for (int i = 0; i < n; ++i)
    if (row[i] > thr) return i;
  return n;
}

template <typename T>
T window_max(const T* top_left, long stride_px, int width, int height) {
  T m = top_left[0];
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) m = std::max(m, top_left[r * stride_px + c]);
  return m;
}

}  // namespace rrr::vision::kernels::scalar_loops
#endif

HWY_BEFORE_NAMESPACE();
namespace rrr::vision::kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Four vectors per step: their lane-wise maximum against the threshold, one test per step, so
// the coarse scan runs at memory speed; the vector and then the pixel once something is above.
template <typename T>
int FirstAbove(const T* HWY_RESTRICT row, int n, int thr) {
  if (n <= 0) return n;
  if (thr < 0) return 0;
  if (thr >= static_cast<int>(std::numeric_limits<T>::max())) return n;
  const hn::ScalableTag<T> d;
  const int N = static_cast<int>(hn::Lanes(d));
  const auto t = hn::Set(d, static_cast<T>(thr));
  int i = 0;
  for (; i + 4 * N <= n; i += 4 * N) {
    const auto m = hn::Max(hn::Max(hn::LoadU(d, row + i), hn::LoadU(d, row + i + N)),
                           hn::Max(hn::LoadU(d, row + i + 2 * N), hn::LoadU(d, row + i + 3 * N)));
    if (!hn::AllFalse(d, hn::Gt(m, t))) break;
  }
  for (; i + N <= n; i += N) {
    const intptr_t k = hn::FindFirstTrue(d, hn::Gt(hn::LoadU(d, row + i), t));
    if (k >= 0) return i + static_cast<int>(k);
  }
  return i + scalar_loops::first_above(row + i, n - i, thr);
}
int FirstAboveU8(const std::uint8_t* row, int n, int thr) { return FirstAbove(row, n, thr); }
int FirstAboveU16(const std::uint16_t* row, int n, int thr) { return FirstAbove(row, n, thr); }

// Lane-wise maximum over the window (the last vector of each row overlapping the one before: a
// maximum does not mind), then over the lanes once.
template <typename T>
T WindowMax(const T* HWY_RESTRICT top_left, long stride_px, int width, int height) {
  const hn::ScalableTag<T> d;
  const int N = static_cast<int>(hn::Lanes(d));
  if (width < N) return scalar_loops::window_max(top_left, stride_px, width, height);
  auto acc = hn::LoadU(d, top_left);
  for (int r = 0; r < height; ++r) {
    const T* row = top_left + r * stride_px;
    acc = hn::Max(acc, hn::LoadU(d, row + width - N));
    for (int i = 0; i + N < width; i += N) acc = hn::Max(acc, hn::LoadU(d, row + i));
  }
  HWY_ALIGN T lanes[hn::MaxLanes(d)];
  hn::Store(acc, d, lanes);
  T m = lanes[0];
  for (int k = 1; k < N; ++k) m = std::max(m, lanes[k]);
  return m;
}
std::uint8_t WindowMaxU8(const std::uint8_t* p, long stride, int w, int h) { return WindowMax(p, stride, w, h); }
std::uint16_t WindowMaxU16(const std::uint16_t* p, long stride, int w, int h) { return WindowMax(p, stride, w, h); }

// The fit's eight sums, lane-wise over whole padded rows, reduced over the lanes once.
FitSums FitWindowSums(const FitWindow& w) {
  const hn::ScalableTag<double> df;
  const long N = static_cast<long>(hn::Lanes(df));
  const auto zero = hn::Zero(df), nv = hn::Set(df, w.noise_var), ig = hn::Set(df, w.inv_gain),
             amp = hn::Set(df, w.amplitude_dn), one = hn::Set(df, 1.0);
  auto an = zero, ad = zero, sx = zero, sy = zero, lx = zero, ly = zero, fx = zero, fy = zero;
  for (int r = 0; r < w.n; ++r) {
    const double* HWY_RESTRICT row = w.d_dn + r * w.d_stride;
    const auto gy = hn::Set(df, w.gy[r]), dy = hn::Set(df, w.dy[r]), dy2 = hn::Mul(dy, dy);
    for (long c = 0; c < w.d_stride; c += N) {
      const auto g = hn::Mul(hn::LoadU(df, w.gx + c), gy);
      const auto mu = hn::Mul(amp, g);
      const auto inv_var = hn::Div(one, hn::MulAdd(hn::Max(mu, zero), ig, nv));
      const auto wt = hn::Mul(g, inv_var);
      const auto d = hn::LoadU(df, row + c);
      const auto dx = hn::LoadU(df, w.dx + c), dx2 = hn::Mul(dx, dx);
      const auto wres = hn::Mul(wt, hn::Sub(d, mu));
      const auto wmu = hn::Mul(wt, mu);
      const auto info = hn::Mul(inv_var, hn::Mul(mu, mu));
      an = hn::MulAdd(wt, d, an);
      ad = hn::MulAdd(wt, g, ad);
      sx = hn::MulAdd(wres, dx, sx);
      sy = hn::MulAdd(wres, dy, sy);
      lx = hn::MulAdd(wmu, dx2, lx);
      ly = hn::MulAdd(wmu, dy2, ly);
      fx = hn::MulAdd(info, dx2, fx);
      fy = hn::MulAdd(info, dy2, fy);
    }
  }
  const auto sum = [&](decltype(zero) v) { return hn::GetLane(hn::SumOfLanes(df, v)); };
  FitSums s;
  s.amp_num = sum(an);
  s.amp_den = sum(ad);
  s.score_x = sum(sx);
  s.score_y = sum(sy);
  s.slope_x = sum(lx);
  s.slope_y = sum(ly);
  s.fisher_x = sum(fx);
  s.fisher_y = sum(fy);
  return s;
}

int FitLanes() { return static_cast<int>(hn::Lanes(hn::ScalableTag<double>())); }

void GaussianProfile(const double* HWY_RESTRICT offset, int n, double inv_sigma2, double* HWY_RESTRICT out) {
  const hn::ScalableTag<double> df;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto minus_half = hn::Set(df, -0.5), is2 = hn::Set(df, inv_sigma2);
  int k = 0;
  for (; k < n; k += N) {
    const auto d = hn::LoadU(df, offset + k);
    hn::StoreU(hn::Exp(df, hn::Mul(hn::Mul(hn::Mul(minus_half, d), d), is2)), df, out + k);
  }
  for (int j = n; j < k; ++j) out[j] = 0;
}

const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace rrr::vision::kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace rrr::vision::kernels {

HWY_EXPORT(FirstAboveU8);
HWY_EXPORT(FirstAboveU16);
HWY_EXPORT(WindowMaxU8);
HWY_EXPORT(WindowMaxU16);
HWY_EXPORT(FitWindowSums);
HWY_EXPORT(FitLanes);
HWY_EXPORT(GaussianProfile);
HWY_EXPORT(TargetName);

int first_above(const std::uint8_t* row, int n, int thr) { return HWY_DYNAMIC_DISPATCH(FirstAboveU8)(row, n, thr); }
int first_above(const std::uint16_t* row, int n, int thr) { return HWY_DYNAMIC_DISPATCH(FirstAboveU16)(row, n, thr); }
std::uint8_t window_max(const std::uint8_t* p, long stride, int w, int h) {
  return HWY_DYNAMIC_DISPATCH(WindowMaxU8)(p, stride, w, h);
}
std::uint16_t window_max(const std::uint16_t* p, long stride, int w, int h) {
  return HWY_DYNAMIC_DISPATCH(WindowMaxU16)(p, stride, w, h);
}
FitSums fit_sums(const FitWindow& w) { return HWY_DYNAMIC_DISPATCH(FitWindowSums)(w); }
int fit_lanes() { return HWY_DYNAMIC_DISPATCH(FitLanes)(); }
void gaussian_profile(const double* offset, int n, double inv_sigma2, double* out) {
  HWY_DYNAMIC_DISPATCH(GaussianProfile)(offset, n, inv_sigma2, out);
}
const char* vector_target() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

namespace scalar {
namespace {

// Pixel by pixel, row by row: the order of the detector's original loop.
FitSums fit_sums_scalar(const FitWindow& w) {
  FitSums s;
  for (int r = 0; r < w.n; ++r) {
    const double* row = w.d_dn + r * w.d_stride;
    for (int c = 0; c < w.n; ++c) {
      const double g = w.gx[c] * w.gy[r];
      const double mu = w.amplitude_dn * g;
      const double inv_var = 1.0 / (w.noise_var + std::max(mu, 0.0) * w.inv_gain);
      const double wt = g * inv_var;
      const double d = row[c];
      s.amp_num += wt * d;
      s.amp_den += wt * g;
      const double res = d - mu;
      const double dx2 = w.dx[c] * w.dx[c], dy2 = w.dy[r] * w.dy[r];
      s.score_x += wt * res * w.dx[c];
      s.score_y += wt * res * w.dy[r];
      const double wmu = wt * mu;
      s.slope_x += wmu * dx2;
      s.slope_y += wmu * dy2;
      const double info = inv_var * mu * mu;
      s.fisher_x += info * dx2;
      s.fisher_y += info * dy2;
    }
  }
  return s;
}

}  // namespace

int first_above(const std::uint8_t* row, int n, int thr) { return scalar_loops::first_above(row, n, thr); }
int first_above(const std::uint16_t* row, int n, int thr) { return scalar_loops::first_above(row, n, thr); }
std::uint8_t window_max(const std::uint8_t* p, long stride, int w, int h) {
  return scalar_loops::window_max(p, stride, w, h);
}
std::uint16_t window_max(const std::uint16_t* p, long stride, int w, int h) {
  return scalar_loops::window_max(p, stride, w, h);
}
FitSums fit_sums(const FitWindow& w) { return fit_sums_scalar(w); }
void gaussian_profile(const double* offset, int n, double inv_sigma2, double* out) {
  for (int k = 0; k < n; ++k) out[k] = std::exp(-0.5 * offset[k] * offset[k] * inv_sigma2);
}

}  // namespace scalar
}  // namespace rrr::vision::kernels
#endif  // HWY_ONCE
