// The hardware seam: every device the agents drive or read, in one bundle.
//
// A driver author implements the interfaces of this folder, one class per device kind,
// and hands the agents a HardwareSet of them. Two implementations ship: the simulation
// (sim_system/sim_hardware.hpp) and a recording (datasets/replay_hardware.hpp); fakes for
// unit tests are in fakes.hpp. The believed models (Robot and Environment DBs,
// calibration) belong to the agents, never to the hardware: a device gives measurements,
// not beliefs (StereoCamera::rig() is the calibration the user gave it).
//
// The pointers are not owned; the implementation that fills the set outlives the agents
// that use it. Calls may come from several agent threads: an implementation serialises
// what must be (the simulation steps and renders under one lock).
#pragma once

#include <string>

#include <linework/models/hardware/arm.hpp>
#include <linework/models/hardware/clock.hpp>
#include <linework/models/hardware/force_torque.hpp>
#include <linework/models/hardware/gripper.hpp>
#include <linework/models/hardware/image_point_picker.hpp>
#include <linework/models/hardware/scene_renderer.hpp>
#include <linework/models/hardware/servo_features.hpp>
#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::models {

struct HardwareSet {
  std::string name;         ///< For messages: "simulation", "replay of DIR".
  Clock* clock = nullptr;   ///< Required.
  Arm* arm = nullptr;       ///< Required (replay: read-only).
  Arm* platform = nullptr;  ///< Required (replay: read-only).
  ForceTorqueSensor* wrist_ft = nullptr;
  Gripper* gripper = nullptr;
  StereoCamera* stereo = nullptr;
  /// The bolt's image points for MoveVF; nullptr when this hardware has none.
  ServoFeatureSource* bolt_features = nullptr;
  /// The stereo camera's frame period (MoveVF runs one iteration per frame), s.
  double camera_period_s = 0.02;
  ImagePointPicker* picker = nullptr;  ///< The operator's clicks (Manual Find).
  SceneRenderer* renderer = nullptr;   ///< The CG display's pictures.
  /// False for hardware whose arm and platform cannot move (a recording): the motion
  /// commands are refused with `why_not_moving`.
  bool can_move = true;
  std::string why_not_moving;

  /// "" when every required device is there, else which is missing.
  std::string validate() const {
    if (!clock) return name + ": no clock";
    if (!arm) return name + ": no arm";
    if (!platform) return name + ": no platform";
    return "";
  }
};

}  // namespace linework::models
