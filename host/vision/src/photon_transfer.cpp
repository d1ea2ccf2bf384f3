#include "rrr/vision/photon_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "photon_transfer_line.hpp"
#include "rrr/vision/detector.hpp"

namespace rrr::vision {
namespace {

struct PixelStats {
  double mean_dn;
  double var_dn2;  // unbiased sample variance over the frames
};

template <typename T>
void pixel_stats(const std::vector<cv::Mat>& frames, double fs, std::vector<PixelStats>& out) {
  const int rows = frames[0].rows, cols = frames[0].cols;
  const double n = double(frames.size());
  out.reserve(size_t(rows) * size_t(cols));
  std::vector<const T*> row(frames.size());
  for (int y = 0; y < rows; ++y) {
    for (size_t f = 0; f < frames.size(); ++f) row[f] = frames[f].ptr<T>(y);
    for (int x = 0; x < cols; ++x) {
      double s = 0, ss = 0;
      bool clipped = false;
      for (size_t f = 0; f < frames.size(); ++f) {
        const double v = row[f][x];
        clipped = clipped || v <= 0 || v >= fs;
        s += v;
        ss += v * v;
      }
      if (clipped) continue;
      const double m = s / n;
      out.push_back({m, std::max(0.0, (ss - s * m) / (n - 1))});
    }
  }
}

// Why the frames cannot be used, or empty.
std::string frames_problem(const std::vector<cv::Mat>& frames) {
  if (frames.size() < 2) return "photon transfer needs at least 2 frames of the static scene";
  for (const auto& f : frames)
    if (f.empty() || f.channels() != 1 || (f.depth() != CV_8U && f.depth() != CV_16U) ||
        f.size() != frames[0].size() || f.depth() != frames[0].depth()) {
      return "photon transfer needs mono 8- or 16-bit frames of one size and depth";
    }
  return {};
}

// The background: most pixels of a frame of LEDs. Its mode is the median of the means; its
// pixels (means within 6 sigma of the mean's noise) form one point of the line. Binning them by
// their noisy means instead would spread the one level over neighbouring bins at the
// background's variance and flatten the line there.
struct Background {
  double mean_dn, var_dn2;
  double cut_dn;  // above it, a pixel is signal
};

Background find_background(const std::vector<PixelStats>& px, size_t n_frames) {
  std::vector<double> tmp;
  tmp.reserve(px.size());
  for (const auto& p : px) tmp.push_back(p.mean_dn);
  std::nth_element(tmp.begin(), tmp.begin() + long(tmp.size() / 2), tmp.end());
  const double bg_mean = tmp[tmp.size() / 2];
  tmp.clear();
  for (const auto& p : px)
    if (std::abs(p.mean_dn - bg_mean) < 3) tmp.push_back(p.var_dn2);  // first look: near the mode
  if (tmp.empty()) tmp.push_back(0.25);
  std::nth_element(tmp.begin(), tmp.begin() + long(tmp.size() / 2), tmp.end());
  const double bg_var = std::max(tmp[tmp.size() / 2], 1.0 / 12);
  return {bg_mean, bg_var, detail::signal_cut_dn(bg_mean, bg_var, double(n_frames))};
}

// The points of the line: 64 bins of the signal's levels above the cut, then the background's
// one point last. `signal_px` counts the signal pixels, `hi_dn` is the highest level.
std::vector<detail::PtcPoint> level_points(const std::vector<PixelStats>& px, const Background& bgd, double dof,
                                           int& signal_px, double& hi_dn) {
  detail::PtcPoint bg;
  hi_dn = bgd.cut_dn;
  for (const auto& p : px)
    if (p.mean_dn <= bgd.cut_dn) {
      if (detail::in_background(p.mean_dn, bgd.mean_dn, bgd.cut_dn)) bg.add(p.mean_dn, p.var_dn2, dof);
    } else {
      hi_dn = std::max(hi_dn, p.mean_dn);
    }
  constexpr int kBins = 64;
  std::vector<detail::PtcPoint> bins(kBins);
  const double width = (hi_dn - bgd.cut_dn) / kBins;
  signal_px = 0;
  if (width > 0)
    for (const auto& p : px)
      if (p.mean_dn > bgd.cut_dn) {
        const int k = std::min(kBins - 1, int((p.mean_dn - bgd.cut_dn) / width));
        bins[size_t(k)].add(p.mean_dn, p.var_dn2, dof);
        ++signal_px;
      }
  bins.push_back(bg);
  return bins;
}

}  // namespace

GainEstimate estimate_gain_photon_transfer(const std::vector<cv::Mat>& frames, int sensor_bits) {
  GainEstimate g;
  g.frames = int(frames.size());
  g.reason = frames_problem(frames);
  if (!g.reason.empty()) return g;
  const double fs = full_scale_dn(frames[0].depth(), sensor_bits);
  std::vector<PixelStats> px;
  if (frames[0].depth() == CV_8U)
    pixel_stats<std::uint8_t>(frames, fs, px);
  else
    pixel_stats<std::uint16_t>(frames, fs, px);
  if (px.size() < 100) {
    g.reason = "photon transfer: fewer than 100 unclipped pixels";
    return g;
  }
  const Background bgd = find_background(px, frames.size());
  int signal_px = 0;
  double hi_dn = 0;
  const double dof = double(frames.size() - 1);
  const std::vector<detail::PtcPoint> bins = level_points(px, bgd, dof, signal_px, hi_dn);
  if (signal_px < 50 || hi_dn - bgd.mean_dn < 10 * std::sqrt(bgd.var_dn2)) {
    g.reason = "photon transfer: no spread of levels (" + std::to_string(signal_px) +
               " pixels above the background): the scene needs its LEDs on";
    return g;
  }
  detail::PtcLine line;
  if (const char* why = detail::fit_ptc_line(bins.data(), bins.size(), bgd.var_dn2, fs, line)) {
    g.reason = why;
    return g;
  }
  g.ok = true;
  g.gain_e_per_dn = line.gain_e_per_dn;
  g.gain_rel_sigma = line.gain_rel_sigma;
  g.offset_var_dn2 = line.offset_var_dn2;
  g.mean_min_dn = line.mean_min_dn;
  g.mean_max_dn = line.mean_max_dn;
  g.pixels = line.pixels;
  return g;
}

}  // namespace rrr::vision

namespace rrr::vision::detail {

// Weights: the inverse variance of each point's mean variance, 2 var^2 / dof, from the line of
// the previous pass.
const char* fit_ptc_line(const PtcPoint* points, std::size_t n, double background_var_dn2, double fs, PtcLine& out) {
  if (n == 0) return "photon transfer: too few levels for a line";
  const PtcPoint& bg = points[n - 1];
  double a = bg.dof > 0 ? bg.sv / bg.dof : background_var_dn2, b = 0;
  double info_b = 0;
  int used_px = 0;
  double mmin = 0, mmax = 0;
  int above_1dn = 0;  // points whose variance is at least 1 DN^2
  for (std::size_t i = 0; i < n; ++i) above_1dn += points[i].px >= 3 && points[i].sv / points[i].dof >= 1.0;
  for (int pass = 0; pass < 4; ++pass) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    used_px = 0;
    mmin = 1e300;
    mmax = -1e300;
    for (std::size_t i = 0; i < n; ++i) {
      const PtcPoint& bn = points[i];
      if (bn.px < 3) continue;
      const double x = bn.sm / bn.dof, y = bn.sv / bn.dof;
      const double pred = pass == 0 ? y : std::max(a + b * x, 1e-6);
      // Within 4 sigma of full scale some frames would clip unseen: the variance is short there.
      if (x + 4 * std::sqrt(std::max(pred, 0.0)) >= fs || x - 4 * std::sqrt(std::max(pred, 0.0)) <= 0) continue;
      // Below 1 DN of noise the quantisation makes the variance a step function of the level,
      // not the line (an 8-bit background at 0.4 DN): such points are left out when the line
      // has enough above them, and otherwise keep the weight of a 1 DN^2 one, no more.
      if (pass > 0 && pred < 1.0 && above_1dn >= 8) continue;
      const double wv = std::max(pred, 1.0);
      const double w = bn.dof / (2 * wv * wv);
      sw += w;
      sx += w * x;
      sy += w * y;
      sxx += w * x * x;
      sxy += w * x * y;
      used_px += int(bn.px);
      mmin = std::min(mmin, x);
      mmax = std::max(mmax, x);
    }
    const double det = sw * sxx - sx * sx;
    if (!(det > 0)) return "photon transfer: too few levels for a line";
    b = (sw * sxy - sx * sy) / det;
    a = (sy - b * sx) / sw;
    info_b = det / sw;  // 1 / var(b)
  }
  if (!(b > 0)) return "photon transfer: the variance does not grow with the level";
  out.gain_e_per_dn = 1 / b;
  out.gain_rel_sigma = 1 / std::sqrt(info_b) / b;
  out.offset_var_dn2 = a;
  out.mean_min_dn = mmin;
  out.mean_max_dn = mmax;
  out.pixels = used_px;
  return nullptr;
}

}  // namespace rrr::vision::detail
