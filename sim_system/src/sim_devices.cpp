// The simulated devices behind the seam (sim_hardware_impl.hpp).
#include <cmath>
#include <thread>

#include "sim_hardware_impl.hpp"

namespace linework::sim_system {

SimWorld::SimWorld(const models::RobotModel& robot, const models::Environment& env,
                   const models::StereoRig& rig, sim::Perturbation p)
    : nominal_robot(robot),
      true_robot(sim::perturbRobot(robot, p)),
      nominal_env(env),
      true_env(sim::perturbEnvironment(env, p)),
      nominal_rig(rig),
      true_rig(sim::perturbRig(rig, p)),
      perturbation(std::move(p)),
      timestep_s(sim::WorldOptions{}.timestep_s),
      world(sim::World::build(true_robot, true_env,
                              sim::worldOptions(perturbation,
                                                [&] {
                                                  sim::WorldOptions o;
                                                  o.seed = perturbation.seed;
                                                  return o;
                                                }()))),
      camera_setup(sim::simCameraSetup(nominal_rig, perturbation, nominal_robot.stereo->frame)) {}

SimClock::SimClock(SimWorld& w, TruthObserver& observer, bool realtime)
    : w_(w),
      observer_(observer),
      realtime_(realtime),
      wall_start_(std::chrono::steady_clock::now()) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  sim_start_s_ = w_.world.time_s();
}

double SimClock::now_s() const {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return w_.world.time_s();
}

models::DeviceStatus SimClock::waitFor(double period_s) {
  using Clock = std::chrono::steady_clock;
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    last_error_ = "the period must be > 0 s";
    return models::DeviceStatus::kInvalidInput;
  }
  Clock::time_point due;
  {
    std::lock_guard<std::mutex> lock(w_.mutex);
    w_.world.step(std::max(1, int(std::lround(period_s / w_.timestep_s))));
    observer_.sample();
    if (!realtime_) return models::DeviceStatus::kOk;
    const auto sim_elapsed = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(w_.world.time_s() - sim_start_s_));
    const auto now = Clock::now();
    due = wall_start_ + sim_elapsed;
    // Behind the wall clock by more than 50 ms (the simulation waited for a command, or
    // the machine is slow): pace from now on instead of catching up at full speed, so a
    // motion always takes its simulated time in wall time.
    if (due + std::chrono::milliseconds(50) < now) {
      wall_start_ = now - sim_elapsed;
      due = now;
    }
  }
  std::this_thread::sleep_until(due);
  return models::DeviceStatus::kOk;
}

std::string SimClock::lastError() const { return last_error_; }

LockedArm::LockedArm(SimWorld& w, models::Arm& arm) : w_(w), arm_(arm), names_(arm.jointNames()) {}

models::DeviceStatus LockedArm::read(models::ArmState& s) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return arm_.read(s);
}

models::DeviceStatus LockedArm::commandPosition(const Eigen::VectorXd& q) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return arm_.commandPosition(q);
}

std::string LockedArm::lastError() const {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return arm_.lastError();
}

models::DeviceStatus LockedForceTorque::read(models::Wrench& wrench) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return w_.world.forceTorque().read(wrench);
}

std::string LockedForceTorque::lastError() const {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return w_.world.forceTorque().lastError();
}

models::DeviceStatus SimGripper::command(models::GripperCommand command) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  closed_ = command == models::GripperCommand::kClose;
  return models::DeviceStatus::kOk;
}

models::DeviceStatus SimGripper::read(models::GripperState& state) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  state.closed = closed_;
  state.holding = true;
  state.stamp_s = w_.world.time_s();
  return models::DeviceStatus::kOk;
}

std::string SimGripper::describe() const {
  return "simulated gripper (the simulation holds the bolt fixed in the gripper)";
}

LockedStereoCamera::~LockedStereoCamera() {
  std::lock_guard<std::mutex> lock(w_.mutex);
  camera_.reset();
  renderer_.reset();
}

bool LockedStereoCamera::ensureCamera() {
  if (camera_) return true;
  try {
    sim::RendererOptions ro;
    ro.max_width_px = 2048;  // a supersampled (x2) ideal render with the lens's margin
    ro.max_height_px = 2048;
    renderer_ = std::make_unique<sim::Renderer>(w_.world, ro);
    sim::SimStereoCameraOptions base;
    base.seed = w_.perturbation.seed;
    camera_ = std::make_unique<sim::SimStereoCamera>(w_.world, *renderer_, w_.camera_setup,
                                                     sim::simCameraOptions(w_.perturbation, base));
    return true;
  } catch (const std::exception& e) {
    last_error_ = std::string("the simulated stereo camera cannot start: ") + e.what();
    if (renderer_) renderer_->release();
    camera_.reset();
    return false;
  }
}

models::DeviceStatus LockedStereoCamera::grab(models::StereoFrame& frame) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  if (!ensureCamera()) return models::DeviceStatus::kFault;
  const models::DeviceStatus st = camera_->grab(frame);
  if (st == models::DeviceStatus::kOk) frame.frame_id = w_.camera_setup.left_frame;
  last_error_ = camera_->lastError();
  renderer_->release();  // the next grab may come from another thread
  return st;
}

models::DeviceStatus LockedStereoCamera::setRegionsOfInterest(const models::PixelRegion& left,
                                                              const models::PixelRegion& right) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  if (!ensureCamera()) return models::DeviceStatus::kFault;
  renderer_->release();
  const models::DeviceStatus st = camera_->setRegionsOfInterest(left, right);
  last_error_ = camera_->lastError();
  return st;
}

std::string LockedStereoCamera::lastError() const { return last_error_; }

LockedBoltFeatures::LockedBoltFeatures(SimWorld& w) : w_(w) {
  sim::SimBoltFeaturesOptions fo;
  fo.tip_frame = w.nominal_robot.tool.held_object->tip_frame;
  fo.seed = w.perturbation.seed;
  fo.latency_frames = w.perturbation.sensors.latency_frames;
  features_.emplace(w.world, w.camera_setup, fo);
}

double LockedBoltFeatures::tailOffset_m() const { return features_->tailOffset_m(); }

models::DeviceStatus LockedBoltFeatures::start() {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return features_->start();
}

models::DeviceStatus LockedBoltFeatures::measure(models::BoltImagePoints& points) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return features_->measure(points);
}

std::string LockedBoltFeatures::sourceName() const { return features_->sourceName(); }

std::string LockedBoltFeatures::lastError() const {
  std::lock_guard<std::mutex> lock(w_.mutex);
  return features_->lastError();
}

models::DeviceStatus SimOperator::pick(const models::StereoFrame&, const std::string& feature,
                                       Eigen::Vector2d& left_px, Eigen::Vector2d& right_px) {
  std::lock_guard<std::mutex> lock(w_.mutex);
  Eigen::Isometry3d T_world_left, T_world_feature;
  try {
    T_world_left =
        w_.world.trueWorldPose(w_.camera_setup.left_frame) * w_.camera_setup.T_frame_left_true;
    T_world_feature = w_.world.trueWorldPose(feature);
  } catch (const std::out_of_range& e) {
    last_error_ = e.what();
    return models::DeviceStatus::kInvalidInput;
  }
  const Eigen::Vector3d c_left = T_world_left.inverse() * T_world_feature.translation();
  const auto pl = w_.true_rig.left.project(c_left);
  const auto pr = w_.true_rig.right.project(w_.true_rig.T_right_left() * c_left);
  if (!pl || !pr) {
    last_error_ = "the operator does not see " + feature + " in both images";
    return models::DeviceStatus::kNoData;
  }
  left_px = pl->array().round().matrix();
  right_px = pr->array().round().matrix();
  return models::DeviceStatus::kOk;
}

}  // namespace linework::sim_system
