// The stage geometry as the core holds it (integer nm, binary angles) and the fixed-point
// inverse kinematics of eq. (6) in its geometric form. A model is validated and prepared once
// (prepare_model), into caller-owned storage: replacing it at run time is a copy, never an
// allocation. Never returns an unchecked result: every pose gets a status.
#pragma once

#include <array>
#include <cstdint>

#include "rrr/core/fixed.hpp"

namespace rrr::core {

// Pose of the platform in the stage frame: x, y in nm; phi as a signed binary angle
// (2^32 per turn, so [-pi, pi)). Pose arithmetic saturates; it does not wrap.
struct PoseFx {
  int32_t x_nm = 0;
  int32_t y_nm = 0;
  int32_t phi_bam = 0;
  friend constexpr bool operator==(const PoseFx&, const PoseFx&) = default;
};

// One chain as the host hands it over (see rrr::Chain in common/ for the geometry).
struct ChainFx {
  int32_t a_nm = 0;           // drive rod A_i B_i, (0, kMaxLengthNm]
  int32_t b_nm = 0;           // follower rod B_i C_i
  int32_t h_nm = 0;           // platform centroid to C_i
  int32_t d_nm = 0;           // base centroid to A_i
  Bam32 alpha{};              // direction of A_i, stage frame
  Bam32 beta{};               // direction of C_i, platform frame
  Bam32 zero_offset{};        // theta_stage = theta_joint + zero_offset
  int8_t elbow = +1;          // +1 / -1: working mode, sign of eq. (6)
  // Total play between the drive's motor and its rod, [0, kMaxBacklashBam]: the controller
  // ends each move half of it beyond the rod's goal, on the side it comes from (controller.hpp).
  int32_t backlash_bam = 0;
};
struct ModelFx {
  std::array<ChainFx, 3> chains{};
};

// Lengths are limited to 2^29 nm (536.9 mm) so that every square in the IK fits in int64
// with room to spare: (a + b)^2 <= 2^60.
inline constexpr int32_t kMaxLengthNm = int32_t{1} << 29;
// A drive's play is at most 1 degree (2^32 / 360 bam): more is not a precision drive.
inline constexpr int32_t kMaxBacklashBam = 11930465;
// A pose whose homogeneous Jacobian has a condition number above 100 (x 1000 here, as
// condition_milli() computes it) is singular: a move there is refused
// (IntakeLimits::max_condition_milli), and the double kinematics in common/ call its IK singular
// by the same bound (rrr::kSingularConditionBound). The theoretical and modified stages stay
// below 2.7 over the test square at |phi| <= 10 deg; the bound leaves room for the workspace away
// from the square while refusing poses where a micrometre at the platform needs a large or
// unbounded joint motion.
inline constexpr int32_t kMaxConditionMilli = 100000;

enum class ModelStatus : uint8_t {
  ok,
  bad_length,       // a length <= 0 or > kMaxLengthNm
  bad_elbow,        // elbow not +1 or -1
  cannot_assemble,  // some chain cannot reach the platform at home (0, 0, 0)
  bad_backlash,     // a drive's play < 0 or > kMaxBacklashBam
};
const char* to_string(ModelStatus s) noexcept;

struct PreparedChain {
  int64_t a_nm, b_nm, h_nm;
  int64_t ax_nm, ay_nm;       // A_i = d (cos alpha, sin alpha), rounded to nm
  int64_t a2_minus_b2_nm2;    // a^2 - b^2
  int64_t reach_max2_nm2;     // (a + b)^2
  int64_t reach_min2_nm2;     // (a - b)^2
  Bam32 beta, zero_offset;
  int8_t elbow;
  int32_t half_backlash_bam;  // half the drive's play, rounded
};
struct PreparedModel {
  std::array<PreparedChain, 3> chains{};
  int32_t mean_h_nm = 0;      // characteristic length (mean h_i), used for phi thresholds
  bool valid = false;
};

// Validates `in` and fills `out` (out.valid = true) on ok; on failure `out` is left untouched.
ModelStatus prepare_model(const ModelFx& in, PreparedModel& out) noexcept;

enum class IkStatus : uint8_t { ok, unreachable, no_model };

struct IkFx {
  std::array<Bam32, 3> theta{};       // joint angles (zero offset removed); 0 unless ok
  std::array<int32_t, 3> elbow_nm{};  // distance of B_i from line A_i C_i: a sin(gamma);
                                      // small means near a serial singularity
  IkStatus status = IkStatus::no_model;
  int8_t chain = 0;                   // 1-based chain that cannot reach; 0 if none
};

// Per chain: p = C_i - A_i (nm), rho = |p|; l = (rho^2 + a^2 - b^2) / (2 rho) is the distance
// from A_i to the foot of B_i on A_i C_i, e = sqrt(a^2 - l^2) the elbow height; then
//   theta_stage = atan2(p_y, p_x) + elbow * atan2(e, l)       (= eq. (6), docs/errata.md)
// Scaling: p in nm (int64, |p| <= 2^31), squares in nm^2 (<= 2^61), l and e rounded to nm.
// Error against the double reference: < 0.1 encoder count in the test square (test_ik.cpp).
// Unreachable when |p| is outside [|a - b|, a + b] (exact integer comparison of squares) or
// p = 0. Any int32 pose is a defined input.
IkFx inverse_kinematics(const PreparedModel& model, const PoseFx& pose) noexcept;

}  // namespace rrr::core
