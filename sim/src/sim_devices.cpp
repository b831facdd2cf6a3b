// Simulated joint servos and F/T sensor; the model is documented in sim_devices.hpp.
#include "sim_devices.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace linework::sim::detail {
namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// "70 deg (1.22173 rad)" for a revolute joint, "2.5 m" for a prismatic one.
std::string position(const JointServo& j, double q) {
  return j.revolute ? num(q * 180.0 / M_PI) + " deg (" + num(q) + " rad)" : num(q) + " m";
}

}  // namespace

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// --- SimJointGroup --------------------------------------------------------------------------

SimJointGroup::SimJointGroup(std::string group, std::vector<JointServo> joints,
                             const mjModel* model, mjData* data)
    : group_(std::move(group)), joints_(std::move(joints)), m_(model), d_(data) {
  for (const JointServo& j : joints_) names_.push_back(j.name);
  target_ = Eigen::VectorXd::Zero(dof());
  reference_ = Eigen::VectorXd::Zero(dof());
  holdPresentPosition();
}

void SimJointGroup::holdPresentPosition() {
  for (int i = 0; i < dof(); ++i) {
    const double q = d_->qpos[joints_[i].qpos_adr];
    target_[i] = reference_[i] = std::clamp(q, joints_[i].lower, joints_[i].upper);
  }
  last_error_.clear();
  fault_.clear();
}

void SimJointGroup::applyServo(double dt) {
  for (int i = 0; i < dof(); ++i) {
    const JointServo& j = joints_[i];
    if (dt > 0) {
      const double step = j.velocity_limit * dt;
      reference_[i] += std::clamp(target_[i] - reference_[i], -step, step);
    }
    d_->ctrl[j.actuator] = reference_[i];
    // The actuator's force as mj_fwdActuation will compute it, then the feed-forward
    // within what is left of the effort limit.
    const double q = d_->qpos[j.qpos_adr], dq = d_->qvel[j.dof_adr];
    const double pd =
        std::clamp(j.kp * (reference_[i] - q) - j.kv * dq, -j.effort_limit, j.effort_limit);
    d_->qfrc_applied[j.dof_adr] =
        std::clamp(d_->qfrc_bias[j.dof_adr], -j.effort_limit - pd, j.effort_limit - pd);
  }
}

models::DeviceStatus SimJointGroup::read(models::ArmState& state) {
  if (!fault_.empty()) {
    last_error_ = fault_;
    return models::DeviceStatus::kFault;
  }
  const int n = dof();
  if (state.position.size() != n) state.position.resize(n);
  if (state.velocity.size() != n) state.velocity.resize(n);
  if (state.effort.size() != n) state.effort.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointServo& j = joints_[i];
    state.position[i] = d_->qpos[j.qpos_adr];
    state.velocity[i] = d_->qvel[j.dof_adr];
    state.effort[i] = d_->actuator_force[j.actuator] + d_->qfrc_applied[j.dof_adr];
  }
  state.stamp_s = d_->time;
  return models::DeviceStatus::kOk;
}

models::DeviceStatus SimJointGroup::commandPosition(const Eigen::VectorXd& target) {
  if (!fault_.empty()) {
    last_error_ = fault_;
    return models::DeviceStatus::kFault;
  }
  if (target.size() != dof()) {
    std::string names;
    for (const auto& n : names_) {
      if (!names.empty()) names += ", ";
      names += n;
    }
    last_error_ = group_ + ".commandPosition: expected " + std::to_string(dof()) +
                  " joint targets (" + names + "), got " + std::to_string(target.size());
    return models::DeviceStatus::kInvalidInput;
  }
  // Joint limits are accepted to 1e-9 (rad or m), the rounding of a limit written in
  // degrees, and such targets are clamped onto the limit.
  constexpr double kLimitTolerance = 1e-9;
  for (int i = 0; i < dof(); ++i) {
    const JointServo& j = joints_[i];
    const double q = target[i];
    if (!std::isfinite(q)) {
      last_error_ =
          group_ + ".commandPosition: " + j.name + ": target is not finite (" + num(q) + ")";
      return models::DeviceStatus::kInvalidInput;
    }
    if (q < j.lower - kLimitTolerance) {
      last_error_ = group_ + ".commandPosition: " + j.name + ": target " + position(j, q) +
                    " is below the lower limit " + position(j, j.lower);
      return models::DeviceStatus::kInvalidInput;
    }
    if (q > j.upper + kLimitTolerance) {
      last_error_ = group_ + ".commandPosition: " + j.name + ": target " + position(j, q) +
                    " is above the upper limit " + position(j, j.upper);
      return models::DeviceStatus::kInvalidInput;
    }
  }
  for (int i = 0; i < dof(); ++i)
    target_[i] = std::clamp(target[i], joints_[i].lower, joints_[i].upper);
  last_error_.clear();
  return models::DeviceStatus::kOk;
}

// --- SimForceTorque -------------------------------------------------------------------------

SimForceTorque::SimForceTorque(const mjData* data, int force_adr, int torque_adr,
                               const Eigen::Matrix<double, 6, 1>& bias, double noise_force_N,
                               double noise_torque_Nm, std::uint64_t seed)
    : d_(data),
      force_adr_(force_adr),
      torque_adr_(torque_adr),
      bias_(bias),
      noise_force_N_(noise_force_N),
      noise_torque_Nm_(noise_torque_Nm) {
  reseed(seed);
}

void SimForceTorque::reseed(std::uint64_t seed) {
  // A stream of its own: the seed mixed with a constant naming the F/T noise.
  rng_.seed(splitmix64(seed ^ 0x6674'6e6f'6973'6521ull));  // "ftnoise!"
  fault_.clear();
}

double SimForceTorque::gaussian() {
  // Box-Muller on two 53-bit uniforms in [0, 1): sqrt(-2 ln(1 - u1)) cos(2 pi u2).
  const double u1 = double(rng_() >> 11) * 0x1.0p-53;
  const double u2 = double(rng_() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * M_PI * u2);
}

void SimForceTorque::trueReading(Eigen::Vector3d& force_N, Eigen::Vector3d& torque_Nm) const {
  for (int k = 0; k < 3; ++k) {
    force_N[k] = -d_->sensordata[force_adr_ + k];
    torque_Nm[k] = -d_->sensordata[torque_adr_ + k];
  }
}

models::DeviceStatus SimForceTorque::read(models::Wrench& wrench) {
  if (!present()) {
    last_error_ = "forceTorque.read: this world has no F/T sensor";
    return models::DeviceStatus::kFault;
  }
  if (!fault_.empty()) {
    last_error_ = fault_;
    return models::DeviceStatus::kFault;
  }
  trueReading(wrench.force_N, wrench.torque_Nm);
  wrench.force_N += bias_.head<3>();
  wrench.torque_Nm += bias_.tail<3>();
  if (noise_force_N_ > 0) {
    for (int k = 0; k < 3; ++k) wrench.force_N[k] += noise_force_N_ * gaussian();
  }
  if (noise_torque_Nm_ > 0) {
    for (int k = 0; k < 3; ++k) wrench.torque_Nm[k] += noise_torque_Nm_ * gaussian();
  }
  wrench.stamp_s = d_->time;
  return models::DeviceStatus::kOk;
}

}  // namespace linework::sim::detail
