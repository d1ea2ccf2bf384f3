#include "rrr/core/kinematics.hpp"

#include "rrr/core/trig.hpp"

namespace rrr::core {

const char* to_string(ModelStatus s) noexcept {
  switch (s) {
    case ModelStatus::ok: return "ok";
    case ModelStatus::bad_length: return "bad_length";
    case ModelStatus::bad_elbow: return "bad_elbow";
    case ModelStatus::cannot_assemble: return "cannot_assemble";
    case ModelStatus::bad_backlash: return "bad_backlash";
  }
  return "unknown";
}

namespace {

bool length_ok(int32_t v) noexcept { return v > 0 && v <= kMaxLengthNm; }

// Q30 cosine times a length in nm (< 2^29): product < 2^59, rounded to nm.
int64_t scale_q30(int64_t len_nm, int32_t q30) noexcept { return rshift_round(len_nm * q30, 30); }

bool chain_ik(const PreparedChain& c, const PoseFx& pose, Bam32& theta, int32_t& elbow_nm) noexcept {
  const CosSinQ30 cs = cos_sin(c.beta + Bam32::from_signed(pose.phi_bam));
  const int64_t px = int64_t{pose.x_nm} + scale_q30(c.h_nm, cs.cos_q30) - c.ax_nm;
  const int64_t py = int64_t{pose.y_nm} + scale_q30(c.h_nm, cs.sin_q30) - c.ay_nm;
  const int64_t reach = c.a_nm + c.b_nm;
  // |px|, |py| <= a + b <= 2^30 from here on, so rho^2 <= 2^61.
  if (px > reach || px < -reach || py > reach || py < -reach) return false;
  const int64_t rho2 = px * px + py * py;
  if (rho2 > c.reach_max2_nm2 || rho2 < c.reach_min2_nm2 || rho2 == 0) return false;
  const int64_t rho = isqrt_round(static_cast<uint64_t>(rho2));
  const int64_t n = rho2 + c.a2_minus_b2_nm2;      // |n| < 2^62
  const int64_t l = div_round(n, 2 * rho);          // |l| <= a (to rounding)
  int64_t e2 = c.a_nm * c.a_nm - l * l;
  if (e2 < 0) e2 = 0;                               // rounding at the reach boundary
  const int64_t e = isqrt_round(static_cast<uint64_t>(e2));
  const Bam32 psi = atan2_bam(py, px);
  const Bam32 gamma = atan2_bam(e, l);
  const Bam32 stage = c.elbow > 0 ? psi + gamma : psi - gamma;
  theta = stage - c.zero_offset;
  elbow_nm = static_cast<int32_t>(e);
  return true;
}

}  // namespace

ModelStatus prepare_model(const ModelFx& in, PreparedModel& out) noexcept {
  PreparedModel m;
  int64_t h_sum = 0;
  for (unsigned i = 0; i < 3; ++i) {
    const ChainFx& c = in.chains[i];
    if (!length_ok(c.a_nm) || !length_ok(c.b_nm) || !length_ok(c.h_nm) || !length_ok(c.d_nm)) {
      return ModelStatus::bad_length;
    }
    if (c.elbow != 1 && c.elbow != -1) return ModelStatus::bad_elbow;
    if (c.backlash_bam < 0 || c.backlash_bam > kMaxBacklashBam) return ModelStatus::bad_backlash;
    const CosSinQ30 ca = cos_sin(c.alpha);
    PreparedChain& p = m.chains[i];
    p.a_nm = c.a_nm;
    p.b_nm = c.b_nm;
    p.h_nm = c.h_nm;
    p.ax_nm = scale_q30(c.d_nm, ca.cos_q30);
    p.ay_nm = scale_q30(c.d_nm, ca.sin_q30);
    p.a2_minus_b2_nm2 = p.a_nm * p.a_nm - p.b_nm * p.b_nm;
    p.reach_max2_nm2 = (p.a_nm + p.b_nm) * (p.a_nm + p.b_nm);
    p.reach_min2_nm2 = (p.a_nm - p.b_nm) * (p.a_nm - p.b_nm);
    p.beta = c.beta;
    p.zero_offset = c.zero_offset;
    p.elbow = c.elbow;
    p.half_backlash_bam = (c.backlash_bam + 1) / 2;
    h_sum += c.h_nm;
  }
  m.mean_h_nm = static_cast<int32_t>(div_round(h_sum, 3));
  m.valid = true;
  if (inverse_kinematics(m, PoseFx{}).status != IkStatus::ok) return ModelStatus::cannot_assemble;
  out = m;
  return ModelStatus::ok;
}

IkFx inverse_kinematics(const PreparedModel& model, const PoseFx& pose) noexcept {
  IkFx r;
  if (!model.valid) return r;
  for (unsigned i = 0; i < 3; ++i) {
    if (!chain_ik(model.chains[i], pose, r.theta[i], r.elbow_nm[i])) {
      r.theta = {};
      r.elbow_nm = {};
      r.status = IkStatus::unreachable;
      r.chain = static_cast<int8_t>(i + 1);
      return r;
    }
  }
  r.status = IkStatus::ok;
  return r;
}

}  // namespace rrr::core
