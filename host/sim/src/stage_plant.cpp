#include "rrr/sim/stage_plant.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "rrr/convert/convert.hpp"

namespace rrr::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586476925;
using convert::rad_from_counts;

// The plant's angles are finite unless the simulation itself broke: then stop, loudly.
int32_t counts_from(double rad) { return convert::or_throw(convert::counts_from_rad(rad), "plant angle"); }

Joints link_angles(const PlantState& s) { return {s.drives[0].link_rad, s.drives[1].link_rad, s.drives[2].link_rad}; }

// The geometry with each follower rod as long as its joint play leaves it.
StageModel with_rod_play(StageModel g, const std::array<double, 3>& play_mm) {
  for (int i = 0; i < 3; ++i) g.chains[i].b_mm += play_mm[i];
  return g;
}

// One drive over one servo period: the position loop (second order, speed-limited) with Coulomb
// friction of the size of the dead band when there is one.
void step_drive(DriveState& x, const DriveParams& d, double period_s) {
  const double dt = period_s / d.substeps;
  const double wn = kTwoPi * d.bandwidth_hz;
  const double speed_before = x.speed_rad_s;
  for (int k = 0; k < d.substeps; ++k) {
    const double err = x.setpoint_rad - x.motor_rad;
    double friction = 0;
    if (d.dead_band_rad > 0) {
      if (x.stuck) {
        if (std::abs(err) <= d.dead_band_rad) continue;  // below breakaway: stays put
        x.stuck = false;
      }
      const double dir = x.speed_rad_s != 0 ? x.speed_rad_s : err;
      friction = wn * wn * d.dead_band_rad * (dir > 0 ? 1.0 : -1.0);
    }
    const double acc = wn * wn * err - 2.0 * d.damping * wn * x.speed_rad_s - friction;
    const double v = std::clamp(x.speed_rad_s + acc * dt, -d.max_speed_rad_s, d.max_speed_rad_s);
    if (d.dead_band_rad > 0 && x.speed_rad_s != 0 && v * x.speed_rad_s <= 0) {
      // Friction stops a drive; it never turns it round. It sticks unless the loop's pull
      // exceeds breakaway, and then starts the other way at the next substep.
      x.speed_rad_s = 0;
      x.stuck = std::abs(x.setpoint_rad - x.motor_rad) <= d.dead_band_rad;
      continue;
    }
    x.speed_rad_s = v;
    x.motor_rad += x.speed_rad_s * dt;
  }
  x.accel_rad_s2 = (x.speed_rad_s - speed_before) / period_s;
}
}  // namespace

StageModel true_geometry(const StageModel& nominal, const FlawParams& f) {
  StageModel g = nominal;
  g.name = nominal.name + "+flaws";
  std::mt19937_64 rng(f.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (Chain& c : g.chains) {
    c.a_mm += f.length_sigma_mm * n01(rng);
    c.b_mm += f.length_sigma_mm * n01(rng);
    c.h_mm += f.length_sigma_mm * n01(rng);
    c.d_mm += f.length_sigma_mm * n01(rng);
    c.alpha_rad += f.angle_sigma_rad * n01(rng);
    c.beta_rad += f.angle_sigma_rad * n01(rng);
    c.zero_offset_rad += f.zero_offset_sigma_rad * n01(rng);
  }
  const double grown = 1.0 + f.growth_ppm * 1e-6;
  for (int i = 0; i < 3; ++i) {
    Chain& c = g.chains[i];
    c.zero_offset_rad += (i == 1 ? -1.0 : 1.0) * f.rehome_shift_rad;
    c.a_mm *= grown;
    c.b_mm *= grown;
    c.h_mm *= grown;
    c.d_mm *= grown;
  }
  validate_model(g, "true geometry (seed " + std::to_string(f.seed) + ")");
  return g;
}

StageModel geometry_at(const PlantState& s, const PlantParams& p, double t_s) {
  StageModel g = s.geometry;
  const double k = 1.0 + p.flaws.drift_ppm_per_hour * 1e-6 * (t_s / 3600.0);
  for (Chain& c : g.chains) {
    c.a_mm *= k;
    c.b_mm *= k;
    c.h_mm *= k;
    c.d_mm *= k;
  }
  return g;
}

PlantState make_plant(const PlantParams& p) {
  PlantState s;
  s.geometry = true_geometry(load_model(p.nominal_model), p.flaws);
  const IkResult ik = inverse_kinematics(s.geometry, Pose{});
  for (int i = 0; i < 3; ++i) {
    // Start on a whole encoder count, the way a homed drive does.
    const double q = rad_from_counts(counts_from(ik.theta_rad[i]));
    s.drives[i] = DriveState{};
    s.drives[i].motor_rad = s.drives[i].link_rad = s.drives[i].setpoint_rad = q;
  }
  if (p.flaws.joint_clearance_mm > 0) {
    // Where each rod sits in its play after assembly: a stream of its own, so the geometry's
    // draws stay those of the seed without play.
    std::mt19937_64 rng(p.flaws.seed ^ 0x5bd1e9955bd1e995ull);
    std::uniform_real_distribution<double> u(-p.flaws.joint_clearance_mm, p.flaws.joint_clearance_mm);
    for (double& e : s.rod_play_mm) e = u(rng);
  }
  const FkResult fk = forward_kinematics(with_rod_play(s.geometry, s.rod_play_mm), link_angles(s), Pose{});
  s.pose = fk.pose;
  s.assembled = fk.converged;
  return s;
}

void step_plant(PlantState& s, const PlantParams& p, const std::array<int32_t, 3>& sp,
                bool enabled) {
  const DriveParams& d = p.drive;
  for (int i = 0; i < 3; ++i) {
    DriveState& x = s.drives[i];
    if (enabled) {
      // Setpoints are angles on the circle: follow the nearest representation.
      const double target = rad_from_counts(sp[i]);
      x.setpoint_rad = x.motor_rad + std::remainder(target - x.motor_rad, kTwoPi);
    } else {
      x.setpoint_rad = x.motor_rad;  // drive holds where it is
    }
    step_drive(x, d, p.servo_period_s);
    if (!enabled) {
      x.speed_rad_s = 0;
      x.accel_rad_s2 = 0;
      x.stuck = true;
    }
    // Compliance winds the transmission up against the inertia it accelerates; backlash: the
    // drive rod is dragged only when the wound-up motor side reaches the end of the play.
    const double out = x.motor_rad - d.compliance_s2 * x.accel_rad_s2;
    const double half = 0.5 * d.backlash_rad;
    if (out - x.link_rad > half) x.link_rad = out - half;
    if (out - x.link_rad < -half) x.link_rad = out + half;
  }
  s.t_s += p.servo_period_s;
  StageModel g = geometry_at(s, p, s.t_s);
  const Joints link = link_angles(s);
  const double c = p.flaws.joint_clearance_mm;
  if (c > 0) {
    // A rod within its play follows the pins without load; one pushed or pulled past it moves
    // the platform, as far as the other rods, keeping their lengths, let it.
    const std::array<double, 3> r2 = loop_residual_mm2(g, s.pose, link);
    for (int i = 0; i < 3; ++i) {
      const double b = g.chains[i].b_mm;
      const double len = std::sqrt(std::max(0.0, r2[i] + b * b));
      s.rod_play_mm[i] = std::clamp(len - b, -c, c);
      g.chains[i].b_mm += s.rod_play_mm[i];
    }
  }
  const FkResult fk = forward_kinematics(g, link, s.pose);
  if (fk.converged) {
    s.pose = fk.pose;
    s.assembled = true;
  } else {
    s.assembled = false;  // the true mechanism cannot close: keep the last pose, flag it
  }
}

std::array<int32_t, 3> encoder_counts(const PlantState& s) {
  std::array<int32_t, 3> c{};
  for (int i = 0; i < 3; ++i) {
    // Single-turn absolute encoder: report in (-2^23, 2^23].
    const double wrapped = std::remainder(s.drives[i].motor_rad, kTwoPi);
    c[i] = counts_from(wrapped);
  }
  return c;
}

std::array<int32_t, 3> following_error_counts(const PlantState& s) {
  std::array<int32_t, 3> c{};
  for (int i = 0; i < 3; ++i) {
    c[i] = counts_from(s.drives[i].setpoint_rad - s.drives[i].motor_rad);
  }
  return c;
}

}  // namespace rrr::sim
