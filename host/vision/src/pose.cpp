#include "rrr/vision/pose.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace rrr::vision {

const char* to_string(MeasureStatus s) {
  switch (s) {
    case MeasureStatus::ok: return "ok";
    case MeasureStatus::two_markers: return "two_markers";
    case MeasureStatus::no_pose: return "no_pose";
  }
  return "no_pose";
}

double Measurement::sigma_x_mm() const { return std::sqrt(covariance(0, 0)); }
double Measurement::sigma_y_mm() const { return std::sqrt(covariance(1, 1)); }
double Measurement::sigma_phi_rad() const { return std::sqrt(covariance(2, 2)); }
std::string Measurement::status_text() const {
  if (status == MeasureStatus::no_pose) return "no_pose: " + reason;
  return to_string(status);
}

Pose fit_rigid(const std::vector<Eigen::Vector2d>& l, const std::vector<Eigen::Vector2d>& p,
               double* residual_rms_mm) {
  const size_t n = l.size();
  Eigen::Vector2d lc(0, 0), pc(0, 0);
  for (size_t k = 0; k < n; ++k) {
    lc += l[k];
    pc += p[k];
  }
  lc /= double(n);
  pc /= double(n);
  double sdot = 0, scross = 0;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d a = l[k] - lc, b = p[k] - pc;
    sdot += a.dot(b);
    scross += a.x() * b.y() - a.y() * b.x();
  }
  const double phi = std::atan2(scross, sdot);
  Eigen::Matrix2d R;
  R << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  const Eigen::Vector2d t = pc - R * lc;
  if (residual_rms_mm) {
    double ss = 0;
    for (size_t k = 0; k < n; ++k) ss += (R * l[k] + t - p[k]).squaredNorm();
    *residual_rms_mm = std::sqrt(ss / double(n));
  }
  return {t.x(), t.y(), phi};
}

std::vector<int> canonical_marker_order(const std::vector<Eigen::Vector2d>& p) {
  if (p.size() != 3) throw std::invalid_argument("canonical_marker_order needs three points");
  // Side opposite vertex k joins the other two.
  std::vector<double> opp(3);
  for (int k = 0; k < 3; ++k) opp[size_t(k)] = (p[size_t((k + 1) % 3)] - p[size_t((k + 2) % 3)]).norm();
  std::vector<int> idx{0, 1, 2};
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return opp[size_t(a)] > opp[size_t(b)]; });
  return idx;
}

namespace {

constexpr double kTwoPi = 2 * 3.14159265358979323846;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

void fail(Measurement& m, const std::string& why) {
  m.status = MeasureStatus::no_pose;
  m.reason = why;
}

// Pose, residual and covariance from the identified markers.
void solve_pose(const VisionModel& model, Measurement& m) {
  std::vector<Eigen::Vector2d> l, p;
  std::vector<double> s;
  const double scale = mm_per_px(model.stage);
  for (size_t k = 0; k < m.marker.size(); ++k)
    if (m.marker[k].found) {
      l.push_back(model.stage.marker_layout_mm[k]);
      p.push_back(m.marker[k].p_stage_mm);
      s.push_back(std::max(m.marker[k].sigma_px, 1e-6) * scale);
    }
  m.markers = static_cast<int>(l.size());
  m.X_stage_platform = fit_rigid(l, p, &m.residual_rms_mm);
  // Linearised covariance (J^T W J)^-1 for independent isotropic marker errors.
  const double c = std::cos(m.X_stage_platform.phi_rad), sn = std::sin(m.X_stage_platform.phi_rad);
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < l.size(); ++k) {
    Eigen::Matrix<double, 2, 3> J;
    J << 1, 0, -(sn * l[k].x() + c * l[k].y()), 0, 1, c * l[k].x() - sn * l[k].y();
    N += J.transpose() * J / (s[k] * s[k]);
  }
  m.covariance = N.inverse();
  m.status = l.size() >= 3 ? MeasureStatus::ok : MeasureStatus::two_markers;
  m.reason.clear();
}

// Whether blobs i, j are layout markers a, b: their distance in the stage frame is the
// layout's within `tol_mm`.
bool side_matches(const std::vector<Eigen::Vector2d>& blob_stage_mm, const std::vector<Eigen::Vector2d>& layout_mm,
                  double tol_mm, size_t i, size_t j, size_t a, size_t b) {
  return std::abs((blob_stage_mm[i] - blob_stage_mm[j]).norm() - (layout_mm[a] - layout_mm[b]).norm()) < tol_mm;
}

// Where a match's rotation may lie: |remainder(phi - centre_rad, 2 pi)| <= half_width_rad.
struct PhiWindow {
  double centre_rad = 0, half_width_rad = kTwoPi;
  bool holds(double phi_rad) const { return std::abs(std::remainder(phi_rad - centre_rad, kTwoPi)) <= half_width_rad; }
};

// The stage calibration's rotation range, widened by the margin.
PhiWindow range_window(const VisionModel& model) {
  const double deg = kTwoPi / 360;
  return {0.5 * (model.stage.phi_min_deg + model.stage.phi_max_deg) * deg,
          0.5 * (model.stage.phi_max_deg - model.stage.phi_min_deg) * deg + model.config.phi_range_margin_rad};
}

// The layout matches found in one pass, sorted into tiers (see identify): how many there are in
// all, how many within the rotation range, and how many of those near the tracked phi; the last
// match of each tier.
template <class Match>
struct Matches {
  int all = 0, in_range = 0, near_track = 0;
  Match last{}, last_in_range{}, last_near_track{};
  void add(const Match& m, double phi_rad, const PhiWindow& range, const PhiWindow* track) {
    ++all;
    last = m;
    if (!range.holds(phi_rad)) return;
    ++in_range;
    last_in_range = m;
    if (!track || !track->holds(phi_rad)) return;
    ++near_track;
    last_near_track = m;
  }
  // The one match that is the plate, or nullptr (`count` says how many remain in question).
  const Match* pick(int& count) const {
    count = all;
    if (all == 1) return &last;  // the layout alone says which marker is which
    count = in_range;
    if (in_range == 1) return &last_in_range;
    if (in_range > 1 && near_track == 1) return &last_near_track;
    return nullptr;
  }
};

// Rotation of the layout onto blobs `match` (the closed form of fit_rigid).
double match_phi(const std::vector<Eigen::Vector2d>& ps, const std::vector<Eigen::Vector2d>& L, const size_t match[3]) {
  const Eigen::Vector2d lc = (L[0] + L[1] + L[2]) / 3.0, pc = (ps[match[0]] + ps[match[1]] + ps[match[2]]) / 3.0;
  double sdot = 0, scross = 0;
  for (size_t k = 0; k < 3; ++k) {
    const Eigen::Vector2d a = L[k] - lc, b = ps[match[k]] - pc;
    sdot += a.dot(b);
    scross += cross(a, b);
  }
  return std::atan2(scross, sdot);
}

// Three markers: the ordered blob triples whose three sides are the layout's and whose
// triangle has the layout's handedness (a mirror image never matches), each with the rotation
// it implies.
struct TriangleMatch {
  size_t blob[3] = {0, 0, 0};  // per layout entry
};
Matches<TriangleMatch> match_triangle(const std::vector<Eigen::Vector2d>& blob_stage_mm,
                                      const std::vector<Eigen::Vector2d>& layout_mm, double tol_mm,
                                      const PhiWindow& range, const PhiWindow* track) {
  const auto& L = layout_mm;
  const auto& ps = blob_stage_mm;
  const size_t nb = ps.size();
  const double hand = cross(L[1] - L[0], L[2] - L[0]);
  Matches<TriangleMatch> out;
  for (size_t i = 0; i < nb; ++i)
    for (size_t j = 0; j < nb; ++j) {
      if (j == i || !side_matches(ps, L, tol_mm, i, j, 0, 1)) continue;
      for (size_t k = 0; k < nb; ++k) {
        if (k == i || k == j || !side_matches(ps, L, tol_mm, i, k, 0, 2) || !side_matches(ps, L, tol_mm, j, k, 1, 2))
          continue;
        if (cross(ps[j] - ps[i], ps[k] - ps[i]) * hand <= 0) continue;
        const TriangleMatch m{{i, j, k}};
        out.add(m, match_phi(ps, L, m.blob), range, track);
      }
    }
  return out;
}

// Two markers: a blob pair whose distance is one of the layout's sides; its direction fixes
// which end is which up to 180 deg, settled by the orientation prior (within max_offset_rad),
// and on a symmetric plate by the range and the track as for three. Each match is blobs (i, j)
// as layout markers (a, b).
struct PairMatch {
  size_t blob_i = 0, blob_j = 0, marker_a = 0, marker_b = 0;
};
Matches<PairMatch> match_pair(const std::vector<Eigen::Vector2d>& blob_stage_mm,
                              const std::vector<Eigen::Vector2d>& layout_mm, double tol_mm, double phi_prior_rad,
                              double max_offset_rad, const PhiWindow& range, const PhiWindow* track) {
  const auto& L = layout_mm;
  const auto& ps = blob_stage_mm;
  const size_t nl = L.size(), nb = ps.size();
  Matches<PairMatch> out;
  for (size_t a = 0; a < nl; ++a)
    for (size_t b = a + 1; b < nl; ++b) {
      for (size_t i = 0; i < nb; ++i)
        for (size_t j = 0; j < nb; ++j) {
          if (i == j || !side_matches(ps, L, tol_mm, i, j, a, b)) continue;
          const Eigen::Vector2d dl = L[b] - L[a], dp = ps[j] - ps[i];
          const double phi = std::atan2(cross(dl, dp), dl.dot(dp));
          const double off = std::abs(std::remainder(phi - phi_prior_rad, kTwoPi));
          if (off > max_offset_rad) continue;
          out.add({i, j, a, b}, phi, range, track);
        }
    }
  return out;
}

// Identification: which blobs are which markers. A match the layout alone makes unique is
// taken. Of several, only those whose rotation lies within the stage's range (plus
// phi_range_margin_rad) can be the plate; of several still, when `tracking` (phi_prior is then
// the last pose's phi) the only one within track_max_phi_step_rad of it. Returns false (and
// sets the reason) when no unique assignment exists.
bool identify(const VisionModel& model, const std::vector<Blob>& blobs, double phi_prior, bool tracking,
              Measurement& m) {
  const auto& L = model.stage.marker_layout_mm;
  const size_t nl = L.size(), nb = blobs.size();
  const double tol = model.config.layout_tolerance_mm;
  const PhiWindow range = range_window(model);
  const PhiWindow track{phi_prior, model.config.track_max_phi_step_rad};
  const PhiWindow* near = tracking ? &track : nullptr;
  std::vector<Eigen::Vector2d> ps(nb), pu(nb);
  for (size_t i = 0; i < nb; ++i) {
    pu[i] = undistort_pixel(model.camera, blobs[i].p_image_px);
    ps[i] = pixel_to_stage(model.stage, pu[i]);
  }
  auto set_marker = [&](size_t k, size_t i) {
    auto& mk = m.marker[k];
    mk.found = true;
    mk.p_image_px = blobs[i].p_image_px;
    mk.p_undist_px = pu[i];
    mk.p_stage_mm = ps[i];
    mk.sigma_px = blobs[i].centroid_sigma_px;
    mk.flux_dn = blobs[i].flux_dn;
    mk.peak_dn = blobs[i].peak_dn;
    mk.spot_sigma_px = blobs[i].spot_sigma_px;
    mk.saturated = blobs[i].saturated;
  };
  auto none_in_range = [&](int all) {
    std::ostringstream o;
    o << "no layout match in the rotation range (" << all << " outside phi " << model.stage.phi_min_deg << ".."
      << model.stage.phi_max_deg << " deg)";
    fail(m, o.str());
    return false;
  };
  if (nl == 3 && nb >= 3) {
    const auto tri = match_triangle(ps, L, tol, range, near);
    int count = 0;
    if (const TriangleMatch* t = tri.pick(count)) {
      for (size_t k = 0; k < 3; ++k) set_marker(k, t->blob[k]);
      return true;
    }
    if (count > 1) {
      fail(m, "ambiguous (" + std::to_string(count) + " layout matches)");
      return false;
    }
    if (tri.all > 0) return none_in_range(tri.all);
  }
  if (nb < 2) {
    fail(m, "fewer than two markers");
    return false;
  }
  const auto pairs = match_pair(ps, L, tol, phi_prior, model.config.max_phi_offset_rad, range, near);
  int count = 0;
  if (const PairMatch* p = pairs.pick(count)) {
    set_marker(p->marker_a, p->blob_i);
    set_marker(p->marker_b, p->blob_j);
    return true;
  }
  if (count > 1) {
    fail(m, "ambiguous (" + std::to_string(count) + " marker pairs match)");
    return false;
  }
  if (pairs.all > 0) return none_in_range(pairs.all);
  fail(m, "no layout match (" + std::to_string(nb) + " blobs)");
  return false;
}

std::string rejected_text(const Detection& d) {
  std::ostringstream o;
  o << d.rejected() << " rejected: " << d.rejected_small << " small, " << d.rejected_large
    << " large, " << d.rejected_shape << " elongated, " << d.rejected_edge << " at edge";
  return o.str();
}

bool frame_ok(const cv::Mat& frame, const VisionModel& model, Measurement& m) {
  if (frame.empty()) {
    fail(m, "empty frame");
    return false;
  }
  if (frame.channels() != 1 || (frame.depth() != CV_8U && frame.depth() != CV_16U)) {
    fail(m, "not a mono 8- or 16-bit image");
    return false;
  }
  if (frame.cols != model.camera.image_width || frame.rows != model.camera.image_height) {
    fail(m, "image is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                ", camera calibration is " + std::to_string(model.camera.image_width) + "x" +
                std::to_string(model.camera.image_height));
    return false;
  }
  return true;
}

void remember(const Measurement& m, MeasureState& st) {
  if (m.status == MeasureStatus::no_pose || m.markers < 3) {
    st.have_track = false;  // a partial view re-searches the whole frame next time
    return;
  }
  st.have_track = true;
  st.last_px.resize(m.marker.size());
  for (size_t k = 0; k < m.marker.size(); ++k) st.last_px[k] = m.marker[k].p_image_px;
  st.last_phi_rad = m.X_stage_platform.phi_rad;
}

bool try_track(const cv::Mat& frame, const VisionModel& model, MeasureState& st, Measurement& m) {
  tracking_windows(model.config, st, st.windows);
  detect_in_windows(frame, model.config.detector, st.windows, st.background_dn, st.noise_dn,
                    st.threshold_dn, st.scratch, st.detection, st.found);
  for (bool f : st.found)
    if (!f) return false;
  // The windows hold one blob each; they must still form the plate, in the same order.
  Measurement t = m;
  if (!identify(model, st.detection.blobs, st.last_phi_rad, true, t)) return false;
  for (size_t k = 0; k < t.marker.size(); ++k)
    if ((t.marker[k].p_image_px - st.detection.blobs[k].p_image_px).norm() > 1e-9) return false;
  m = t;
  m.blobs = static_cast<int>(st.detection.blobs.size());
  m.rejected = 0;
  m.tracked = true;
  return true;
}

}  // namespace

void tracking_windows(const MeasureConfig& config, const MeasureState& st, std::vector<cv::Rect>& windows) {
  windows.clear();
  if (!st.have_track) return;
  const int h = config.track_half_window_px;
  for (const auto& p : st.last_px)
    windows.emplace_back(static_cast<int>(std::lround(p.x())) - h, static_cast<int>(std::lround(p.y())) - h,
                         2 * h + 1, 2 * h + 1);
}

Measurement measure_frame(const cv::Mat& frame, const VisionModel& model, MeasureState& st, bool track) {
  Measurement m;
  m.marker.assign(model.stage.marker_layout_mm.size(), MarkerMeasurement{});
  if (!frame_ok(frame, model, m)) {
    st.have_track = false;
    return m;
  }
  if (track && st.have_track && st.last_px.size() == m.marker.size() && try_track(frame, model, st, m)) {
    m.threshold_dn = st.threshold_dn;
    m.background_dn = st.background_dn;
    m.noise_dn = st.noise_dn;
    solve_pose(model, m);
    remember(m, st);
    return m;
  }
  for (auto& mk : m.marker) mk = MarkerMeasurement{};
  Detection& d = st.detection;
  detect_blobs(frame, model.config.detector, st.scratch, d);
  m.threshold_dn = st.threshold_dn = d.threshold_dn;
  m.background_dn = st.background_dn = d.background_dn;
  m.noise_dn = st.noise_dn = d.noise_dn;
  m.blobs = static_cast<int>(d.blobs.size());
  if (d.check == FrameCheck::saturated) {
    fail(m, "saturated frame");
  } else if (d.too_many) {
    fail(m, "too many blobs (over " + std::to_string(model.config.detector.max_candidates) + ")");
  } else if (d.bright_regions == 0) {
    fail(m, "no blobs above threshold");
  } else if (d.blobs.empty()) {
    fail(m, "no marker-like blobs (" + rejected_text(d) + ")");
  } else {
    const bool tracking = track && st.have_track;
    const double prior = tracking ? st.last_phi_rad : model.config.phi_prior_rad;
    if (identify(model, d.blobs, prior, tracking, m)) solve_pose(model, m);
  }
  m.rejected = d.bright_regions - m.markers;
  remember(m, st);
  return m;
}

}  // namespace rrr::vision
