// SimHardware's state and devices (sim_hardware.hpp), shared by the files of sim_system/src.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/servo_features.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/sim_system/truth_observer.hpp>

namespace linework::sim_system {

/// The truth and its lock. Every access to `world` is under `mutex`.
struct SimWorld {
  models::RobotModel nominal_robot, true_robot;
  models::Environment nominal_env, true_env;
  models::StereoRig nominal_rig, true_rig;
  sim::Perturbation perturbation;
  double timestep_s = 0.001;
  sim::World world;
  sim::SimStereoCameraSetup camera_setup;
  std::mutex mutex;

  SimWorld(const models::RobotModel& robot, const models::Environment& env,
           const models::StereoRig& rig, sim::Perturbation p);
};

/// The simulated clock (file comment of sim_hardware.hpp).
class SimClock final : public models::Clock {
 public:
  SimClock(SimWorld& w, TruthObserver& observer, bool realtime);
  double now_s() const override;
  models::DeviceStatus waitFor(double period_s) override;
  std::string lastError() const override;

 private:
  SimWorld& w_;
  TruthObserver& observer_;
  bool realtime_;
  std::chrono::steady_clock::time_point wall_start_;
  double sim_start_s_ = 0.0;
  std::string last_error_;
};

/// A World device (arm or platform) under the lock.
class LockedArm final : public models::Arm {
 public:
  LockedArm(SimWorld& w, models::Arm& arm);
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override;
  models::DeviceStatus commandPosition(const Eigen::VectorXd& q) override;
  std::string lastError() const override;

 private:
  SimWorld& w_;
  models::Arm& arm_;
  std::vector<std::string> names_;
};

class LockedForceTorque final : public models::ForceTorqueSensor {
 public:
  explicit LockedForceTorque(SimWorld& w) : w_(w) {}
  models::DeviceStatus read(models::Wrench& wrench) override;
  std::string lastError() const override;

 private:
  SimWorld& w_;
};

class SimGripper final : public models::Gripper {
 public:
  explicit SimGripper(SimWorld& w) : w_(w) {}
  models::DeviceStatus command(models::GripperCommand command) override;
  models::DeviceStatus read(models::GripperState& state) override;
  std::string describe() const override;
  std::string lastError() const override { return ""; }

 private:
  SimWorld& w_;
  bool closed_ = true;
};

/// The rendered stereo pair; the renderer is made on the first grab's thread.
class LockedStereoCamera final : public models::StereoCamera {
 public:
  explicit LockedStereoCamera(SimWorld& w) : w_(w) {}
  ~LockedStereoCamera() override;
  const models::StereoRig& rig() const override { return w_.nominal_rig; }
  models::DeviceStatus grab(models::StereoFrame& frame) override;
  models::DeviceStatus setRegionsOfInterest(const models::PixelRegion& left,
                                            const models::PixelRegion& right) override;
  std::string lastError() const override;

 private:
  SimWorld& w_;
  std::unique_ptr<sim::Renderer> renderer_;
  std::unique_ptr<sim::SimStereoCamera> camera_;
  std::string last_error_;
  /// Makes the renderer and the camera on first use (under the lock); false with
  /// last_error_ when they cannot start.
  bool ensureCamera();
};

class LockedBoltFeatures final : public models::ServoFeatureSource {
 public:
  explicit LockedBoltFeatures(SimWorld& w);
  double tailOffset_m() const override;
  models::DeviceStatus start() override;
  models::DeviceStatus measure(models::BoltImagePoints& points) override;
  std::string sourceName() const override;
  std::string lastError() const override;

 private:
  SimWorld& w_;
  std::optional<sim::SimBoltFeatures> features_;
};

/// The simulated operator: the true hole centre, projected, to the nearest pixel.
class SimOperator final : public models::ImagePointPicker {
 public:
  explicit SimOperator(SimWorld& w) : w_(w) {}
  models::DeviceStatus pick(const models::StereoFrame& frame, const std::string& feature,
                            Eigen::Vector2d& left_px, Eigen::Vector2d& right_px) override;
  std::string lastError() const override { return last_error_; }

 private:
  SimWorld& w_;
  std::string last_error_;
};

/// The CG display's pictures of the believed DBs (sim_scene_renderer.cpp): a World built
/// from them for each picture, rendered under the lock (one EGL user at a time).
class SimSceneRenderer final : public models::SceneRenderer {
 public:
  explicit SimSceneRenderer(SimWorld& w) : w_(w) {}
  models::DeviceStatus render(const models::RobotModel& robot,
                              const models::Environment& environment, const models::SceneView& view,
                              models::Image& rgb) override;
  std::string lastError() const override { return last_error_; }

 private:
  SimWorld& w_;
  std::string last_error_;
};

}  // namespace linework::sim_system
