#include "rrr/vision/online_gain.hpp"

#include <algorithm>
#include <cmath>

#include "photon_transfer_line.hpp"
#include "rrr/vision/detector.hpp"

namespace rrr::vision {

const char* to_string(OnlineGainState s) {
  switch (s) {
    case OnlineGainState::none: return "none";
    case OnlineGainState::estimating: return "estimating";
    case OnlineGainState::usable: return "usable";
  }
  return "?";
}

bool gain_disagrees(const OnlineGainResult& r, double given_e_per_dn, double given_rel_sigma) {
  if (!r.usable() || given_e_per_dn <= 0) return false;
  const double s = std::hypot(r.gain_rel_sigma * r.gain_e_per_dn, given_rel_sigma * given_e_per_dn);
  return std::abs(r.gain_e_per_dn - given_e_per_dn) > 3 * s;
}

namespace {

constexpr int kMaxCropSide = 2 * OnlineGain::kMaxCropHalfPx + 1;
constexpr int kMaxPixels =
    OnlineGain::kMaxMarkers * kMaxCropSide * kMaxCropSide + OnlineGain::kPatchPx * OnlineGain::kPatchPx;

// Distance from a point to the nearest pixel centre of a rectangle.
double distance_to(const cv::Rect& r, double u, double v) {
  const double du = std::max({double(r.x) - u, 0.0, u - double(r.x + r.width - 1)});
  const double dv = std::max({double(r.y) - v, 0.0, v - double(r.y + r.height - 1)});
  return std::hypot(du, dv);
}

}  // namespace

OnlineGain::OnlineGain(OnlineGainConfig cfg)
    : cfg_(cfg),
      s_(kMaxPixels),
      ss_(kMaxPixels),
      clipped_(kMaxPixels),
      closed_(kBins + 1),
      work_(kBins + 1) {
  crops_.reserve(kMaxMarkers + 1);
}

OnlineGain::~OnlineGain() = default;
OnlineGain::OnlineGain(const OnlineGain&) = default;
OnlineGain& OnlineGain::operator=(const OnlineGain&) = default;

void OnlineGain::restart() {
  open_ = false;
  n_ = 0;
  depth_ = -1;
  fs_dn_ = 0;
  since_fit_ = 0;
  std::fill(closed_.begin(), closed_.end(), detail::PtcPoint{});
  result_ = OnlineGainResult{};
}

// Within still_k_sigma of the segment's mean position, the sigma the larger of the predicted
// one and the scatter seen so far in the segment (the prediction is poor while the gain is
// unknown); the first frames, too few for a scatter, within first_tolerance_px.
bool OnlineGain::still_at(const Measurement& m) const {
  if (int(std::min<size_t>(m.marker.size(), kMaxMarkers)) != markers_) return false;
  const double n = double(n_);
  for (int k = 0; k < markers_; ++k) {
    const MarkerMeasurement& mk = m.marker[size_t(k)];
    if (mk.found != found_[k]) return false;
    if (!mk.found) continue;
    const double mu = sum_u_[k] / n, mv = sum_v_[k] / n;
    double tol = std::max(cfg_.first_tolerance_px, cfg_.still_k_sigma * mk.sigma_px);
    if (n_ >= 4) {
      const double var = (sum_uu_[k] - n * mu * mu + sum_vv_[k] - n * mv * mv) / (2 * (n - 1));
      tol = std::max(cfg_.min_tolerance_px, cfg_.still_k_sigma * std::max(mk.sigma_px, std::sqrt(std::max(var, 0.0))));
    }
    if (!(std::hypot(mk.p_image_px.x() - mu, mk.p_image_px.y() - mv) <= tol)) return false;
  }
  return true;
}

void OnlineGain::close_segment() {
  if (open_ && n_ >= 2) add_open_segment(closed_.data());
  open_ = false;
  n_ = 0;
}

// Crops about the identified markers and a background patch beside one of them, at a diagonal
// 6 spot sigmas out (inside the tracking windows, away from every marker).
bool OnlineGain::open_segment(const cv::Mat& frame, const Measurement& m, int sensor_bits) {
  const double fs = full_scale_dn(frame.depth(), sensor_bits);
  const cv::Rect image(0, 0, frame.cols, frame.rows);
  crops_.clear();
  markers_ = int(std::min<size_t>(m.marker.size(), kMaxMarkers));
  int offset = 0;
  double widest_sigma = 0;
  for (int k = 0; k < markers_; ++k) {
    const MarkerMeasurement& mk = m.marker[size_t(k)];
    found_[k] = mk.found;
    sum_u_[k] = sum_v_[k] = sum_uu_[k] = sum_vv_[k] = 0;
    if (!mk.found) continue;
    const int half = std::clamp(int(std::lround(cfg_.crop_k_sigma * mk.spot_sigma_px)), 3, kMaxCropHalfPx);
    const cv::Rect r(int(std::lround(mk.p_image_px.x())) - half, int(std::lround(mk.p_image_px.y())) - half,
                     2 * half + 1, 2 * half + 1);
    if ((r & image) != r) return false;
    crops_.push_back({r, offset});
    offset += r.area();
    widest_sigma = std::max(widest_sigma, mk.spot_sigma_px);
  }
  if (crops_.empty()) return false;
  const int n_crops = int(crops_.size());
  for (int c = 0; c < n_crops && int(crops_.size()) == n_crops; ++c) {
    const cv::Rect& cr = crops_[size_t(c)].r;
    const int d = std::max(cr.width / 2 + 2, int(std::ceil(6 * widest_sigma)));
    const int u = cr.x + cr.width / 2, v = cr.y + cr.height / 2;
    constexpr int kDiagonals[4][2] = {{1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
    for (const auto& [su, sv] : kDiagonals) {
      const int x0 = su > 0 ? u + d : u - d - kPatchPx + 1;
      const int y0 = sv > 0 ? v + d : v - d - kPatchPx + 1;
      const cv::Rect p(x0, y0, kPatchPx, kPatchPx);
      bool ok = (p & image) == p;
      for (int k = 0; ok && k < markers_; ++k) {
        const MarkerMeasurement& mk = m.marker[size_t(k)];
        ok = !mk.found || distance_to(p, mk.p_image_px.x(), mk.p_image_px.y()) >= 6 * widest_sigma;
      }
      for (int k = 0; ok && k < n_crops; ++k) ok = (p & crops_[size_t(k)].r).area() == 0;
      if (!ok) continue;
      crops_.push_back({p, offset});
      offset += p.area();
      break;
    }
  }
  if (int(crops_.size()) == n_crops) return false;  // no background patch
  std::fill_n(s_.begin(), offset, 0);
  std::fill_n(ss_.begin(), offset, 0);
  std::fill_n(clipped_.begin(), offset, 0);
  crop_px_ = offset;
  depth_ = frame.depth();
  fs_dn_ = fs;
  n_ = 0;
  open_ = true;
  ++result_.segments;
  return true;
}

bool OnlineGain::inside(const std::vector<cv::Rect>& readable) const {
  for (const Crop& c : crops_) {
    bool in = false;
    for (const cv::Rect& w : readable) in = in || (c.r & w) == c.r;
    if (!in) return false;
  }
  return true;
}

template <typename T>
void OnlineGain::accumulate(const cv::Mat& frame) {
  const auto fs = static_cast<std::uint32_t>(fs_dn_);
  for (const Crop& c : crops_) {
    int i = c.offset;
    for (int y = c.r.y; y < c.r.y + c.r.height; ++y) {
      const T* row = frame.ptr<T>(y) + c.r.x;
      for (int x = 0; x < c.r.width; ++x, ++i) {
        const std::uint32_t v = row[x];
        s_[size_t(i)] += v;
        ss_[size_t(i)] += std::uint64_t(v) * v;
        clipped_[size_t(i)] |= std::uint8_t(v == 0 || v >= fs);
      }
    }
  }
}

// The open segment's pixels into the points: the background patch's into the last one (the
// background's level, not binned: its noisy means would spread over neighbouring bins), the
// crops' pixels above the background's cut (photon_transfer.cpp's) into kBins levels.
void OnlineGain::add_open_segment(detail::PtcPoint* pts) const {
  if (n_ < 2) return;
  const double n = double(n_), dof = n - 1;
  const Crop& patch = crops_.back();
  auto stats = [&](int i, double& mean, double& var) {
    const double s = double(s_[size_t(i)]);
    mean = s / n;
    var = std::max(0.0, (double(ss_[size_t(i)]) - s * mean) / dof);
  };
  double bg_m = 0, bg_v = 0, bg_n = 0, mean = 0, var = 0;
  for (int i = patch.offset; i < patch.offset + patch.r.area(); ++i) {
    if (clipped_[size_t(i)]) continue;
    stats(i, mean, var);
    bg_m += mean;
    bg_v += var;
    bg_n += 1;
  }
  if (bg_n < 1) return;
  bg_m /= bg_n;
  bg_v = std::max(bg_v / bg_n, 1.0 / 12);
  const double cut = detail::signal_cut_dn(bg_m, bg_v, n);
  for (int i = patch.offset; i < patch.offset + patch.r.area(); ++i) {
    if (clipped_[size_t(i)]) continue;
    stats(i, mean, var);
    if (detail::in_background(mean, bg_m, cut)) pts[kBins].add(mean, var, dof);
  }
  for (int i = 0; i < patch.offset; ++i) {
    if (clipped_[size_t(i)]) continue;
    stats(i, mean, var);
    if (mean <= cut) continue;
    pts[std::min(kBins - 1, int(mean / fs_dn_ * kBins))].add(mean, var, dof);
  }
}

void OnlineGain::refit() {
  std::copy(closed_.begin(), closed_.end(), work_.begin());
  add_open_segment(work_.data());
  double signal_px = 0;
  for (int k = 0; k < kBins; ++k) signal_px += work_[size_t(k)].px;
  detail::PtcLine line;
  if (signal_px >= 50 && !detail::fit_ptc_line(work_.data(), work_.size(), 1.0 / 12, fs_dn_, line)) {
    result_.gain_e_per_dn = line.gain_e_per_dn;
    result_.gain_rel_sigma = line.gain_rel_sigma;
    result_.pixels = line.pixels;
  }
  const bool usable = result_.gain_e_per_dn > 0 && result_.gain_rel_sigma < cfg_.usable_rel_sigma &&
                      result_.frames >= cfg_.min_frames;
  result_.state = usable ? OnlineGainState::usable : OnlineGainState::estimating;
}

const OnlineGainResult& OnlineGain::update(const cv::Mat& frame, const Measurement& m, int sensor_bits, Motion motion,
                                           const std::vector<cv::Rect>* readable) {
  if (frame.empty() || frame.channels() != 1 || (frame.depth() != CV_8U && frame.depth() != CV_16U)) return result_;
  if (motion == Motion::moving || m.status == MeasureStatus::no_pose) {
    close_segment();
    return result_;
  }
  // Another depth or full scale: points of another sensor, open segment or closed.
  if (depth_ >= 0 && (frame.depth() != depth_ || full_scale_dn(frame.depth(), sensor_bits) != fs_dn_)) restart();
  if (open_ && motion == Motion::unknown && !still_at(m)) close_segment();
  if (!open_ && !open_segment(frame, m, sensor_bits)) return result_;
  if (readable && !inside(*readable)) return result_;
  if (frame.depth() == CV_8U)
    accumulate<std::uint8_t>(frame);
  else
    accumulate<std::uint16_t>(frame);
  for (int k = 0; k < markers_; ++k)
    if (found_[k]) {
      const double u = m.marker[size_t(k)].p_image_px.x(), v = m.marker[size_t(k)].p_image_px.y();
      sum_u_[k] += u;
      sum_v_[k] += v;
      sum_uu_[k] += u * u;
      sum_vv_[k] += v * v;
    }
  ++n_;
  ++result_.frames;
  if (result_.state == OnlineGainState::none) result_.state = OnlineGainState::estimating;
  if (++since_fit_ >= std::max(cfg_.fit_every_frames, 1)) {
    since_fit_ = 0;
    refit();
  }
  return result_;
}

}  // namespace rrr::vision
