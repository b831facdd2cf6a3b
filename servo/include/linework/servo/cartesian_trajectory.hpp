// Cartesian MoveP trajectory: the tool moves from T_base_start to T_base_goal with its
// origin on the straight line and its attitude along the slerp geodesic, both under ONE
// shared jerk-limited time law s(t) in [0, 1] (the paper's "trajectory of position" and
// "trajectory of attitude", section 3 of the paper, steps 2-3).
//
// Method: with L = |t_goal - t_start| (m) and theta = the geodesic angle of
// R_start^T R_goal (rad, in [0, pi]), the pose at s is
//     t(s) = t_start + s (t_goal - t_start),   R(s) = slerp(q_start, q_goal, s),
// so |dt/dt| = L s' and |omega| = theta s'. The time law is the time-optimal rest-to-rest
// double-S profile of s from 0 to 1 (trajectory.hpp) with the limits
//     s'max = min(v / L, w / theta), s''max = min(a / L, alpha / theta), s'''max = min(...),
// (a term is dropped when L or theta is 0), i.e. the tightest of translation and rotation
// sets every limit, so the slower of the two sets the time and both are respected. Linear
// velocity = s' (t_goal - t_start); angular velocity (base frame) = s' theta axis, axis the
// unit rotation axis of R_start^T R_goal expressed in the base frame (constant on the
// geodesic). Start == goal gives a zero-length trajectory (duration 0).
//
// The paper's Table II parameters (velocity [cm/s], angular velocity [deg/s], sampling time
// [ms]) are AVERAGES, not limits. limitsFromPaper() maps them as follows (documented
// choice): the move's duration is T = max(L / v_avg, theta / w_avg), so the slower of
// translation and rotation moves at exactly its average, the other one slower. The time
// law of s is then the symmetric double-S of duration T whose acceleration phase lasts
// Ta = accel_fraction * T and whose jerk phases last Tj = jerk_fraction * Ta (defaults 1/4
// and 1/3: a cruise over half the move, constant acceleration over a third of each ramp).
// For a rest-to-rest double-S, 1 = s'max (T - Ta), s'max = s''max (Ta - Tj),
// s''max = s'''max Tj (Biagiotti & Melchiorri 2008, eq. 3.30 with h = 1), so
//     s'max = 1 / (T (1 - fa)),  s''max = s'max / (Ta - Tj),  s'''max = s''max / Tj,
// and the Cartesian limits are these times L (m) and theta (rad). The time-optimal profile
// for exactly these limits is that double-S, so the average speed over the move is L / T
// = v_avg (exactly, to rounding), and the peak speed is v_avg / (1 - fa) (4/3 v_avg by
// default). "Sampling time" is the period of the position table (samplePositionTable);
// the arm controller samples the same law at its own control rate (sample()).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

#include <linework/servo/trajectory.hpp>

namespace linework::servo {

/// Limits of the tool motion: translation (m, s) and rotation about the geodesic axis (rad).
struct CartesianLimits {
  double velocity_mps = 0.05;
  double acceleration_mps2 = 0.1;
  double jerk_mps3 = 1.0;
  double angular_velocity_radps = 0.17;
  double angular_acceleration_radps2 = 0.35;
  double angular_jerk_radps3 = 3.5;

  /// All six finite and > 0; else false with the field and value in *why.
  bool isValid(std::string* why = nullptr) const;
};

/// MoveP parameters of the paper's Table II (fields iv-vi), in the paper's units.
struct PaperMotionParameters {
  double velocity_cmps = 5.0;            ///< average speed of the tool origin [cm/s]
  double angular_velocity_degps = 10.0;  ///< average angular speed of the attitude [deg/s]
  double sampling_ms = 100.0;            ///< period of the position table [ms]

  /// All three finite and > 0; else false with the field and value in *why.
  bool isValid(std::string* why = nullptr) const;
};

/// Shape of the double-S used for the paper mapping (see the file comment).
struct PaperProfileShape {
  double accel_fraction = 0.25;      ///< Ta / T, in (0, 0.5]
  double jerk_fraction = 1.0 / 3.0;  ///< Tj / Ta, in (0, 0.5]
  bool isValid(std::string* why = nullptr) const;
};

/// Cartesian limits for one move of path length L [m] and geodesic angle theta [rad] such
/// that the slower of translation/rotation moves at exactly the paper's average value (see
/// the file comment). Throws std::invalid_argument for invalid parameters or shape, or
/// L, theta < 0 / not finite. For L = theta = 0 returns the limits of a 1 s move (any
/// positive limits give a zero-length trajectory).
CartesianLimits limitsFromPaper(const PaperMotionParameters& parameters, double path_length_m,
                                double angle_rad, const PaperProfileShape& shape = {});

/// One sample of the Cartesian trajectory.
struct CartesianSample {
  double time_s = 0.0;
  double s = 0.0;  ///< time law value in [0, 1]
  Eigen::Isometry3d T_base_tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d linear_velocity_mps = Eigen::Vector3d::Zero();       ///< base frame
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();    ///< base frame
  Eigen::Vector3d linear_acceleration_mps2 = Eigen::Vector3d::Zero();  ///< base frame
};

class CartesianTrajectory {
 public:
  /// Time-optimal shared time law under `limits`. kOk or kInvalidInput (non-finite pose,
  /// invalid limits: see lastError()); the trajectory is unchanged on failure.
  TrajectoryStatus plan(const Eigen::Isometry3d& T_base_start, const Eigen::Isometry3d& T_base_goal,
                        const CartesianLimits& limits) noexcept;

  /// plan() with limitsFromPaper(parameters, L, theta, shape); also remembers the sampling
  /// time for samplePositionTable(). kInvalidInput for invalid parameters (no throw).
  TrajectoryStatus planFromPaper(const Eigen::Isometry3d& T_base_start,
                                 const Eigen::Isometry3d& T_base_goal,
                                 const PaperMotionParameters& parameters,
                                 const PaperProfileShape& shape = {}) noexcept;

  double duration() const noexcept { return time_law_.duration(); }
  double pathLength_m() const noexcept { return length_m_; }
  double angle_rad() const noexcept { return angle_rad_; }
  const CartesianLimits& limits() const noexcept { return limits_; }
  /// The 1-DoF profile of s (position s, velocity s', acceleration s'').
  const DofProfile& timeLaw() const noexcept { return time_law_; }
  const Eigen::Isometry3d& start() const noexcept { return T_base_start_; }
  const Eigen::Isometry3d& goal() const noexcept { return T_base_goal_; }

  /// Sample at time t (clamped to [0, duration()]); real-time safe. Returns kWorking for
  /// t < duration(), kFinished after (the sample is then exactly the goal pose, at rest).
  TrajectoryStatus sample(double t, CartesianSample& out) const noexcept;
  CartesianSample sample(double t) const noexcept;

  /// Samples at t = 0, dt, 2 dt, ... and a last one exactly at duration() (not repeated if
  /// duration() is a multiple of dt). Allocates; not for the real-time loop. Throws
  /// std::invalid_argument for dt not finite or <= 0, or more than 10^7 samples.
  std::vector<CartesianSample> sampleTable(double dt_s) const;
  /// The paper's position table: sampleTable(sampling time of planFromPaper), or of 0.1 s
  /// when planned with plan().
  std::vector<CartesianSample> samplePositionTable() const;

  std::string_view lastError() const noexcept { return std::string_view(error_.data()); }

 private:
  Eigen::Isometry3d T_base_start_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_goal_ = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond q_start_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q_goal_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d delta_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_base_ = Eigen::Vector3d::UnitX();
  double length_m_ = 0.0;
  double angle_rad_ = 0.0;
  double sampling_s_ = 0.1;
  CartesianLimits limits_{};
  DofProfile time_law_{};
  std::array<char, 200> error_{};
};

}  // namespace linework::servo
