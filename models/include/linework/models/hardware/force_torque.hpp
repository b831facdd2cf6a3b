// The wrist force/torque sensor.
#pragma once

#include <Eigen/Core>
#include <string>

#include <linework/models/hardware/device.hpp>

namespace linework::models {

/// A force/torque measurement, expressed in the sensor frame: the wrench that the
/// tool side (everything mounted distal of the sensor) applies to the sensor, force
/// in N and torque in N m about the sensor frame origin. At rest without contact it
/// is the tool's weight: force = m_tool * g_sensor, with g_sensor the gravity vector
/// (pointing down, 9.81 m/s^2) expressed in the sensor frame; a contact that pushes
/// the tool back towards the arm adds a force pointing from the tool to the arm.
struct Wrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  double stamp_s = 0.0;
};

class ForceTorqueSensor {
 public:
  virtual ~ForceTorqueSensor() = default;
  virtual DeviceStatus read(Wrench& wrench) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
