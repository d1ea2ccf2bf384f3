#include "rrr/vision/detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>


#include "scan_kernels.hpp"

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

// Index of the first pixel above `thr` in row[0, n), or n; the vector loop (scan_kernels.hpp:
// four vectors per test, at memory speed) or the scalar one.
template <typename T>
int first_above(const T* row, int n, int thr, bool vector_code) {
  return vector_code ? kernels::first_above(row, n, thr) : kernels::scalar::first_above(row, n, thr);
}

template <typename T>
T window_max(const cv::Mat& f, const cv::Rect& w, bool vector_code) {
  const T* top_left = f.ptr<T>(w.y) + w.x;
  const long stride_px = static_cast<long>(f.step1());
  return vector_code ? kernels::window_max(top_left, stride_px, w.width, w.height)
                     : kernels::scalar::window_max(top_left, stride_px, w.width, w.height);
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
  // 16-bit: the samples are gathered with a histogram of their high bytes, whose block of 256
  // counts holding the median then bounds every window of the clipped passes below: within
  // +-150 counts of the median (pass 0 +-6, then 5 sigma of the pass before, and a sigma is no
  // larger than its window's half-width: 6 -> 30 -> 150). One histogram of the three blocks
  // about it gives the median and every pass's sums exactly (integer sums: the same figures as
  // summing the samples one by one, as a sort would), with no sort and no pass over the samples
  // per window.
  s.samples.clear();
  std::uint32_t high[256] = {};
  std::uint32_t at_full_scale = 0;
  const int fs = static_cast<int>(full_scale_dn);
  for (int y = 8; y < f.rows; y += 16) {
    const T* row = f.ptr<T>(y);
    for (int x = 8; x < f.cols; x += 16) {
      const int v = row[x];
      s.samples.push_back(v);
      ++high[v >> 8];
      at_full_scale += v >= fs;
    }
  }
  if (s.samples.empty()) {
    median = noise = saturated_fraction = 0;
    return;
  }
  const auto n = s.samples.size();
  saturated_fraction = static_cast<double>(at_full_scale) / static_cast<double>(n);
  std::size_t below = 0;  // samples under the median's block
  int block = 0;
  while (below + high[block] <= n / 2) below += high[block++];
  const int base = 256 * (block - 1);  // the fine histogram: blocks block-1 .. block+1
  std::uint32_t fine[768] = {};
  for (int v : s.samples)
    if (static_cast<unsigned>(v - base) < 768u) ++fine[v - base];
  std::size_t rank = below - (block > 0 ? high[block - 1] : 0);
  int med = 0;
  while ((rank += fine[med]) <= n / 2) ++med;
  median = base + med;
  double lo = median - 6, hi = median + 6;
  for (int pass = 0; pass < 3; ++pass) {
    double acc = 0, acc2 = 0;
    std::size_t m = 0;
    for (int v = std::max(base, int(std::ceil(lo))); v <= std::min(base + 767, int(std::floor(hi))); ++v) {
      const std::uint32_t c = fine[v - base];
      m += c;
      acc += double(c) * v;
      acc2 += double(c) * (double(v) * v);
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

// 8-connected flood fill of pixels above thr from (sx, sy), limited to `lim`. The visited map
// has a border of one cell about `lim` marked "outside", so a neighbour needs one look-up, not a
// bounds test; pixels are visited in the same order either way.
template <typename T>
Region flood(const cv::Mat& f, int seed_x, int seed_y, double thr, double bg, const cv::Rect& lim,
             double fs, DetectScratch& s) {
  constexpr unsigned char kOpen = 0, kSeen = 1, kOutside = 2;
  Region r;
  const int vw = lim.width + 2;
  s.visited.assign(static_cast<size_t>(vw) * static_cast<size_t>(lim.height + 2), kOpen);
  std::fill_n(s.visited.begin(), vw, kOutside);
  std::fill_n(s.visited.end() - vw, vw, kOutside);
  for (int k = 1; k <= lim.height; ++k) s.visited[size_t(k) * vw] = s.visited[size_t(k) * vw + vw - 1] = kOutside;
  const T* px = f.ptr<T>(0);
  const long stride_px = static_cast<long>(f.step1());
  auto cell = [&](int x, int y) { return static_cast<long>(y - lim.y + 1) * vw + (x - lim.x + 1); };
  s.stack.clear();
  s.stack.emplace_back(seed_x, seed_y);
  s.visited[size_t(cell(seed_x, seed_y))] = kSeen;
  r.x0 = r.x1 = seed_x;
  r.y0 = r.y1 = seed_y;
  while (!s.stack.empty()) {
    const auto [x, y] = s.stack.back();
    s.stack.pop_back();
    const double v = px[y * stride_px + x];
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
    const long c = cell(x, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        unsigned char& m = s.visited[size_t(c + dy * vw + dx)];
        if (m == kOutside) {
          if (nx >= 0 && ny >= 0 && nx < f.cols && ny < f.rows && px[ny * stride_px + nx] > thr) r.touches_window = true;
          continue;
        }
        if (m == kSeen) continue;
        m = kSeen;
        if (px[ny * stride_px + nx] > thr) s.stack.emplace_back(nx, ny);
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
                       double amplitude_dn, double noise_var, double inv_gain, int iterations, bool vector_code,
                       std::vector<double>& window_dn, SpotFit& fit) {
  constexpr int kMaxN = 128, kMaxLanes = 32;
  const int n = 2 * half_px + 1;
  if (n > kMaxN) return false;
  // The window, background removed, once for every iteration: rows padded with zeros to whole
  // vectors (as are gx and dx), so the vector code has no remainder.
  const int lanes = vector_code ? std::min(kernels::fit_lanes(), kMaxLanes) : 1;
  const long stride = (n + lanes - 1) / lanes * lanes;
  window_dn.assign(static_cast<size_t>(stride) * static_cast<size_t>(n), 0.0);
  for (int r = 0; r < n; ++r) {
    const T* row = f.ptr<T>(jy - half_px + r) + (jx - half_px);
    double* out = window_dn.data() + r * stride;
    for (int c = 0; c < n; ++c) out[c] = row[c] - background_dn;
  }
  // Per column / row; zero beyond n (the vector code's padding).
  double gx[kMaxN + kMaxLanes] = {}, dx[kMaxN + kMaxLanes] = {}, gy[kMaxN + kMaxLanes] = {}, dy[kMaxN + kMaxLanes] = {};
  for (int it = 0; it < iterations; ++it) {
    const double is2 = 1.0 / (sigma_px * sigma_px);
    for (int k = 0; k < n; ++k) {
      dx[k] = jx - half_px + k - fit.cx;
      dy[k] = jy - half_px + k - fit.cy;
    }
    if (vector_code) {
      kernels::gaussian_profile(dx, n, is2, gx);
      kernels::gaussian_profile(dy, n, is2, gy);
    } else {
      kernels::scalar::gaussian_profile(dx, n, is2, gx);
      kernels::scalar::gaussian_profile(dy, n, is2, gy);
    }
    const kernels::FitWindow window{gx, dx, gy, dy, window_dn.data(), stride, n, amplitude_dn, noise_var, inv_gain};
    const kernels::FitSums sums = vector_code ? kernels::fit_sums(window) : kernels::scalar::fit_sums(window);
    const double amp_num = sums.amp_num, amp_den = sums.amp_den;  // weighted least squares of the amplitude
    const double score_x = sums.score_x, score_y = sums.score_y;  // the score in the centre
    double slope_x = sums.slope_x, slope_y = sums.slope_y;        // its slope (Gauss-Newton)
    fit.fisher_x = sums.fisher_x;
    fit.fisher_y = sums.fisher_y;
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
            const cv::Rect& bounds, DetectScratch& s, Blob& b) {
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
                            inv_gain, cfg.refine_iterations, cfg.vector_scan, s.fit_window_dn, fit))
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
            const cv::Rect& bounds, DetectScratch& s, Detection& out) {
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
  if (!refine<T>(f, reg, noise, cfg, bounds, s, b)) {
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
      x += first_above(row + x, f.cols - x, thr, cfg.vector_scan);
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
      accept<T>(f, reg, noise, cfg, cv::Rect(0, 0, f.cols, f.rows), s, out);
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
    // Brightest pixel of the window, then its region: the first pixel at the window's maximum,
    // row by row (the first row holding it, the first column there).
    int bx = -1, by = -1;
    if (!w.empty()) {
      const int best = window_max<T>(f, w, cfg.vector_scan);
      for (int y = w.y; best > thr && y < w.y + w.height; ++y) {
        const int x = first_above(f.ptr<T>(y) + w.x, w.width, best - 1, cfg.vector_scan);
        if (x < w.width) {
          bx = w.x + x;
          by = y;
          break;
        }
      }
    }
    out.blobs.emplace_back();
    if (bx < 0) continue;
    // Everything stays inside the window: a blob that reaches its edge, or whose refinement
    // would read beyond it, is "not found" and the caller searches the whole frame.
    const Region reg = flood<T>(f, bx, by, thr, bg, w, fs, s);
    const size_t before = out.blobs.size();
    out.blobs.pop_back();
    accept<T>(f, reg, noise, cfg, w, s, out);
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

const char* detector_vector_code() { return kernels::vector_target(); }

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
