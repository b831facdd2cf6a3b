// SimHardware (sim_hardware.hpp): the simulated world behind the seam, its recording truth
// and its observer.
#include <linework/datasets/recorder.hpp>
#include <linework/models/number_text.hpp>
#include <linework/sim/perturbation.hpp>

#include "sim_hardware_impl.hpp"

namespace linework::sim_system {
namespace {

sim::Perturbation drawn(const system::SystemConfig& config, const models::RobotModel& robot,
                        const models::Environment& env) {
  sim::Perturbation p;
  if (!config.perturbation_file.empty())
    p = sim::loadPerturbation(config.perturbation_file, config.seed, robot, env);
  p.seed = config.seed;
  return p;
}

const models::RobotModel& checkedRobot(const models::RobotModel& robot) {
  if (!robot.stereo) throw std::invalid_argument("the robot has no stereo camera mount");
  if (!robot.tool.held_object) throw std::invalid_argument("the robot holds no bolt");
  return robot;
}

}  // namespace

struct SimHardware::Impl final : system::RecordingTruth {
  SimWorld w;
  TruthObserver observer;
  SimClock clock;
  LockedArm arm, platform;
  LockedForceTorque ft;
  SimGripper gripper;
  LockedStereoCamera stereo;
  LockedBoltFeatures bolt_features;
  SimOperator picker;
  SimSceneRenderer renderer;
  models::HardwareSet set;

  Impl(const system::SystemConfig& config, const models::RobotModel& robot,
       const models::Environment& env, const models::StereoRig& rig)
      : w(checkedRobot(robot), env, rig, drawn(config, robot, env)),
        observer(w.world, w.camera_setup, w.nominal_robot),
        clock(w, observer, config.realtime),
        arm(w, w.world.arm()),
        platform(w, w.world.platform()),
        ft(w),
        gripper(w),
        stereo(w),
        bolt_features(w),
        picker(w),
        renderer(w) {
    set.name = "simulation";
    set.clock = &clock;
    set.arm = &arm;
    set.platform = &platform;
    set.wrist_ft = &ft;
    set.gripper = &gripper;
    set.stereo = &stereo;
    set.bolt_features = &bolt_features;
    set.camera_period_s = 0.02;  // 50 Hz, the simulated pair's rate
    set.picker = &picker;
    set.renderer = &renderer;
  }

  void annotateFrame(const std::string& camera, const std::string& tcp, const std::string& tip,
                     const std::string& hole, datasets::RecordedFrame& f) override {
    std::lock_guard<std::mutex> lock(w.mutex);
    const auto truth = [&](const std::string& name) {
      try {
        f.truth_poses.push_back({0, name, w.world.trueWorldPose(name)});
      } catch (const std::out_of_range&) {
        // A feature that is not a frame of the World (none in the bundled scenes).
      }
    };
    f.truth_poses.push_back(
        {0, camera,
         w.world.trueWorldPose(w.camera_setup.left_frame) * w.camera_setup.T_frame_left_true});
    for (const auto& o : w.nominal_env.objects()) {
      truth(o.name);
      for (const auto& ft : o.features) truth(ft.name);
    }
    truth(tcp);
    truth(tip);
    try {
      f.truth_points.push_back({0, hole, w.world.trueWorldPose(hole).translation()});
    } catch (const std::out_of_range&) {
    }
  }

  std::string movevfColumns() const override {
    return "true_tip_x,true_tip_y,true_tip_z,true_hole_x,true_hole_y,true_hole_z";
  }

  std::string movevfValues(const std::string& tip, const std::string& hole) override {
    std::lock_guard<std::mutex> lock(w.mutex);
    const Eigen::Vector3d t = w.world.trueWorldPose(tip).translation();
    const Eigen::Vector3d h = w.world.trueWorldPose(hole).translation();
    std::string s;
    for (int i = 0; i < 6; ++i) s += (i ? "," : "") + models::exactText(i < 3 ? t[i] : h[i - 3]);
    return s;
  }
};

SimHardware::SimHardware(const system::SystemConfig& config, const models::RobotModel& robot,
                         const models::Environment& environment, const models::StereoRig& rig)
    : impl_(std::make_unique<Impl>(config, robot, environment, rig)) {}

SimHardware::~SimHardware() = default;

models::HardwareSet& SimHardware::devices() { return impl_->set; }

system::RecordingTruth* SimHardware::recordingTruth() { return impl_.get(); }

system::RunTruth SimHardware::truth() const {
  system::RunTruth t;
  t.perturbation_yaml = sim::toYaml(impl_->w.perturbation);
  t.description = sim::describe(impl_->w.perturbation);
  return t;
}

std::string SimHardware::observe(const tasks::CommandTable& table, tasks::TaskReport& report) {
  {
    std::lock_guard<std::mutex> lock(impl_->w.mutex);
    impl_->observer.score(table, report);
  }
  return truthCheck(report);
}

system::HardwareFactory simHardwareFactory() {
  return [](const system::SystemConfig& config, const models::RobotModel& robot,
            const models::Environment& environment,
            const models::StereoRig& rig) -> std::unique_ptr<system::HardwareInstance> {
    return std::make_unique<SimHardware>(config, robot, environment, rig);
  };
}

}  // namespace linework::sim_system
