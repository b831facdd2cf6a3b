// Fake hardware for the agents' unit tests (no simulator): a world that is exactly the
// believed models. The arm and platform track their commands perfectly at each tick of the
// clock; the bolt features and the operator's clicks are the model's points projected
// through the believed calibration; the stereo camera gives grey frames of the rig's size.
// So a Find (Manual), MoveP and MoveVF run end to end and end where the models say, to the
// controllers' own tolerances (setBoltOffset() puts the true bolt off the model's).
#pragma once

#include <mutex>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/system/hardware_instance.hpp>

namespace linework::testing {

class FakeJoints final : public models::Arm {
 public:
  FakeJoints(std::vector<std::string> names, Eigen::VectorXd q)
      : names_(std::move(names)), q_(q), target_(q) {}
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    s.position = q_;
    s.velocity = Eigen::VectorXd::Zero(q_.size());
    s.effort = Eigen::VectorXd::Zero(q_.size());
    return models::DeviceStatus::kOk;
  }
  models::DeviceStatus commandPosition(const Eigen::VectorXd& q) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (q.size() != q_.size() || !q.allFinite()) return models::DeviceStatus::kInvalidInput;
    target_ = q;
    ++commands_;
    return models::DeviceStatus::kOk;
  }
  std::string lastError() const override { return ""; }
  void tick() {
    std::lock_guard<std::mutex> lock(mutex_);
    q_ = target_;
  }
  Eigen::VectorXd position() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return q_;
  }
  int commands() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> names_;
  Eigen::VectorXd q_, target_;
  int commands_ = 0;
};

class FakeHardware final : public system::HardwareInstance,
                           models::Clock,
                           models::ServoFeatureSource,
                           models::ImagePointPicker,
                           models::StereoCamera {
 public:
  FakeHardware(const models::RobotModel& robot, const models::Environment& env,
               const models::StereoRig& rig)
      : robot_(robot),
        env_(env),
        rig_(rig),
        kin_(robot),
        arm_(robot.armJointNames(), kin_.armPositions(robot.state)),
        platform_(robot.platformJointNames(), kin_.platformPositions(robot.state)) {
    set_.name = "fake hardware";
    set_.clock = this;
    set_.arm = &arm_;
    set_.platform = &platform_;
    set_.stereo = this;
    set_.bolt_features = this;
    set_.picker = this;
  }

  models::HardwareSet& devices() override { return set_; }
  const FakeJoints& arm() const { return arm_; }
  /// The true bolt sits `offset_m` (in the model's tip frame) from where the model has it:
  /// MoveVF then has something to correct, and re-places the hole by about that much.
  void setBoltOffset(const Eigen::Vector3d& offset_m) { bolt_offset_m_ = offset_m; }
  /// Hardware without a stereo camera (a MoveVF on the images must say so).
  void removeStereo() { set_.stereo = nullptr; }
  void setCanMove(bool can, const std::string& why) {
    set_.can_move = can;
    set_.why_not_moving = why;
  }

  // Clock
  double now_s() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return t_s_;
  }
  models::DeviceStatus waitFor(double period_s) override {
    arm_.tick();
    platform_.tick();
    std::lock_guard<std::mutex> lock(mutex_);
    t_s_ += period_s;
    return models::DeviceStatus::kOk;
  }

  // Bolt features: the model's tip and tail, projected.
  double tailOffset_m() const override { return 0.05; }
  models::DeviceStatus measure(models::BoltImagePoints& p) override {
    const std::string tip = robot_.tool.held_object->tip_frame;
    const Eigen::VectorXd qp = platform_.position(), qa = arm_.position();
    const Eigen::Isometry3d T_world_tip =
        kin_.fkWorld(qp, qa, tip) * Eigen::Translation3d(bolt_offset_m_);
    const Eigen::Isometry3d T_world_left = kin_.fkWorld(qp, qa, robot_.stereo->frame);
    const Eigen::Vector3d pts[2] = {T_world_tip.translation(),
                                    T_world_tip * Eigen::Vector3d(0, 0, -tailOffset_m())};
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d l, r;
      if (!project(T_world_left, pts[k], l, r)) return models::DeviceStatus::kNoData;
      (k == 0 ? p.tip_px : p.tail_px)[0] = l;
      (k == 0 ? p.tip_px : p.tail_px)[1] = r;
    }
    p.frame = frame_++;
    p.stamp_s = now_s();
    return models::DeviceStatus::kOk;
  }
  std::string sourceName() const override { return "fake"; }

  // The operator: the DB's feature centre, projected (no rounding).
  models::DeviceStatus pick(const models::StereoFrame&, const std::string& feature,
                            Eigen::Vector2d& l, Eigen::Vector2d& r) override {
    const Eigen::Isometry3d T_world_left =
        kin_.fkWorld(platform_.position(), arm_.position(), robot_.stereo->frame);
    return project(T_world_left, env_.worldPose(feature).translation(), l, r)
               ? models::DeviceStatus::kOk
               : models::DeviceStatus::kNoData;
  }

  // Stereo camera: grey frames.
  const models::StereoRig& rig() const override { return rig_; }
  models::DeviceStatus grab(models::StereoFrame& f) override {
    for (models::Image* im : {&f.left, &f.right}) {
      im->width = rig_.left.width();
      im->height = rig_.left.height();
      im->channels = 1;
      im->data.assign(std::size_t(im->width * im->height), 128);
    }
    f.index = frames_++;
    f.stamp_s = now_s();
    f.frame_id = robot_.stereo->frame;
    return models::DeviceStatus::kOk;
  }
  std::string lastError() const override { return ""; }

 private:
  bool project(const Eigen::Isometry3d& T_world_left, const Eigen::Vector3d& p_world,
               Eigen::Vector2d& l, Eigen::Vector2d& r) const {
    const Eigen::Vector3d p_left = T_world_left.inverse() * p_world;
    const auto pl = rig_.left.project(p_left);
    const auto pr = rig_.right.project(rig_.T_right_left() * p_left);
    if (!pl || !pr) return false;
    l = *pl;
    r = *pr;
    return true;
  }

  models::RobotModel robot_;
  models::Environment env_;
  models::StereoRig rig_;
  models::Kinematics kin_;
  FakeJoints arm_, platform_;
  models::HardwareSet set_;
  mutable std::mutex mutex_;
  double t_s_ = 0.0;
  Eigen::Vector3d bolt_offset_m_ = Eigen::Vector3d::Zero();
  std::int64_t frame_ = 0, frames_ = 0;
};

}  // namespace linework::testing
