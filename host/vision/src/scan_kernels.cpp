// The detector's per-pixel loops (scan_kernels.hpp). Highway compiles the HWY_NAMESPACE part once
// per target by including this file again (foreach_target.h); HWY_ONCE marks the one pass that
// defines the dispatching functions and the scalar references.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "scan_kernels.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>

#include <algorithm>
#include <cstdint>
#include <limits>

#include "scan_kernels.hpp"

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
  for (; i < n; ++i)
    if (row[i] > thr) return i;
  return n;
}
int FirstAboveU8(const std::uint8_t* row, int n, int thr) { return FirstAbove(row, n, thr); }
int FirstAboveU16(const std::uint16_t* row, int n, int thr) { return FirstAbove(row, n, thr); }

// Lane-wise maximum over the row (the last vector overlapping the one before: a maximum does
// not mind), then over the lanes.
template <typename T>
T RowMax(const T* HWY_RESTRICT row, int n) {
  const hn::ScalableTag<T> d;
  const int N = static_cast<int>(hn::Lanes(d));
  if (n < N) {
    T m = row[0];
    for (int i = 1; i < n; ++i) m = std::max(m, row[i]);
    return m;
  }
  auto acc = hn::LoadU(d, row + n - N);
  for (int i = 0; i + N < n; i += N) acc = hn::Max(acc, hn::LoadU(d, row + i));
  HWY_ALIGN T lanes[hn::MaxLanes(d)];
  hn::Store(acc, d, lanes);
  T m = lanes[0];
  for (int k = 1; k < N; ++k) m = std::max(m, lanes[k]);
  return m;
}
std::uint8_t RowMaxU8(const std::uint8_t* row, int n) { return RowMax(row, n); }
std::uint16_t RowMaxU16(const std::uint16_t* row, int n) { return RowMax(row, n); }

// The fit's eight sums, lane-wise over the columns in vectors of doubles, the remainder of each
// row pixel by pixel; reduced over the lanes once per window.
template <typename T>
FitSums FitWindowSums(const T* HWY_RESTRICT top_left, long stride_px, const FitWindow& w) {
  const hn::ScalableTag<double> df;
  const hn::Rebind<std::int32_t, decltype(df)> di;
  const hn::Rebind<T, decltype(df)> dt;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), bg = hn::Set(df, w.background_dn), nv = hn::Set(df, w.noise_var),
             ig = hn::Set(df, w.inv_gain), amp = hn::Set(df, w.amplitude_dn), one = hn::Set(df, 1.0);
  auto an = zero, ad = zero, sx = zero, sy = zero, lx = zero, ly = zero, fx = zero, fy = zero;
  FitSums s;
  for (int r = 0; r < w.n; ++r) {
    const T* row = top_left + r * stride_px;
    const auto gy = hn::Set(df, w.gy[r]), dy = hn::Set(df, w.dy[r]), dy2 = hn::Mul(dy, dy);
    int c = 0;
    for (; c + N <= w.n; c += N) {
      const auto g = hn::Mul(hn::LoadU(df, w.gx + c), gy);
      const auto mu = hn::Mul(amp, g);
      const auto inv_var = hn::Div(one, hn::Add(nv, hn::Mul(hn::Max(mu, zero), ig)));
      const auto wt = hn::Mul(g, inv_var);
      const auto px = hn::PromoteTo(df, hn::PromoteTo(di, hn::LoadU(dt, row + c)));
      const auto d = hn::Sub(px, bg);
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
    for (; c < w.n; ++c) {
      const double g = w.gx[c] * w.gy[r], mu = w.amplitude_dn * g;
      const double inv_var = 1.0 / (w.noise_var + std::max(mu, 0.0) * w.inv_gain);
      const double wt = g * inv_var, d = row[c] - w.background_dn, res = d - mu;
      const double dx2 = w.dx[c] * w.dx[c], dyr2 = w.dy[r] * w.dy[r];
      s.amp_num += wt * d;
      s.amp_den += wt * g;
      s.score_x += wt * res * w.dx[c];
      s.score_y += wt * res * w.dy[r];
      s.slope_x += wt * mu * dx2;
      s.slope_y += wt * mu * dyr2;
      s.fisher_x += inv_var * mu * mu * dx2;
      s.fisher_y += inv_var * mu * mu * dyr2;
    }
  }
  const auto sum = [&](decltype(zero) v) { return hn::GetLane(hn::SumOfLanes(df, v)); };
  s.amp_num += sum(an);
  s.amp_den += sum(ad);
  s.score_x += sum(sx);
  s.score_y += sum(sy);
  s.slope_x += sum(lx);
  s.slope_y += sum(ly);
  s.fisher_x += sum(fx);
  s.fisher_y += sum(fy);
  return s;
}
FitSums FitSumsU8(const std::uint8_t* p, long stride, const FitWindow& w) { return FitWindowSums(p, stride, w); }
FitSums FitSumsU16(const std::uint16_t* p, long stride, const FitWindow& w) { return FitWindowSums(p, stride, w); }

const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace rrr::vision::kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace rrr::vision::kernels {

HWY_EXPORT(FirstAboveU8);
HWY_EXPORT(FirstAboveU16);
HWY_EXPORT(RowMaxU8);
HWY_EXPORT(RowMaxU16);
HWY_EXPORT(FitSumsU8);
HWY_EXPORT(FitSumsU16);
HWY_EXPORT(TargetName);

int first_above(const std::uint8_t* row, int n, int thr) { return HWY_DYNAMIC_DISPATCH(FirstAboveU8)(row, n, thr); }
int first_above(const std::uint16_t* row, int n, int thr) { return HWY_DYNAMIC_DISPATCH(FirstAboveU16)(row, n, thr); }
std::uint8_t row_max(const std::uint8_t* row, int n) { return HWY_DYNAMIC_DISPATCH(RowMaxU8)(row, n); }
std::uint16_t row_max(const std::uint16_t* row, int n) { return HWY_DYNAMIC_DISPATCH(RowMaxU16)(row, n); }
FitSums fit_sums(const std::uint8_t* p, long stride, const FitWindow& w) {
  return HWY_DYNAMIC_DISPATCH(FitSumsU8)(p, stride, w);
}
FitSums fit_sums(const std::uint16_t* p, long stride, const FitWindow& w) {
  return HWY_DYNAMIC_DISPATCH(FitSumsU16)(p, stride, w);
}
const char* vector_target() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

namespace scalar {
namespace {

template <typename T>
int first_above_t(const T* row, int n, int thr) {
  for (int i = 0; i < n; ++i)
    if (row[i] > thr) return i;
  return n;
}

template <typename T>
T row_max_t(const T* row, int n) {
  T m = row[0];
  for (int i = 1; i < n; ++i) m = std::max(m, row[i]);
  return m;
}

// Pixel by pixel, row by row: the order of the detector's original loop.
template <typename T>
FitSums fit_sums_t(const T* top_left, long stride_px, const FitWindow& w) {
  FitSums s;
  for (int r = 0; r < w.n; ++r) {
    const T* row = top_left + r * stride_px;
    for (int c = 0; c < w.n; ++c) {
      const double g = w.gx[c] * w.gy[r];
      const double mu = w.amplitude_dn * g;
      const double inv_var = 1.0 / (w.noise_var + std::max(mu, 0.0) * w.inv_gain);
      const double wt = g * inv_var;
      const double d = row[c] - w.background_dn;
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

int first_above(const std::uint8_t* row, int n, int thr) { return first_above_t(row, n, thr); }
int first_above(const std::uint16_t* row, int n, int thr) { return first_above_t(row, n, thr); }
std::uint8_t row_max(const std::uint8_t* row, int n) { return row_max_t(row, n); }
std::uint16_t row_max(const std::uint16_t* row, int n) { return row_max_t(row, n); }
FitSums fit_sums(const std::uint8_t* p, long stride, const FitWindow& w) { return fit_sums_t(p, stride, w); }
FitSums fit_sums(const std::uint16_t* p, long stride, const FitWindow& w) { return fit_sums_t(p, stride, w); }

}  // namespace scalar
}  // namespace rrr::vision::kernels
#endif  // HWY_ONCE
