// The simulated stage: three position-controlled servo drives with 24-bit encoders, driving a
// 3-RRR mechanism whose true geometry differs from any control model (link, joint and encoder
// zero deviations, slow thermal drift) and whose transmission is not ideal (drive backlash,
// stiction, compliance, play in the passive joints), all seeded and configurable. It stands in
// for the real drives and mechanism; the controller sees only its encoders, never its truth.
// Sizes of these flaws on real stages: rrr/sim/truth_options.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::sim {

struct DriveParams {
  double bandwidth_hz = 25.0;        // natural frequency of the position loop
  double damping = 1.0;              // critically damped: no overshoot on a step
  double max_speed_rad_s = 2.0;      // joint speed limit of the drive
  double backlash_rad = 4e-6;        // total play between motor and drive rod (clearance)
  // Stiction: a drive at rest starts only when its error exceeds this (breakaway), and a moving
  // drive feels the same friction (Coulomb, as a position error: friction torque over the
  // loop's stiffness), so it stops short of its setpoint by up to this (the critically damped
  // loop creeps up to the edge: this much short, on the side it came from). 0: no friction.
  double dead_band_rad = 0.0;
  // Elastic wind-up of the transmission: the drive rod lags the motor by compliance_s2 times the
  // motor's acceleration (the torque that accelerates the mechanism's inertia J over the drive
  // train's torsional stiffness k: J / k = 1 / (2 pi f)^2 for a drive train resonating at f).
  // 0: rigid.
  double compliance_s2 = 0.0;
  int substeps = 4;                  // integration substeps per servo period
};

struct FlawParams {
  uint64_t seed = 1;
  double length_sigma_mm = 0.05;     // 1-sigma deviation of each a, b, h, d from nominal
  double angle_sigma_rad = 2e-4;     // 1-sigma deviation of each alpha, beta
  double zero_offset_sigma_rad = 2e-4;  // 1-sigma deviation of each encoder zero offset
  double drift_ppm_per_hour = 5.0;   // uniform growth of every length with time (thermal)
  // Play of the passive joints B_i and C_i: each follower rod's effective length lies within
  // b_i +- this (the sum of its two joints' radial clearances; sideways play does not change a
  // rod loaded only along its axis). A rod within its play carries no load and keeps its
  // length; the platform moves only when a drive takes up a rod's play, so the play lands
  // with the direction of motion. Each rod starts at a seeded place within its play. 0: none.
  double joint_clearance_mm = 0.0;
  // What changed since the stage was identified, on top of the seeded geometry (and without
  // changing its draws): every encoder zero moved by this, + on chains 1 and 3 and - on chain 2
  // (the drives homed again), and every length grown by this many ppm (warmer than then).
  double rehome_shift_rad = 0.0;
  double growth_ppm = 0.0;
};

struct PlantParams {
  std::string nominal_model = "theoretical";  // the design the true geometry deviates from
  FlawParams flaws{};
  DriveParams drive{};
  double servo_period_s = 0.001;
};

// The true geometry: the nominal model with seeded deviations of lengths, joint positions and
// encoder zeros (drift is applied on top, in time). Deterministic for the seed; the draws are
// a, b, h, d, alpha, beta, zero offset of chain 1, then 2, then 3, so a sigma of 0 leaves the
// other deviations as they were.
StageModel true_geometry(const StageModel& nominal, const FlawParams& flaws);

struct DriveState {
  double motor_rad = 0;       // motor (encoder) angle
  double speed_rad_s = 0;
  double link_rad = 0;        // drive rod angle, within the backlash of the wound-up motor angle
  double setpoint_rad = 0;
  double accel_rad_s2 = 0;    // mean motor acceleration over the last servo period
  bool stuck = true;          // at rest, held by stiction (only with a dead band)
};

struct PlantState {
  std::array<DriveState, 3> drives{};
  StageModel geometry{};      // true geometry at time 0
  Pose pose{};                // true pose
  std::array<double, 3> rod_play_mm{};  // each follower rod's length minus its b_i, within the play
  bool assembled = true;
  double t_s = 0;
};

// Starts the plant at home with every drive at rest on its IK angle of the true geometry, each
// follower rod at its seeded place within the joint play.
PlantState make_plant(const PlantParams& p);

// The true geometry at time t (drift applied).
StageModel geometry_at(const PlantState& s, const PlantParams& p, double t_s);

// Advances one servo period: each drive follows its setpoint (when enabled) with its dynamics,
// stiction, compliance and backlash, then the true pose follows from FK of the true geometry at
// the link angles with each follower rod's length where the joint play leaves it.
void step_plant(PlantState& s, const PlantParams& p, const std::array<int32_t, 3>& setpoint_counts,
                bool enabled);

// Encoder readings of the motor angles (24-bit counts, rounded), and the following errors.
std::array<int32_t, 3> encoder_counts(const PlantState& s);
std::array<int32_t, 3> following_error_counts(const PlantState& s);

}  // namespace rrr::sim
