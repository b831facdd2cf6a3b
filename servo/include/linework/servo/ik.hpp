// Inverse kinematics of the Robot DB's arm: a numerical solver with joint limits for any
// serial arm, and an analytic one for 6R arms with an ortho-parallel basis and a
// spherical wrist (ABB IRB 2400 class, the lw6_boom arm).
//
// Frames: every target is T_base_frame, the pose of `frame` (default the tool's TCP
// frame, RobotModel::tool.tcp_frame) in the ARM BASE frame (RobotModel::arm.base_link),
// the frame of models::Kinematics::fk(). For a world target use
// T_base_frame = kin.worldBase(q_platform).inverse() * T_world_frame. q is q_arm, in
// the order of Kinematics::armJointNames(), SI (rad, m).
//
// Success: |p_target - p(q)| <= position_tolerance_m and the angle of
// R_target^T R(q) <= rotation_tolerance_rad, with q within the Robot DB's joint limits.
//
// ## IkSolver (numerical)
//
// The chain base -> frame is extracted once from the Robot DB (T_parent_joint and axis
// of each movable arm joint, fixed mounts folded in; checked against
// Kinematics::fk()), and forward kinematics and the geometric Jacobian are computed
// directly with fixed-size Eigen, without KDL and its mutex. One attempt is a
// Levenberg-Marquardt iteration on the 6-vector error e = [p_t - p; log(R_t R^T)]
// (base frame; the rotation part is the rotation vector of the residual rotation):
//     (J^T J + lambda (diag(J^T J) + mu I)) dq = J^T e,   q <- clamp(q + dq, lower, upper)
// Joint limits: q + dq is projected into them (clamped; a revolute joint whose range is
// 2 pi or more first tries the 2 pi copies, so joint_1 at +-180 deg wraps instead of
// sticking), and a joint resting on a limit that the step would push further out is held
// (its row and column removed and the step re-solved: an active set, so the step slides
// along the limit instead of being cut by the clamp). A step is kept only when it lowers
// |e|^2, else lambda grows 10x (it shrinks 3x after a kept step; lambda starts at 1e-3,
// mu = 1e-9), as in Marquardt (1963). An attempt ends when converged, when the error
// stalls (4 kept steps in a row each lowering |e|^2 by less than 1e-6 of it, or lambda
// beyond 1e10: a local minimum, often at a joint limit), or after
// max_iterations_per_attempt. The first attempt starts at q_seed (clamped into
// the limits), the next ones at q drawn uniformly within the limits (random
// restarts, RNG seeded by options.seed: the same call gives the same answer), until
// a solution, the time budget or max_restarts, as TRAC-IK does (Beeson & Ames,
// "TRAC-IK: An open-source library for improved solving of generic inverse
// kinematics", Humanoids 2015; TRAC-IK also runs an SQP solver in parallel, we do
// not). Among several minima the first found is returned, not the nearest to q_seed;
// use AnalyticIk::solveNearest when the arm allows it. Before iterating, a target
// farther from joint 1's origin than the sum of the chain's offsets (an upper bound of
// the reach, 2.03 m for the lw6 tool) is kUnreachable at once; a target inside that
// bound but outside the workspace uses the whole budget (kTimeout).
//
// ## AnalyticIk (closed form)
//
// The structure of Brandstötter, Angerer & Hofbaur, "An analytical solution of the
// inverse kinematics problem of industrial serial manipulators with an ortho-parallel
// basis and a spherical wrist" (Austrian Robotics Workshop 2014), but with the
// geometric parameters read from the Robot DB's joint origins and axes (no DH table,
// no zero-pose convention to match). create() checks, at q = 0 in the base frame:
// six revolute joints; axis 2 perpendicular to axis 1; axis 3 parallel to axis 2;
// axes 4, 5, 6 meet in one point (the wrist centre c, within 1e-9 m); axis 5
// perpendicular to 4 and 6; axis 6 parallel to axis 4 at q = 0 (within 1e-9 rad).
// Otherwise it returns nullopt and says which check failed. With z the unit axis 1
// (origin on it), u the unit axis 2 at q1 = 0, r = u x z:
//  - Wrist centre: c = T_base_frame * T_6_frame^-1 * c_6 (c_6 the centre in link 6).
//  - Joint 1: the component of c along u is the constant lateral offset b; the
//    in-plane reach is x = +-sqrt(|c_xy|^2 - b^2) (two shoulder solutions, "front"
//    and "back"), and q1 = atan2(c_xy) - atan2(b u + x r). |c_xy| < |b| -> outside
//    the workspace.
//  - Joints 2, 3: in the (r, z) plane, with shoulder s, upper arm E and forearm W
//    (shoulder -> elbow, elbow -> wrist centre at q = 0) and d = (x, c_z) - s:
//    |d|^2 = |E|^2 + |W|^2 + 2 (K cos q3 + M sin q3), K = E.W, M = E x W, which gives
//    q3 = atan2(M, K) +- acos(N / sqrt(K^2 + M^2)) (two elbow solutions; |N| beyond
//    sqrt(K^2 + M^2) -> outside the workspace), then q2 from the angle between
//    d and E + Rot(q3) W.
//  - Joints 4, 5, 6: R_3_6 = R_base_3(q1..q3)^T R_base_6 is factored as
//    Rot(A4, q4) Rot(A5, q5) Rot(A4, +-q6) (axes at q = 0 in link 3, proper Euler
//    angles): q4, q5 from the first column, then q6 from the remaining rotation
//    Rot(A5, q5)^T Rot(A4, q4)^T R_3_6 (so the three reproduce R_3_6 to rounding even
//    where q4 alone is ill-conditioned, near q5 = 0); two wrist solutions (q5 and -q5,
//    the "flip": q4 + pi, -q5, q6 + pi).
// So up to 2 x 2 x 2 = 8 solutions. Each angle is then moved by multiples of 2 pi into
// the joint's limits if it can be (the copy nearest 0 in solveAll, the copy nearest
// the present angle in solveNearest: joint_4 (+-200 deg) and joint_6 (+-400 deg) have
// more than one copy), solutions outside the limits are dropped, and each remaining
// one is checked by forward kinematics against the target (to 1e-9 m and 1e-9 rad; the
// closed form is exact to ~1e-15 m away from singular configurations, so a failed check
// only drops a solution that rounding near a singularity spoilt).
// Degenerate cases:
//  - Wrist singularity (|sin q5| < 1e-10, axes 4 and 6 aligned): only q4 + q6 (or
//    q4 - q6) is determined; q4 is kept at its reference (0 in solveAll, the present
//    q4 in solveNearest) and q6 takes the rest; q5 = 0 appears once.
//  - Shoulder singularity (the wrist centre on axis 1, b = 0): q1 is free; it is kept
//    at its reference (0 / the present q1) and the two shoulder branches coincide.
//  - Elbow fully stretched or folded (acos argument +-1): the two elbow solutions
//    coincide; duplicates are returned once.
// solveNearest picks the solution that minimises sum_i ((q_i - q_present_i) / v_i)^2,
// v_i the joint's velocity limit (the joint-time distance), after choosing for each
// joint the 2 pi copy within limits nearest q_present_i.
//
// ## Errors
//
// Constructors and create() throw std::invalid_argument for an unknown frame or one
// that the last arm joint does not move, and for invalid options (IkOptions::isValid's
// message). solve*() never throw (except std::bad_alloc if q_out must be resized) and
// do not allocate when q_out already has armDof() entries: a wrong-size or non-finite
// input returns kInvalidInput. q_out may be the same object as q_seed / q_present. All classes are
// immutable and safe to use from several threads; copies are cheap (shared, immutable state).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <linework/models/kinematics.hpp>

namespace linework::servo {

struct IkOptions {
  double position_tolerance_m = 1e-5;    ///< > 0.
  double rotation_tolerance_rad = 1e-4;  ///< > 0.
  /// Wall-time budget of one numerical solve (all attempts), s; > 0.
  double time_budget_s = 0.005;
  /// Random restarts after the first attempt (from q_seed); >= 0.
  int max_restarts = 10000;
  /// Levenberg-Marquardt iterations (FK evaluations) per attempt; >= 1. On the lw6 arm a
  /// converging attempt needs ~10-15, and a stuck one usually stalls before the cap
  /// (mean work per pose over 10 000 poses: 37 / 28 / 28 / 29 / 30 iterations for caps
  /// 10 / 15 / 20 / 50 / 100, bench/servo_ik_bench.cpp).
  int max_iterations_per_attempt = 20;
  /// Seed of the restart RNG (deterministic: same inputs, same answer).
  std::uint64_t seed = 1;

  /// false with the reason in *why (if given) when a value is out of range.
  bool isValid(std::string* why = nullptr) const;
};

enum class IkStatus {
  kSolved,
  /// Numerical: the target is beyond the arm's reach bound, or every attempt
  /// (1 + max_restarts) ended without a solution. Analytic: outside the workspace
  /// (no solution even without joint limits).
  kUnreachable,
  /// Analytic: solutions exist but none within the joint limits.
  kOutsideLimits,
  /// Numerical: the time budget ran out before a solution was found.
  kTimeout,
  /// q_seed / q_present of the wrong size or not finite, or T not finite.
  kInvalidInput,
};
std::string_view toString(IkStatus status);

struct IkSummary {
  IkStatus status = IkStatus::kInvalidInput;
  int iterations = 0;               ///< Numerical: LM iterations over all attempts; analytic: 0.
  int restarts = 0;                 ///< Numerical: attempts after the first.
  int solutions = 0;                ///< Analytic: valid solutions found (0..8); numerical: 1 or 0.
  double position_error_m = 0.0;    ///< Of the returned q (best attempt when unsolved).
  double rotation_error_rad = 0.0;  ///< Of the returned q.
  double time_s = 0.0;              ///< Wall time of the call.
  /// Why it ended when not solved (a static string, e.g. "target beyond the arm's
  /// reach"); "" when solved.
  const char* detail = "";
  bool solved() const { return status == IkStatus::kSolved; }
  /// One line, e.g. "solved: 23 iterations, 1 restarts, 1 solutions, error 3.1e-07 m
  /// 2.0e-07 rad, 41.0 us"; unsolved: "unreachable (target beyond the arm's reach): ...".
  std::string report() const;
};

/// Numerical IK with joint limits and random restarts (see the file comment).
class IkSolver {
 public:
  /// frame "" = the tool's TCP frame. Throws std::invalid_argument (unknown frame,
  /// a frame the last arm joint does not move, invalid options).
  explicit IkSolver(const models::Kinematics& kinematics, const std::string& frame = "",
                    const IkOptions& options = {});

  /// q_out = q_arm with T_base_frame(q_out) = T_base_frame within the tolerances, and
  /// the summary. When unsolved, q_out is the best attempt's q (within limits).
  IkSummary solve(const Eigen::Isometry3d& T_base_frame, const Eigen::VectorXd& q_seed,
                  Eigen::VectorXd& q_out) const;

  /// T_base_frame(q) on the solver's own chain (same result as Kinematics::fk).
  Eigen::Isometry3d fk(const Eigen::VectorXd& q_arm) const;

  const std::string& frame() const;
  const IkOptions& options() const;
  int dof() const;
  const Eigen::VectorXd& lowerLimits() const;  ///< rad or m.
  const Eigen::VectorXd& upperLimits() const;

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

/// Closed-form IK for an ortho-parallel 6R arm with a spherical wrist (file comment).
class AnalyticIk {
 public:
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  /// nullopt with the reason in *why when the arm is not of this class (which check
  /// failed, with the numbers). frame "" = the tool's TCP frame. Throws
  /// std::invalid_argument for an unknown frame or one the last arm joint does not move.
  static std::optional<AnalyticIk> create(const models::Kinematics& kinematics,
                                          const std::string& frame = "",
                                          std::string* why = nullptr);

  /// Every solution within the joint limits (up to 8), each verified by FK; returns
  /// their number (0 when none or T is not finite). Order: shoulder front/back x
  /// elbow x wrist flip, duplicates removed.
  int solveAll(const Eigen::Isometry3d& T_base_frame,
               std::array<Vector6d, 8>& solutions) const noexcept;

  /// The solution nearest q_present (see the file comment); kUnreachable when outside
  /// the workspace, kOutsideLimits when every solution is outside the limits
  /// (q_out = q_present then).
  IkSummary solveNearest(const Eigen::Isometry3d& T_base_frame, const Eigen::VectorXd& q_present,
                         Eigen::VectorXd& q_out) const;

  /// T_base_frame(q).
  Eigen::Isometry3d fk(const Vector6d& q) const;

  const std::string& frame() const;
  /// Geometry read from the Robot DB, for people: "b 0.000 m, shoulder (0.100, 0.615) m,
  /// upper arm 0.705 m, forearm 0.772 m, wrist centre -> frame ...".
  std::string describe() const;

  struct Impl;

 private:
  explicit AnalyticIk(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

/// The combined entry point: the analytic solver (nearest to q_seed) when the arm
/// allows it, else the numerical one.
class ArmIk {
 public:
  /// Throws as IkSolver's constructor.
  explicit ArmIk(const models::Kinematics& kinematics, const std::string& frame = "",
                 const IkOptions& options = {});

  /// Analytic: nearest to q_seed; a kOutsideLimits / kUnreachable answer is final
  /// (the closed form finds every solution). Numerical otherwise.
  IkSummary solve(const Eigen::Isometry3d& T_base_frame, const Eigen::VectorXd& q_seed,
                  Eigen::VectorXd& q_out) const;

  bool hasAnalytic() const { return analytic_.has_value(); }
  /// Why the analytic solver is not used ("" when it is).
  const std::string& whyNotAnalytic() const { return why_not_analytic_; }
  const IkSolver& numerical() const { return numerical_; }
  const std::optional<AnalyticIk>& analytic() const { return analytic_; }

 private:
  IkSolver numerical_;
  std::string why_not_analytic_;  // before analytic_: create() writes it
  std::optional<AnalyticIk> analytic_;
};

}  // namespace linework::servo
