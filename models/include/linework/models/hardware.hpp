// Interfaces that hardware implements: cameras, the arm, the wrist F/T sensor.
//
// The simulation (sim/), dataset replay (datasets/) and real drivers implement them;
// vision and servo code talks only to these, so "simulated" is never a special
// case in the code that uses a device (DESIGN.md section 3).
//
// Real-time rules: every call returns a DeviceStatus and never throws; the
// read/grab calls fill caller-owned buffers so that a loop can reuse them without
// allocating once the sizes are known. Units are SI; time stamps are seconds on the
// device's clock (simulation time for the simulator).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>

namespace linework::models {

enum class DeviceStatus {
  kOk,            ///< The call did what it says.
  kNoData,        ///< Nothing new yet (try again); outputs unchanged.
  kEndOfStream,   ///< A finite source (a dataset) has no more frames.
  kInvalidInput,  ///< The command was refused (wrong size, not finite, out of limits).
  kFault,         ///< The device failed; see lastError().
};
std::string_view toString(DeviceStatus status);

/// An 8-bit image, rows top to bottom, pixels left to right, channels interleaved
/// (gray: 1, RGB: 3). Pixel (u, v) of channel c is data[(v * width + u) * channels + c].
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> data;
  double stamp_s = 0.0;

  bool empty() const { return data.empty(); }
};

/// A depth image in metres along the camera's z axis (not along the ray), same
/// layout as Image with one channel; 0 where there is no measurement.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;
  double stamp_s = 0.0;
};

/// One synchronised exposure of a stereo pair. Depth is optional (empty when the
/// source has none); when present it is registered to the left image.
struct StereoFrame {
  std::int64_t index = 0;  ///< Frame counter of the source, from 0.
  Image left;
  Image right;
  DepthImage depth_left;
  double stamp_s = 0.0;
};

class Camera {
 public:
  virtual ~Camera() = default;
  /// The calibrated model of this camera (what the user believes, not the truth).
  virtual const PinholeCamera& model() const = 0;
  virtual DeviceStatus grab(Image& image) = 0;
  virtual std::string lastError() const = 0;
};

class StereoCamera {
 public:
  virtual ~StereoCamera() = default;
  /// The calibrated rig (what the user believes, not the truth).
  virtual const StereoRig& rig() const = 0;
  virtual DeviceStatus grab(StereoFrame& frame) = 0;
  virtual std::string lastError() const = 0;
};

/// Measured state of the arm's movable joints in the Robot DB's arm order.
struct ArmState {
  Eigen::VectorXd position;  ///< rad (revolute) or m (prismatic).
  Eigen::VectorXd velocity;  ///< rad/s or m/s.
  Eigen::VectorXd effort;    ///< N m or N, as applied by the joint servos.
  double stamp_s = 0.0;
};

class Arm {
 public:
  virtual ~Arm() = default;
  /// Number of movable arm joints (the size of every vector here).
  virtual int dof() const = 0;
  /// Joint names in the order of the vectors (the Robot DB's arm order).
  virtual const std::vector<std::string>& jointNames() const = 0;
  virtual DeviceStatus read(ArmState& state) = 0;
  /// Sets the joint servo targets (position control). Refused with kInvalidInput
  /// when the size is wrong, an entry is not finite or outside the joint limits.
  virtual DeviceStatus commandPosition(const Eigen::VectorXd& position_target) = 0;
  virtual std::string lastError() const = 0;
};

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
