// Jerk-limited (double-S, 7-segment) trajectories: time-optimal for one degree of freedom,
// time-synchronised across up to kMaxDof degrees of freedom. This is the paper's "Motion
// planner: S-shaped trajectory" (DESIGN.md section 2), written for a real-time loop.
//
// Problem, per DoF i: from a start state (p0, v0, a0) reach the target (pf, 0, 0) (at rest)
// with |v| <= Vmax, |a| <= Amax, |j| <= Jmax. All DoFs finish at the same time T.
//
// Profile: a sequence of at most kMaxSegments constant-jerk segments (jerk in {+J, 0, -J}).
// Every time-optimal profile to a rest target has the form (Pontryagin: bang-bang jerk,
// constant arcs only on a constraint, i.e. |a| = Amax or |v| = Vmax)
//     [brake]  A(v0, a0 -> vp, 0)  [cruise at vp, only if |vp| = Vmax]  B(vp, 0 -> 0, 0)
// where A is the minimum-time velocity change from (v0, a0) to (vp, 0) (jerk +J, hold at
// +Amax if needed, -J; or the mirror) and B the minimum-time stop from (vp, 0). Cutting the
// optimal profile at its last interior zero of the acceleration shows it: the tail has an
// acceleration of one sign, so it is the (unique) stop B; the head reaches a = 0 with
// jerk patterns U-D or D-U, which given vp are unique, hence A. Ruckig's step-1 profile
// families UDDU and UDUD (and mirrors), restricted to a rest target, are exactly this set.
// With D(vp) the displacement of A + B and T(vp) its duration:
//  - if pf - p0 >= D(+Vmax) a cruise at +Vmax of (pf - p0 - D(Vmax)) / Vmax is a candidate,
//    likewise at -Vmax if pf - p0 <= D(-Vmax);
//  - every root vp in [-Vmax, Vmax] of D(vp) = pf - p0 is a candidate.
// D is continuous and piecewise smooth in vp; its pieces are split at the closed-form break
// points (vp = 0 where B changes direction, vp = v0 + a0|a0|/(2J) where A changes direction,
// and where A or B starts to hold the acceleration limit). On each piece tA and tB are
// monotone. D is sampled at the break points and at one interior point per piece; every
// sign change of D - (pf - p0) is a bracket, refined by a safeguarded Illinois (regula
// falsi / bisection) iteration to machine precision in vp, in the order of a lower bound of
// T on the bracket (min tA + min tB over its ends; a bracket whose bound exceeds the best
// candidate is skipped). The fastest candidate is kept. D is not monotone over [-Vmax, Vmax]
// (e.g. a small dip of velocity before braking can beat a direct brake), which is why all
// brackets are collected. A dense-scan oracle in the tests (4001 samples + bisection per
// case) found no shorter duration over 3.6e5 random cases run with NO interior sample and
// 1.2e5 with one, i.e. the pieces appear monotone; the interior sample is a margin.
// For a rest-to-rest move the result equals the closed-form double-S optimum (Biagiotti &
// Melchiorri, "Trajectory Planning for Automatic Machines and Robots", Springer 2008,
// section 3.4; restToRestDuration()).
//
// Synchronisation (TrajectoryPlanner::plan): T = max_i Tmin_i (or a requested minimum
// duration if larger). Every other DoF is stretched to exactly T by lowering its cruise
// velocity: the family A(v0, a0 -> vc, 0) + cruise(vc, tc) + B(vc) with
// tc = (pf - p0 - D(vc)) / vc >= 0 and total time T(vc) = tA + tc + tB. With vc = vp_opt / u,
// u >= 1, T is nearly affine in u, so secant steps from u = 1 (extrapolating until the root
// is bracketed, then Illinois) reach |T(vc) - T| <= 1e-13 T in a few evaluations. Since
// T(vc) grows like 1/vc, every T >= Tmin is reached when pf is away from the stopping point
// of the start state. For non-zero start states some durations cannot be reached by this
// family (Ruckig's "blocked intervals": cruise velocities for which the brake from the
// start state already overshoots pf, so tc < 0). When the secant path meets such a band, a
// slower scan over u = 1 + 1e-6 2^k (k = 0..60) looks for a crossing between two valid
// points beyond it. If T lies inside a blocked interval, instead of moving T past it (as
// Ruckig does) this planner uses the fallback kPadded: that DoF follows its own time-optimal
// profile and holds the target at rest until T. The trajectory is still exact, within the
// limits and finished at T; only "all DoFs arrive together" is lost for that DoF
// (DofProfile::sync says which). Measured (bench, 10^6 random 6-DoF plans): 179 of 6e6 DoFs
// padded (0.003 %) for starts inside the limits, 0.37 % for starts outside them; never for
// starts at rest (tested).
//
// Start states outside the limits are handled, not refused:
//  - |a0| > Amax: a brake segment with jerk -sign(a0) J first brings a to +-Amax;
//  - |v0| > Vmax, or a velocity overshoot that cannot be avoided (|v0 + a0|a0|/(2J)| >
//    Vmax): A decelerates in minimum time into [-Vmax, Vmax]; until then |v| may exceed
//    Vmax (unavoidable with the jerk limit). After that point all limits hold.
// For a start inside the "feasible" set (|a0| <= Amax, |v0| <= Vmax and
// |v0 + a0|a0|/(2J)| <= Vmax) every limit holds over the whole trajectory (to rounding,
// ~1e-15 relative).
//
// Exactness: the cruise length is recomputed from the integrated state at the end of A, so
// rounding there is not multiplied by a long cruise; a phase that must end at a = 0 (A) or
// at rest (B) has its ~eps residue set to exactly 0 in the next knot (so a long hold cannot
// drift; ProfileCheck::continuity_error shows the size of that snap, ~1e-14).
//
// Real time: plan() and sample() never allocate, never throw, use only fixed-size
// std::array storage; errors are a TrajectoryStatus and a message in a fixed buffer.
// Cost: ~17 evaluations of D per time-optimal DoF, ~6 more per stretched DoF (each a square
// root and ~40 flops); see bench/servo_trajectory_bench.cpp for the times.
//
// Degenerate input:
//  - any limit <= 0 or not finite, a non-finite state/target, dof = 0 or > kMaxDof, or
//    span sizes that disagree -> kInvalidInput, lastError() names the DoF and the reason.
//  - start already at the target at rest -> a zero-length (or, synchronised, held) profile.
//  - a root search that does not converge or a planned profile whose final state misses the
//    target by more than 1e-8 max(1, |pf - p0|) -> kNumericalError (not observed in the
//    tests' and the benchmark's random cases). The final position error is ~1e-13 for
//    starts inside the limits; for starts far outside them with a small jerk limit the
//    brake makes excursions of 10^2..10^4 units and the error grows with them (up to 8e-9
//    seen in 10^6 cases), which is the margin left to that threshold.
#pragma once

#include <array>
#include <span>
#include <string_view>

namespace linework::servo {

/// Largest number of degrees of freedom one trajectory holds (fixed storage, no allocation).
inline constexpr int kMaxDof = 8;
/// Segments of one DoF profile: brake + 3 (A) + cruise + 3 (B) + hold at the end.
inline constexpr int kMaxSegments = 9;

/// Kinematic limits of one DoF (units of the DoF: m or rad, per s, s^2, s^3). All > 0.
struct DofLimits {
  double max_velocity = 0.0;
  double max_acceleration = 0.0;
  double max_jerk = 0.0;
};

/// Kinematic state of one DoF.
struct DofState {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
};

enum class TrajectoryStatus {
  kOk,             ///< planned
  kWorking,        ///< sampling: t < duration
  kFinished,       ///< sampling: t >= duration (the state is the target at rest)
  kInvalidInput,   ///< see lastError()
  kNumericalError  ///< a root search failed or the final state missed the target
};

/// "ok", "working", "finished", "invalid input", "numerical error".
std::string_view toString(TrajectoryStatus status) noexcept;

/// How a DoF's profile got its duration in a synchronised trajectory.
enum class DofSync {
  kTimeOptimal,  ///< its own minimum-time profile (it set T, or T equals its Tmin)
  kStretched,    ///< cruise velocity lowered so the motion ends exactly at T
  kPadded        ///< T not reachable by stretching: time-optimal, then at rest until T
};

/// One DoF's profile: segment k runs from knot_time_s[k] for duration_s[k] with constant
/// jerk[k], starting in state knot[k]; knot[num_segments] is the final state (integrated,
/// not copied from the target, so it shows the real final-state error).
struct DofProfile {
  int num_segments = 0;
  std::array<double, kMaxSegments> duration_s{};
  std::array<double, kMaxSegments> jerk{};
  std::array<double, kMaxSegments + 1> knot_time_s{};
  std::array<DofState, kMaxSegments + 1> knot{};
  double target_position = 0.0;
  /// This DoF's own minimum duration (time-optimal, alone).
  double min_duration_s = 0.0;
  /// Peak (vp) or cruise (vc) velocity of the profile family above.
  double peak_velocity = 0.0;
  DofSync sync = DofSync::kTimeOptimal;

  double duration() const noexcept { return knot_time_s[num_segments]; }
  /// State at time t, clamped to [0, duration()]; at t >= duration() the final knot.
  DofState stateAt(double t) const noexcept;
};

/// Largest excess over the limits and final-state error of a profile, found exactly
/// (acceleration is extreme at knots, velocity at knots or where a = 0 inside a segment).
struct ProfileCheck {
  double velocity_violation = 0.0;        ///< max(0, max|v| / Vmax - 1)
  double acceleration_violation = 0.0;    ///< max(0, max|a| / Amax - 1)
  double jerk_violation = 0.0;            ///< max(0, max|j| / Jmax - 1)
  double final_position_error = 0.0;      ///< |p(T) - pf|
  double final_velocity_error = 0.0;      ///< |v(T)|
  double final_acceleration_error = 0.0;  ///< |a(T)|
  double continuity_error = 0.0;          ///< max knot mismatch vs integration (should be 0)
};
ProfileCheck checkProfile(const DofProfile& profile, const DofLimits& limits) noexcept;

/// Time-optimal single-DoF profile (see the file comment). kOk, kInvalidInput or
/// kNumericalError; `profile` is valid only for kOk.
TrajectoryStatus planTimeOptimal(const DofState& start, double target_position,
                                 const DofLimits& limits, DofProfile& profile) noexcept;

/// Profile of exactly `duration_s` (>= the time-optimal duration, else kInvalidInput):
/// stretched by a lower cruise velocity, or padded at rest when that is impossible.
TrajectoryStatus planWithDuration(const DofState& start, double target_position,
                                  const DofLimits& limits, double duration_s,
                                  DofProfile& profile) noexcept;

/// Closed-form minimum time of a rest-to-rest move of |distance| (Biagiotti & Melchiorri
/// 2008, section 3.4, eqs. 3.30-3.35 with v0 = v1 = 0): used by the tests as ground truth.
double restToRestDuration(double distance, const DofLimits& limits) noexcept;

/// A planned multi-DoF trajectory; fixed storage, copyable, sampling never allocates.
class JerkLimitedTrajectory {
 public:
  int dof() const noexcept { return dof_; }
  double duration() const noexcept { return duration_s_; }
  /// Profile of DoF i (0 <= i < dof()).
  const DofProfile& profile(int i) const noexcept { return profiles_[static_cast<unsigned>(i)]; }

  /// Position, velocity and acceleration at time t (clamped to [0, duration()]). Each span
  /// may be empty (skipped); otherwise it must have at least dof() elements (extra ones are
  /// left untouched). Returns kWorking for t < duration(), else kFinished (and
  /// kInvalidInput, writing nothing, for a too-short non-empty span or an empty trajectory).
  TrajectoryStatus sample(double t, std::span<double> position, std::span<double> velocity,
                          std::span<double> acceleration) const noexcept;

 private:
  friend class TrajectoryPlanner;
  int dof_ = 0;
  double duration_s_ = 0.0;
  std::array<DofProfile, kMaxDof> profiles_{};
};

/// Plans synchronised multi-DoF trajectories. Holds only the last error message (fixed
/// buffer), so one planner per thread.
class TrajectoryPlanner {
 public:
  /// start, target_position and limits must have the same size, 1..kMaxDof. The duration is
  /// max(min_duration_s, max_i Tmin_i). kOk, kInvalidInput or kNumericalError; `out` is
  /// valid only for kOk.
  TrajectoryStatus plan(std::span<const DofState> start, std::span<const double> target_position,
                        std::span<const DofLimits> limits, JerkLimitedTrajectory& out,
                        double min_duration_s = 0.0) noexcept;

  /// Why the last plan() failed ("dof 2: max_jerk must be finite and > 0, got -1"); empty
  /// after success.
  std::string_view lastError() const noexcept { return std::string_view(error_.data()); }

 private:
  std::array<char, 200> error_{};
};

}  // namespace linework::servo
