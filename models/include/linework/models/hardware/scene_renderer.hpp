// The CG display's pictures: the robot and the work objects drawn from what the
// controller believes (the Robot DB at its present state, the Environment DB), as the
// paper's CG display draws them.
#pragma once

#include <Eigen/Core>
#include <string>

#include <linework/models/environment.hpp>
#include <linework/models/hardware/device.hpp>
#include <linework/models/hardware/stereo_camera.hpp>
#include <linework/models/robot.hpp>

namespace linework::models {

struct SceneView {
  Eigen::Vector3d eye_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at_world_m = Eigen::Vector3d::UnitX();
  int width_px = 800;
  int height_px = 600;
  double fovy_deg = 35.0;
};

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;
  /// Draws `robot` (at robot.state) and `environment` into an RGB image.
  virtual DeviceStatus render(const RobotModel& robot, const Environment& environment,
                              const SceneView& view, Image& rgb) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
