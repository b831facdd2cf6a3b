// The CG display's pictures of what the controller believes (sim_hardware_impl.hpp).
#include "sim_hardware_impl.hpp"

namespace linework::sim_system {

models::DeviceStatus SimSceneRenderer::render(const models::RobotModel& robot,
                                              const models::Environment& environment,
                                              const models::SceneView& view, models::Image& rgb) {
  // One EGL user at a time: the stereo camera renders under the same lock.
  std::lock_guard<std::mutex> lock(w_.mutex);
  try {
    // The believed DBs as a world of their own: the robot at robot.state (World::build
    // starts there), the objects where the Environment DB has them.
    const sim::World believed = sim::World::build(robot, environment);
    sim::RendererOptions ro;
    ro.max_width_px = std::max(view.width_px, 64);
    ro.max_height_px = std::max(view.height_px, 64);
    sim::Renderer renderer(believed, ro);
    const sim::RenderStatus st =
        renderer.renderView(believed, view.eye_world_m, view.look_at_world_m, view.width_px,
                            view.height_px, view.fovy_deg, rgb);
    if (st != sim::RenderStatus::kOk) {
      last_error_ = "render failed: " + renderer.lastError();
      return st == sim::RenderStatus::kInvalidInput ? models::DeviceStatus::kInvalidInput
                                                    : models::DeviceStatus::kFault;
    }
  } catch (const std::exception& e) {
    last_error_ = std::string("cannot draw the believed scene: ") + e.what();
    return models::DeviceStatus::kFault;
  }
  return models::DeviceStatus::kOk;
}

}  // namespace linework::sim_system
