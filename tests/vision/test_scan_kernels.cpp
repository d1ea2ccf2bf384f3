// The detector's vector kernels against their scalar references on random rows, windows and fits
// (every length and offset about the vector widths, thresholds at and beyond the ends of the
// pixel range). Kernels only, no OpenCV: the same file is built for aarch64 and run under
// qemu-user (tests/vision/aarch64).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "scan_kernels.hpp"

namespace k = rrr::vision::kernels;

namespace {

template <typename T>
std::vector<T> random_pixels(std::mt19937& rng, size_t n, int hi) {
  std::uniform_int_distribution<int> u(0, hi);
  std::vector<T> v(n);
  for (T& x : v) x = static_cast<T>(u(rng));
  return v;
}

template <typename T>
void first_above_agrees() {
  std::mt19937 rng(11);
  constexpr int kMax = std::numeric_limits<T>::max();
  // Lengths 0 .. 299 one by one, then rows up to a 2048-px frame's: wide enough for four 2048-bit
  // vectors of 8-bit pixels (the four-vector step at SVE's longest), and a frame's row.
  for (int trial = 0; trial < 460; ++trial) {
    const int n = trial < 300 ? trial : 300 + static_cast<int>(rng() % 1749);
    // A dark row with a few bright pixels, so the first one above lands anywhere.
    std::vector<T> row = random_pixels<T>(rng, size_t(n) + 64, kMax / 16);
    for (int b = 0; b < trial % 4; ++b) row[rng() % (size_t(n) + 1)] = static_cast<T>(rng() % (kMax + 1));
    for (int offset : {0, 1, 7}) {
      if (offset > n) continue;
      for (int thr : {-5, -1, 0, kMax / 16 - 1, kMax / 2, kMax - 1, kMax, kMax + 3}) {
        ASSERT_EQ(k::first_above(row.data() + offset, n - offset, thr),
                  k::scalar::first_above(row.data() + offset, n - offset, thr))
            << "n " << n << " offset " << offset << " thr " << thr;
      }
    }
  }
}

template <typename T>
void window_max_agrees() {
  std::mt19937 rng(12);
  constexpr int kMax = std::numeric_limits<T>::max();
  // Windows up to 600 px wide: beyond two 2048-bit vectors of 8-bit pixels.
  const int stride = 640;
  std::vector<T> img = random_pixels<T>(rng, size_t(stride) * 150, kMax / 8);
  for (int trial = 0; trial < 400; ++trial) {
    const int w = 1 + int(rng() % (trial < 200 ? 140 : 600)), h = 1 + int(rng() % 100);
    const int x = int(rng() % size_t(stride - w + 1)), y = int(rng() % size_t(150 - h + 1));
    if (trial % 3 == 0) img[size_t(y + int(rng() % size_t(h))) * stride + size_t(x + int(rng() % size_t(w)))] = T(kMax - trial % 5);
    const T* p = img.data() + size_t(y) * stride + size_t(x);
    ASSERT_EQ(k::window_max(p, stride, w, h), k::scalar::window_max(p, stride, w, h)) << w << " x " << h;
  }
}

}  // namespace

TEST(ScanKernels, VectorTargetIsNamed) {
  std::printf("vector code: %s, %d doubles per vector\n", k::vector_target(), k::fit_lanes());
  EXPECT_STRNE(k::vector_target(), "");
}

TEST(ScanKernels, FirstAboveAgreesWithScalar8And16Bit) {
  first_above_agrees<std::uint8_t>();
  first_above_agrees<std::uint16_t>();
}

TEST(ScanKernels, WindowMaxAgreesWithScalar8And16Bit) {
  window_max_agrees<std::uint8_t>();
  window_max_agrees<std::uint16_t>();
}

// The spot model's profile: Highway's exp within a few ulp of std::exp, zeros after n.
TEST(ScanKernels, GaussianProfileAgreesWithScalar) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-60, 60);
  constexpr int kPad = 32;  // doubles of the longest vector (2048-bit SVE)
  for (int n = 1; n <= 130; ++n) {
    std::vector<double> offset(size_t(n + kPad), 0.0), v(size_t(n + kPad), -1.0), s(size_t(n), 0.0);
    for (int k = 0; k < n; ++k) offset[size_t(k)] = k < 3 ? 0.1 * k : u(rng);
    const double inv_sigma2 = 1.0 / (1.2 + 0.02 * n);
    k::gaussian_profile(offset.data(), n, inv_sigma2, v.data());
    k::scalar::gaussian_profile(offset.data(), n, inv_sigma2, s.data());
    for (int j = 0; j < n; ++j)
      ASSERT_NEAR(v[size_t(j)], s[size_t(j)], 4e-16 * s[size_t(j)] + 1e-300) << "n " << n << ", k " << j;
    const int lanes = k::fit_lanes();
    for (int j = n; j < (n + lanes - 1) / lanes * lanes; ++j) ASSERT_EQ(v[size_t(j)], 0.0) << "padding, n " << n;
  }
}

// Random spots in padded windows of every size the detector uses: the eight sums to 1e-12 of
// their scale.
TEST(ScanKernels, FitSumsAgreeWithScalar) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  const int lanes = k::fit_lanes();
  EXPECT_GE(lanes, 1);
  for (int n = 9; n <= 41; n += 2) {
    const long stride = (n + lanes - 1) / lanes * lanes;
    const size_t nn = static_cast<size_t>(n), ns = static_cast<size_t>(stride);
    std::vector<double> gx(ns, 0.0), dx(ns, 0.0), gy(nn), dy(nn);
    std::vector<double> d(ns * nn, 0.0);
    const double cx = 0.3 * u(rng), cy = 0.3 * u(rng), sigma = 1.5 + 0.5 * (u(rng) + 1);
    for (int c = 0; c < n; ++c) {
      dx[size_t(c)] = c - n / 2 - cx;
      dy[size_t(c)] = c - n / 2 - cy;
      gx[size_t(c)] = std::exp(-0.5 * dx[size_t(c)] * dx[size_t(c)] / (sigma * sigma));
      gy[size_t(c)] = std::exp(-0.5 * dy[size_t(c)] * dy[size_t(c)] / (sigma * sigma));
    }
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) d[size_t(r * stride + c)] = 150 * gx[size_t(c)] * gy[size_t(r)] + 3 * u(rng);
    const k::FitWindow w{gx.data(), dx.data(), gy.data(), dy.data(), d.data(), stride, n, 150.0, 0.25, 1.0 / 38};
    const k::FitSums v = k::fit_sums(w), s = k::scalar::fit_sums(w);
    const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b)); };
    EXPECT_TRUE(near(v.amp_num, s.amp_num) && near(v.amp_den, s.amp_den) && near(v.score_x, s.score_x) &&
                near(v.score_y, s.score_y) && near(v.slope_x, s.slope_x) && near(v.slope_y, s.slope_y) &&
                near(v.fisher_x, s.fisher_x) && near(v.fisher_y, s.fisher_y))
        << "n " << n << ": score_x " << v.score_x << " vs " << s.score_x;
  }
}

