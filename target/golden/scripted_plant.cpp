#include "scripted_plant.hpp"

namespace rrr::golden {

namespace {

int32_t noise(uint32_t& lcg, int32_t amp) noexcept {
  lcg = lcg * 1664525u + 1013904223u;  // unsigned: wraps by design
  if (amp <= 0) return 0;
  const auto span = static_cast<uint32_t>(2 * amp + 1);
  return static_cast<int32_t>((lcg >> 8) % span) - amp;
}

int32_t error_of(int32_t base, int32_t c, int32_t slope_ppm) noexcept {
  return core::add_sat_i32(base, core::sat_i32(int64_t{c} * slope_ppm / 1000000));
}

}  // namespace

void plant_step(ScriptedPlant& p, const core::Outputs& out, uint64_t t, core::Inputs& next) noexcept {
  const PlantScript& s = p.script;
  bool still = true;
  for (unsigned i = 0; i < 3; ++i) {
    const int32_t gap = core::bam_diff(out.setpoint[i], p.encoder[i]);
    int32_t move = gap / (1 << s.lag_shift);
    if (move == 0) move = gap;
    p.encoder[i] = p.encoder[i] + core::Bam32::from_signed(move);
    still = still && core::abs_sat_i32(gap) < s.still_bam;
  }
  // At rest on the goal the platform sits at the commanded pose plus the model error; while
  // moving it is somewhere else (here: still where it was), which a frame exposed then shows.
  if (still && out.phase != core::Phase::moving) {
    const core::PoseFx c = out.commanded;
    p.realized = {core::add_sat_i32(c.x_nm, error_of(s.bias.x_nm, c.y_nm, s.slope_ppm)),
                  core::add_sat_i32(c.y_nm, error_of(s.bias.y_nm, c.x_nm, -s.slope_ppm)),
                  core::add_sat_i32(c.phi_bam, error_of(s.bias.phi_bam, c.x_nm, s.slope_ppm / 100))};
  }
  next.t_us = t;
  next.encoder = p.encoder;
  next.has_measurement = false;
  if (!p.frame_pending && t >= p.next_exposure_us) {
    p.pending.t_capture_us = t;
    p.pending.pose = {core::add_sat_i32(p.realized.x_nm, noise(p.lcg, s.noise_nm)),
                      core::add_sat_i32(p.realized.y_nm, noise(p.lcg, s.noise_nm)),
                      core::add_sat_i32(p.realized.phi_bam, noise(p.lcg, s.noise_bam))};
    uint64_t delay = s.latency_us;
    if (t >= s.extra_delay_from_us && t < s.extra_delay_until_us) delay += s.extra_delay_us;
    p.pending_delivery_us = t + delay;
    p.frame_pending = true;
    p.next_exposure_us = t + s.frame_period_us;
  }
  if (p.frame_pending && t >= p.pending_delivery_us) {
    p.frame_pending = false;
    if (!(t >= s.blackout_from_us && t < s.blackout_until_us)) {
      next.has_measurement = true;
      next.measurement = p.pending;
    }
  }
}

}  // namespace rrr::golden
