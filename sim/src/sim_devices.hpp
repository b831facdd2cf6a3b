// Private: the simulated arm (and platform) joint servos and the wrist F/T sensor,
// implementing the hardware interfaces of models/hardware.hpp on a World's mjModel and
// mjData. World::step drives them; users reach them through World::arm(), platform()
// and forceTorque().
//
// ## Joint servo (one per movable joint, position control)
//
//   tau = clamp(kp (r - q) - kv dq, +-E) + tau_ff,      tau_ff = C(q, dq) (MuJoCo's
//                                                       qfrc_bias: gravity and
//                                                       velocity-product terms)
//
// The PD part is MuJoCo's affine <general> actuator "servo:<joint>" (ctrl = r, gain kp,
// bias -kp q - kv dq, force range +-E); the model-based feed-forward tau_ff is what an
// industrial controller adds so that the arm does not sag under its own weight: it is
// written to qfrc_applied after mj_step1 (so it is evaluated at the state being
// integrated) and clamped so that the total stays within +-E. Contact forces are not
// fed forward: against the environment the arm is as stiff as kp.
//
// Velocity limits: MuJoCo's position actuators know none, so the servo's reference r
// is the commanded target rate-limited per step, |r_k+1 - r_k| <= v_max dt. A critically
// damped PD loop following such a ramp has a monotonic velocity response (the closed
// loop from r to q is omega^2 / (s + omega)^2), so |dq| stays below v_max.
//
// Commands are checked (size, finite, within the joint limits) and refused whole with
// kInvalidInput and a message naming the joint and the limit; the previous target stays.
//
// ## F/T sensor
//
// MuJoCo's force and torque sensors give the wrench that the parent body applies to the
// site's body (the tool side), at the site, in the site frame. The interface's convention
// (hardware.hpp) is the wrench the tool applies to the sensor, so the reading is its
// negative: at rest without contact, force = m_tool g_sensor. Then bias and Gaussian noise
// (a std::mt19937_64 seeded from WorldOptions::seed, Box-Muller, so a seed gives the same
// sequence with every standard library) are added.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <linework/models/hardware.hpp>

namespace linework::sim::detail {

struct JointServo {
  std::string name;
  bool revolute = true;
  int qpos_adr = -1;
  int dof_adr = -1;
  int actuator = -1;
  double lower = 0.0, upper = 0.0;  ///< rad or m.
  double velocity_limit = 0.0;      ///< rad/s or m/s; infinity when not limited.
  double effort_limit = 0.0;        ///< N m or N; infinity when not limited.
  double kp = 0.0, kv = 0.0;
};

/// A group of servoed joints (the arm, or the platform) as a models::Arm.
class SimJointGroup final : public models::Arm {
 public:
  SimJointGroup(std::string group, std::vector<JointServo> joints, const mjModel* model,
                mjData* data);

  int dof() const override { return int(joints_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& state) override;
  models::DeviceStatus commandPosition(const Eigen::VectorXd& position_target) override;
  std::string lastError() const override { return last_error_; }

  // --- World side -----------------------------------------------------------------------
  /// Target and reference to the present positions (after a reset of mjData).
  void holdPresentPosition();
  /// One control period of dt: advances the rate-limited reference, writes ctrl and the
  /// feed-forward (qfrc_applied). Call after mj_step1, before mj_step2.
  void applyServo(double dt);
  /// Marks the device failed (the simulation diverged); empty clears it.
  void setFault(const std::string& why) { fault_ = why; }
  const std::vector<JointServo>& joints() const { return joints_; }

 private:
  std::string group_;
  std::vector<JointServo> joints_;
  std::vector<std::string> names_;
  const mjModel* m_;
  mjData* d_;
  Eigen::VectorXd target_;     // commanded
  Eigen::VectorXd reference_;  // rate-limited, what the PD tracks (= ctrl)
  std::string last_error_;
  std::string fault_;
};

/// The wrist F/T sensor from the "ft:force" and "ft:torque" sensors (absent: read()
/// reports kFault).
class SimForceTorque final : public models::ForceTorqueSensor {
 public:
  SimForceTorque(const mjData* data, int force_adr, int torque_adr,
                 const Eigen::Matrix<double, 6, 1>& bias, double noise_force_N,
                 double noise_torque_Nm, std::uint64_t seed);

  models::DeviceStatus read(models::Wrench& wrench) override;
  std::string lastError() const override { return last_error_; }

  bool present() const { return force_adr_ >= 0 && torque_adr_ >= 0; }
  /// The noise-free reading (tool on sensor, sensor frame) of the last solved step.
  void trueReading(Eigen::Vector3d& force_N, Eigen::Vector3d& torque_Nm) const;
  /// Restarts the noise sequence.
  void reseed(std::uint64_t seed);
  void setFault(const std::string& why) { fault_ = why; }

 private:
  double gaussian();
  const mjData* d_;
  int force_adr_, torque_adr_;
  Eigen::Matrix<double, 6, 1> bias_;
  double noise_force_N_, noise_torque_Nm_;
  std::mt19937_64 rng_;
  std::string last_error_;
  std::string fault_;
};

/// splitmix64: spreads a user seed over the generator's state.
std::uint64_t splitmix64(std::uint64_t x);

}  // namespace linework::sim::detail
