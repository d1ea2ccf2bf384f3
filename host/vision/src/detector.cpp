#include "rrr/vision/detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace rrr::vision {

double full_scale_dn(int cv_depth, int sensor_bits) {
  const int container_bits = cv_depth == CV_8U ? 8 : 16;
  if (sensor_bits > 0 && sensor_bits < container_bits) return std::ldexp(1.0, sensor_bits) - 1;
  return container_bits == 8 ? 255.0 : 65535.0;
}

namespace {

template <typename T>
double full_scale(const DetectorConfig& cfg) {
  return full_scale_dn(cv::DataType<T>::depth, cfg.sensor_bits);
}

// Index of the first pixel above `thr` in row[0, n), or n. SSE2 saturating subtraction tests
// 64 pixels (8-bit) or 32 pixels (16-bit) per step: the scan runs at memory speed.
int first_above(const std::uint8_t* row, int n, int thr) {
  int i = 0;
#ifdef __SSE2__
  const __m128i t = _mm_set1_epi8(static_cast<char>(static_cast<std::uint8_t>(thr)));
  const __m128i z = _mm_setzero_si128();
  for (; i + 64 <= n; i += 64) {
    const __m128i a = _mm_subs_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i)), t);
    const __m128i b = _mm_subs_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 16)), t);
    const __m128i c = _mm_subs_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 32)), t);
    const __m128i d = _mm_subs_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 48)), t);
    const __m128i m = _mm_or_si128(_mm_or_si128(a, b), _mm_or_si128(c, d));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(m, z)) != 0xFFFF) break;
  }
#endif
  for (; i < n; ++i)
    if (row[i] > thr) return i;
  return n;
}

int first_above(const std::uint16_t* row, int n, int thr) {
  int i = 0;
#ifdef __SSE2__
  const __m128i t = _mm_set1_epi16(static_cast<short>(static_cast<std::uint16_t>(thr)));
  const __m128i z = _mm_setzero_si128();
  for (; i + 32 <= n; i += 32) {
    const __m128i a = _mm_subs_epu16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i)), t);
    const __m128i b = _mm_subs_epu16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 8)), t);
    const __m128i c = _mm_subs_epu16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 16)), t);
    const __m128i d = _mm_subs_epu16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 24)), t);
    const __m128i m = _mm_or_si128(_mm_or_si128(a, b), _mm_or_si128(c, d));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(m, z)) != 0xFFFF) break;
  }
#endif
  for (; i < n; ++i)
    if (row[i] > thr) return i;
  return n;
}

// Background median and noise from a sparse grid sample (every 16th pixel of every 16th row),
// and the fraction of the sample at full scale.
template <typename T>
void estimate_background(const cv::Mat& f, double full_scale_dn, DetectScratch& s, double& median,
                         double& noise, double& saturated_fraction) {
  if constexpr (sizeof(T) == 1) {
    // 8-bit: the same statistics from a 256-bin histogram (no sort, no passes over samples).
    std::uint32_t hist[256] = {};
    std::uint32_t n = 0;
    for (int y = 8; y < f.rows; y += 16) {
      const T* row = f.ptr<T>(y);
      for (int x = 8; x < f.cols; x += 16) ++hist[row[x]];
      n += static_cast<std::uint32_t>((f.cols - 8 + 15) / 16);
    }
    if (n == 0) {
      median = noise = saturated_fraction = 0;
      return;
    }
    saturated_fraction = double(hist[std::min(255, int(full_scale_dn))]) / double(n);
    std::uint32_t acc = 0;
    int med = 0;
    while (med < 255 && (acc += hist[med]) <= n / 2) ++med;
    median = med;
    double lo = median - 6, hi = median + 6;
    for (int pass = 0; pass < 3; ++pass) {
      double m = 0, s1 = 0, s2 = 0;
      for (int v = std::max(0, int(std::ceil(lo))); v <= std::min(255, int(std::floor(hi))); ++v) {
        m += hist[v];
        s1 += double(hist[v]) * v;
        s2 += double(hist[v]) * v * v;
      }
      const double mean = m > 0 ? s1 / m : median;
      noise = m > 1 ? std::sqrt(std::max(0.0, s2 / m - mean * mean)) : 0;
      const double half = std::max(5 * noise, 3.0);
      lo = median - half;
      hi = median + half;
    }
    noise = std::max(noise, 0.3);
    return;
  }
  s.samples.clear();
  for (int y = 8; y < f.rows; y += 16) {
    const T* row = f.ptr<T>(y);
    for (int x = 8; x < f.cols; x += 16) s.samples.push_back(row[x]);
  }
  if (s.samples.empty()) {
    median = noise = saturated_fraction = 0;
    return;
  }
  const auto n = s.samples.size();
  const int fs = static_cast<int>(full_scale_dn);
  saturated_fraction = static_cast<double>(std::count_if(s.samples.begin(), s.samples.end(),
                                                         [fs](int v) { return v >= fs; })) /
                       static_cast<double>(n);
  std::nth_element(s.samples.begin(), s.samples.begin() + static_cast<long>(n / 2), s.samples.end());
  median = s.samples[n / 2];
  // Clipped standard deviation about the median: robust to the bright blobs, and unlike the
  // MAD it does not collapse to zero on a quantised, nearly noise-free 8-bit background.
  double lo = median - 6, hi = median + 6;
  for (int pass = 0; pass < 3; ++pass) {
    double acc = 0, acc2 = 0;
    size_t m = 0;
    for (int v : s.samples)
      if (v >= lo && v <= hi) {
        acc += v;
        acc2 += double(v) * v;
        ++m;
      }
    const double mean = m ? acc / double(m) : median;
    noise = m > 1 ? std::sqrt(std::max(0.0, acc2 / double(m) - mean * mean)) : 0;
    const double half = std::max(5 * noise, 3.0);
    lo = median - half;
    hi = median + half;
  }
  noise = std::max(noise, 0.3);  // quantisation floor: 1/sqrt(12) count
}

struct Region {
  int area = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  double peak = 0;
  bool saturated = false;
  bool touches_window = false;
  double sw = 0, sx = 0, sy = 0;           // intensity moments, background removed
  double sxx = 0, syy = 0, sxy = 0, cx = 0, cy = 0;  // geometric moments (shape check)
};

// 8-connected flood fill of pixels above thr from (sx, sy), limited to `lim`.
template <typename T>
Region flood(const cv::Mat& f, int seed_x, int seed_y, double thr, double bg, const cv::Rect& lim,
             double fs, DetectScratch& s) {
  Region r;
  s.visited.assign(static_cast<size_t>(lim.area()), 0);
  s.stack.clear();
  auto mark = [&](int x, int y) -> unsigned char& {
    return s.visited[static_cast<size_t>((y - lim.y) * lim.width + (x - lim.x))];
  };
  s.stack.emplace_back(seed_x, seed_y);
  mark(seed_x, seed_y) = 1;
  r.x0 = r.x1 = seed_x;
  r.y0 = r.y1 = seed_y;
  while (!s.stack.empty()) {
    const auto [x, y] = s.stack.back();
    s.stack.pop_back();
    const double v = f.ptr<T>(y)[x];
    ++r.area;
    r.peak = std::max(r.peak, v);
    if (v >= fs) r.saturated = true;
    r.sw += v - bg;
    r.sx += (v - bg) * x;
    r.sy += (v - bg) * y;
    r.cx += x;
    r.cy += y;
    r.sxx += double(x) * x;
    r.syy += double(y) * y;
    r.sxy += double(x) * y;
    r.x0 = std::min(r.x0, x);
    r.x1 = std::max(r.x1, x);
    r.y0 = std::min(r.y0, y);
    r.y1 = std::max(r.y1, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if (!lim.contains({nx, ny})) {
          if (nx >= 0 && ny >= 0 && nx < f.cols && ny < f.rows && f.ptr<T>(ny)[nx] > thr)
            r.touches_window = true;
          continue;
        }
        unsigned char& m = mark(nx, ny);
        if (m) continue;
        m = 1;
        if (f.ptr<T>(ny)[nx] > thr) s.stack.emplace_back(nx, ny);
      }
    if (r.area > lim.area()) break;
  }
  return r;
}

double elongation_of(const Region& r) {
  const double n = r.area;
  const double mx = r.cx / n, my = r.cy / n;
  const double a = r.sxx / n - mx * mx + 1.0 / 12, c = r.syy / n - my * my + 1.0 / 12;
  const double b = r.sxy / n - mx * my;
  const double tr = a + c, det = a * c - b * b;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = tr / 2 + disc, l2 = std::max(tr / 2 - disc, 1e-9);
  return std::sqrt(l1 / l2);
}

// Local background: the median of the square ring one pixel outside the box of half-size
// `half_px` about (x, y). The caller has checked that the ring is inside the frame.
template <typename T>
double ring_background_dn(const cv::Mat& f, int x, int y, int half_px) {
  double ring[512];
  int n = 0;
  const int r = half_px + 1;
  for (int k = -r; k <= r && n + 4 <= 512; ++k) {
    ring[n++] = f.ptr<T>(y - r)[x + k];
    ring[n++] = f.ptr<T>(y + r)[x + k];
    ring[n++] = f.ptr<T>(y + k)[x - r];
    ring[n++] = f.ptr<T>(y + k)[x + r];
  }
  std::nth_element(ring, ring + n / 2, ring + n);
  return ring[n / 2];
}

// Flux and Gaussian width of the spot from the background-removed moments of the box of
// half-size `half_px` about (x, y); false if there is no flux above the background.
struct SpotMoments {
  double flux_dn = 0;
  double sigma_px = 0;
};
template <typename T>
bool spot_moments(const cv::Mat& f, int x0, int y0, int half_px, double background_dn, SpotMoments& out) {
  double m0 = 0, mx = 0, my = 0, mxx = 0, myy = 0;
  for (int y = y0 - half_px; y <= y0 + half_px; ++y) {
    const T* row = f.ptr<T>(y);
    for (int x = x0 - half_px; x <= x0 + half_px; ++x) {
      const double v = row[x] - background_dn;
      m0 += v;
      mx += v * x;
      my += v * y;
      mxx += v * double(x) * x;
      myy += v * double(y) * y;
    }
  }
  if (!(m0 > 0)) return false;
  const double ux = mx / m0, uy = my / m0;
  const double var = 0.5 * ((mxx / m0 - ux * ux) + (myy / m0 - uy * uy));
  out.flux_dn = m0;
  out.sigma_px = std::sqrt(std::clamp(var, 0.25, double(half_px * half_px)));
  return true;
}

// The maximum-likelihood fit proper: Newton on the score of a Gaussian spot of fixed width
// over the box of half-size `half_px` about (jx, jy), starting at (cx, cy). Per pixel, the
// model is mu = amplitude * g (g the unit Gaussian at the pixel), the variance
// noise_var + mu / gain, the weight g / variance. Each iteration takes the amplitude by
// weighted least squares given the centre, then a Gauss-Newton step of the centre (score over
// its slope, clamped to 1 px). Returns the centre and the Fisher information of each
// coordinate; false if the fit degenerates.
struct SpotFit {
  double cx = 0, cy = 0;
  double fisher_x = 0, fisher_y = 0;
};
template <typename T>
bool fit_gaussian_spot(const cv::Mat& f, int jx, int jy, int half_px, double background_dn, double sigma_px,
                       double amplitude_dn, double noise_var, double inv_gain, int iterations, SpotFit& fit) {
  double gx[128], gy[128], dx[128], dy[128];  // Gaussian and offset per column / row
  const int n = 2 * half_px + 1;
  if (n > 128) return false;
  for (int it = 0; it < iterations; ++it) {
    const double is2 = 1.0 / (sigma_px * sigma_px);
    for (int k = 0; k < n; ++k) {
      dx[k] = jx - half_px + k - fit.cx;
      dy[k] = jy - half_px + k - fit.cy;
      gx[k] = std::exp(-0.5 * dx[k] * dx[k] * is2);
      gy[k] = std::exp(-0.5 * dy[k] * dy[k] * is2);
    }
    double amp_num = 0, amp_den = 0;      // weighted least squares of the amplitude
    double score_x = 0, score_y = 0;      // the score in the centre
    double slope_x = 0, slope_y = 0;      // its slope (Gauss-Newton)
    fit.fisher_x = fit.fisher_y = 0;
    for (int r = 0; r < n; ++r) {
      const T* row = f.ptr<T>(jy - half_px + r) + (jx - half_px);
      for (int c = 0; c < n; ++c) {
        const double g = gx[c] * gy[r];
        const double mu = amplitude_dn * g;
        const double inv_var = 1.0 / (noise_var + std::max(mu, 0.0) * inv_gain);
        const double w = g * inv_var;
        const double d = row[c] - background_dn;
        amp_num += w * d;
        amp_den += w * g;
        const double res = d - mu;
        const double dx2 = dx[c] * dx[c], dy2 = dy[r] * dy[r];
        score_x += w * res * dx[c];
        score_y += w * res * dy[r];
        // d mu / d c = mu * delta / sigma^2.
        const double wmu = w * mu;
        slope_x += wmu * dx2;
        slope_y += wmu * dy2;
        const double info = inv_var * mu * mu;
        fit.fisher_x += info * dx2;
        fit.fisher_y += info * dy2;
      }
    }
    slope_x *= is2;
    slope_y *= is2;
    fit.fisher_x *= is2 * is2;
    fit.fisher_y *= is2 * is2;
    if (!(amp_den > 0) || !(slope_x > 0) || !(slope_y > 0)) return false;
    amplitude_dn = amp_num / amp_den;
    const double step_x = score_x / slope_x, step_y = score_y / slope_y;
    fit.cx += std::clamp(step_x, -1.0, 1.0);
    fit.cy += std::clamp(step_y, -1.0, 1.0);
    if (std::abs(step_x) < 1e-5 && std::abs(step_y) < 1e-5 && it >= 1) break;
  }
  return true;
}

// Sub-pixel centroid: maximum-likelihood fit of a Gaussian spot to the background-removed
// window, by Newton on the score. Weights g / var with var = background noise^2 + signal/gain:
// the Fisher-optimal weighting, which is what brings the centroid to the Cramer-Rao bound
// where a plain intensity moment over the thresholded blob loses about 1.7 x.
// Reads only pixels inside `bounds` (the frame, or a tracking window); false if it would need
// more.
template <typename T>
bool refine(const cv::Mat& f, const Region& reg, double noise, const DetectorConfig& cfg,
            const cv::Rect& bounds, Blob& b) {
  auto inside = [&](int x0, int y0, int x1, int y1) {
    return x0 >= bounds.x && y0 >= bounds.y && x1 < bounds.x + bounds.width && y1 < bounds.y + bounds.height;
  };
  // Start at the region's intensity moment; background from a ring just outside its box.
  const int ext = std::max(reg.x1 - reg.x0, reg.y1 - reg.y0) + 1;
  SpotFit fit;
  fit.cx = reg.sw > 0 ? reg.sx / reg.sw : 0.5 * (reg.x0 + reg.x1);
  fit.cy = reg.sw > 0 ? reg.sy / reg.sw : 0.5 * (reg.y0 + reg.y1);
  const int moments_half_px = std::max(ext / 2 + 4, 6);
  const int ix = static_cast<int>(std::lround(fit.cx)), iy = static_cast<int>(std::lround(fit.cy));
  if (!inside(ix - moments_half_px - 1, iy - moments_half_px - 1, ix + moments_half_px + 1, iy + moments_half_px + 1))
    return false;
  const double background_dn = ring_background_dn<T>(f, ix, iy, moments_half_px);
  SpotMoments spot;
  if (!spot_moments<T>(f, ix, iy, moments_half_px, background_dn, spot)) return false;
  // Window for the fit: +-3.5 sigma about the start (beyond it a pixel's Fisher information is
  // below 1e-4 of the peak's).
  const int fit_half_px = std::clamp(static_cast<int>(std::ceil(3.5 * spot.sigma_px)), 4, std::max(4, ext));
  const int jx = static_cast<int>(std::lround(fit.cx)), jy = static_cast<int>(std::lround(fit.cy));
  if (!inside(jx - fit_half_px, jy - fit_half_px, jx + fit_half_px, jy + fit_half_px)) return false;
  const double inv_gain = cfg.gain_e_per_dn > 0 ? 1.0 / cfg.gain_e_per_dn : 0.0;
  const double amplitude_dn = spot.flux_dn / (2 * 3.14159265358979 * spot.sigma_px * spot.sigma_px);
  if (!fit_gaussian_spot<T>(f, jx, jy, fit_half_px, background_dn, spot.sigma_px, amplitude_dn, noise * noise,
                            inv_gain, cfg.refine_iterations, fit))
    return false;
  if (std::abs(fit.cx - jx) > 1.5 || std::abs(fit.cy - jy) > 1.5) return false;
  b.p_image_px = {fit.cx, fit.cy};
  b.p_moment_px = {reg.sx / reg.sw, reg.sy / reg.sw};
  b.centroid_sigma_px = 1.0 / std::sqrt(std::max(1e-30, 0.5 * (fit.fisher_x + fit.fisher_y)));
  b.spot_sigma_px = spot.sigma_px;
  b.flux_dn = spot.flux_dn;
  b.peak_dn = reg.peak;
  b.background_dn = background_dn;
  b.area_px = reg.area;
  b.elongation = elongation_of(reg);
  b.saturated = reg.saturated;
  return true;
}

// Classifies a region and, if it is marker-like, refines it into out.blobs.
template <typename T>
void accept(const cv::Mat& f, const Region& reg, double noise, const DetectorConfig& cfg,
            const cv::Rect& bounds, Detection& out) {
  ++out.bright_regions;
  if (reg.touches_window || reg.area > cfg.max_area_px ||
      reg.x1 - reg.x0 + 1 > cfg.max_extent_px || reg.y1 - reg.y0 + 1 > cfg.max_extent_px) {
    ++out.rejected_large;
    return;
  }
  if (reg.area < cfg.min_area_px) {
    ++out.rejected_small;
    return;
  }
  if (elongation_of(reg) > cfg.max_elongation) {
    ++out.rejected_shape;
    return;
  }
  Blob b;
  if (!refine<T>(f, reg, noise, cfg, bounds, b)) {
    ++out.rejected_edge;
    return;
  }
  out.blobs.push_back(b);
}

template <typename T>
void detect_t(const cv::Mat& f, const DetectorConfig& cfg, DetectScratch& s, Detection& out) {
  double median = 0, noise = 0, sat = 0;
  const double fs = full_scale<T>(cfg);
  estimate_background<T>(f, fs, s, median, noise, sat);
  out.background_dn = median;
  out.noise_dn = noise;
  const double scale = fs / 255.0;  // 1 for 8 bits, 16.06 for 12, 257 for 16
  out.threshold_dn = cfg.fixed_threshold
                         ? cfg.threshold_dn
                         : median + std::max(cfg.auto_k_sigma * noise, cfg.min_contrast_dn8 * scale);
  if (sat > cfg.saturated_frame_fraction) {
    out.check = FrameCheck::saturated;
    return;
  }
  const int thr = static_cast<int>(std::min(std::floor(out.threshold_dn), fs));
  const int stride = std::max(1, cfg.scan_stride_rows);
  const int half = cfg.max_extent_px;
  s.done.clear();
  for (int y = stride / 2; y < f.rows; y += stride) {
    const T* row = f.ptr<T>(y);
    int x = 0;
    while (x < f.cols) {
      x += first_above(row + x, f.cols - x, thr);
      if (x >= f.cols) break;
      bool seen = false;
      for (const auto& d : s.done)
        if (d.contains({x, y})) {
          seen = true;
          x = d.x + d.width;  // skip the rest of this region on this row
          break;
        }
      if (seen) continue;
      const cv::Rect lim = cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1) &
                           cv::Rect(0, 0, f.cols, f.rows);
      const Region reg = flood<T>(f, x, y, thr, median, lim, fs, s);
      // Large regions block their whole search window so a flare is filled only once per row.
      s.done.push_back(reg.touches_window ? lim
                                          : cv::Rect(reg.x0, reg.y0, reg.x1 - reg.x0 + 1,
                                                     reg.y1 - reg.y0 + 1));
      accept<T>(f, reg, noise, cfg, cv::Rect(0, 0, f.cols, f.rows), out);
      if (static_cast<int>(out.blobs.size()) > cfg.max_candidates ||
          out.bright_regions > 8 * cfg.max_candidates) {
        out.too_many = true;
        return;
      }
      x = reg.touches_window ? lim.x + lim.width : reg.x1 + 1;
    }
  }
}

template <typename T>
void windows_t(const cv::Mat& f, const DetectorConfig& cfg, const std::vector<cv::Rect>& windows,
               double bg, double noise, double thr_dn, DetectScratch& s, Detection& out,
               std::vector<bool>& found) {
  const double fs = full_scale<T>(cfg);
  const int thr = static_cast<int>(std::min(std::floor(thr_dn), fs));
  found.assign(windows.size(), false);
  const cv::Rect frame(0, 0, f.cols, f.rows);
  for (size_t k = 0; k < windows.size(); ++k) {
    const cv::Rect w = windows[k] & frame;
    // Brightest pixel of the window, then its region.
    // Row maxima first (a branch-free loop the compiler vectorises), then the column.
    int bx = -1, by = -1;
    T best = static_cast<T>(thr);
    for (int y = w.y; y < w.y + w.height; ++y) {
      const T* row = f.ptr<T>(y) + w.x;
      T m = 0;
      for (int x = 0; x < w.width; ++x) m = std::max(m, row[x]);
      if (m > best) {
        best = m;
        by = y;
      }
    }
    if (by >= 0) {
      const T* row = f.ptr<T>(by);
      for (int x = w.x; x < w.x + w.width; ++x)
        if (row[x] == best) {
          bx = x;
          break;
        }
    }
    out.blobs.emplace_back();
    if (bx < 0) continue;
    // Everything stays inside the window: a blob that reaches its edge, or whose refinement
    // would read beyond it, is "not found" and the caller searches the whole frame.
    const Region reg = flood<T>(f, bx, by, thr, bg, w, fs, s);
    const size_t before = out.blobs.size();
    out.blobs.pop_back();
    accept<T>(f, reg, noise, cfg, w, out);
    if (out.blobs.size() == before) {
      found[k] = true;
    } else {
      out.blobs.emplace_back();
    }
  }
}

// A fresh result in the caller's Detection, keeping the storage of its blob list: assigning a
// new Detection would free it and make every frame allocate again.
void reset(Detection& out, size_t blobs_capacity) {
  std::vector<Blob> blobs = std::move(out.blobs);
  blobs.clear();
  out = Detection{};
  out.blobs = std::move(blobs);
  out.blobs.reserve(blobs_capacity);  // allocates on the first frame only
}

}  // namespace

void detect_blobs(const cv::Mat& frame, const DetectorConfig& cfg, DetectScratch& scratch,
                  Detection& out) {
  // max_candidates + 1 accepted blobs end the scan (too_many).
  reset(out, static_cast<size_t>(std::max(cfg.max_candidates, 0)) + 2);
  if (frame.empty()) {
    out.check = FrameCheck::empty;
    return;
  }
  if (frame.channels() != 1 || (frame.depth() != CV_8U && frame.depth() != CV_16U)) {
    out.check = FrameCheck::bad_type;
    return;
  }
  if (frame.depth() == CV_8U)
    detect_t<std::uint8_t>(frame, cfg, scratch, out);
  else
    detect_t<std::uint16_t>(frame, cfg, scratch, out);
}

void detect_in_windows(const cv::Mat& frame, const DetectorConfig& cfg,
                       const std::vector<cv::Rect>& windows, double background_dn,
                       double noise_dn, double threshold_dn, DetectScratch& scratch,
                       Detection& out, std::vector<bool>& found) {
  reset(out, windows.size());  // one blob slot per window
  out.background_dn = background_dn;
  out.noise_dn = noise_dn;
  out.threshold_dn = threshold_dn;
  found.assign(windows.size(), false);
  if (frame.empty()) {
    out.check = FrameCheck::empty;
    return;
  }
  if (frame.channels() != 1 || (frame.depth() != CV_8U && frame.depth() != CV_16U)) {
    out.check = FrameCheck::bad_type;
    return;
  }
  if (frame.depth() == CV_8U)
    windows_t<std::uint8_t>(frame, cfg, windows, background_dn, noise_dn, threshold_dn, scratch, out, found);
  else
    windows_t<std::uint16_t>(frame, cfg, windows, background_dn, noise_dn, threshold_dn, scratch, out, found);
}

Eigen::Vector2d moment_centroid(const cv::Mat& frame, const cv::Rect& roi, double threshold_dn,
                                double background_dn) {
  double s = 0, sx = 0, sy = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const double v = frame.depth() == CV_8U ? frame.at<std::uint8_t>(y, x) : frame.at<std::uint16_t>(y, x);
      if (v <= threshold_dn) continue;
      s += v - background_dn;
      sx += (v - background_dn) * x;
      sy += (v - background_dn) * y;
    }
  return s > 0 ? Eigen::Vector2d(sx / s, sy / s) : Eigen::Vector2d(roi.x + roi.width / 2.0, roi.y + roi.height / 2.0);
}

}  // namespace rrr::vision
