// The ArmController (system.hpp): executes the MotionPlanner's planned moves (ControlMoveP),
// MoveVF, MoveFC and Gripper on the arm, wrist F/T sensor, gripper and bolt features of the
// hardware seam, paced by its clock. Publishes "robot_state" during motions; after each
// sends UpdateRobotDB (its measured joints) to the others, and after a MoveVF the hole's
// new place (UpdateEnvironmentDB) to every agent, itself included.
#include <cmath>
#include <numbers>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/relay.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/log.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/move_fc.hpp>
#include <linework/servo/move_p.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/servo/move_vf_error.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/vision/bolt_features.hpp>

#include "../pictures.hpp"
#include "../run_recorder.hpp"
#include "../util.hpp"
#include "agent_dbs.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Envelope;
using agents::Message;
using tasks::CommandResult;

class ArmControllerAgent final : public HostedAgent {
 public:
  explicit ArmControllerAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        dbs_(env.robot, env.environment),
        hw_(*env.hardware),
        ctl_(dbs_.robot, *hw_.arm),
        tcp_(env.robot.tool.tcp_frame),
        tip_(env.robot.tool.held_object ? env.robot.tool.held_object->tip_frame : tcp_) {}

  void serve(agents::Agent& agent) override {
    dbs_.serve(agent);
    agent.on("ControlMoveP", [this, &agent](const Envelope& e) {
      return agents::formatResult(kName, "ControlMoveP", controlMoveP(agent, e));
    });
    registry_.bind("MoveVF",
                   [this, &agent](const tasks::CommandLine& l, const tasks::CancelToken& c) {
                     return moveVF(agent, l, c);
                   });
    registry_.bind("MoveFC",
                   [this, &agent](const tasks::CommandLine& l, const tasks::CancelToken& c) {
                     return moveFC(agent, l, c);
                   });
    registry_.bind("Gripper", [this](const tasks::CommandLine& l, const tasks::CancelToken&) {
      return gripper(l);
    });
    agents::serveCommands(agent, registry_, dbs_.context);
  }

 private:
  static constexpr const char* kName = "ArmController";

  /// "" when the hardware moves, else the refusal of `command`.
  std::string cannotMove(const std::string& command) const {
    if (hw_.can_move) return "";
    return command + " refused: " + hw_.why_not_moving;
  }

  /// One control period on the hardware's clock; false to stop (host stop, abort, fault).
  bool waitPeriod(agents::Agent& agent, double period_s, const tasks::CancelToken* cancel) {
    if (hw_.clock->waitFor(period_s) != models::DeviceStatus::kOk) {
      log::error("system", std::string(kName) + ": clock: " + hw_.clock->lastError());
      return false;
    }
    publishState(agent);
    return !env_.stop.load() && !(cancel && cancel->cancelled());
  }

  void publishState(agents::Agent& agent) {
    if (++period_count_ % 10 != 0) return;
    std::vector<std::string> f = {detail::exact(hw_.clock->now_s())};
    for (int i = 0; i < ctl_.measured().position.size(); ++i)
      f.push_back(detail::exact(ctl_.measured().position[i]));
    agent.link().publish("robot_state", Message{kName, "RobotState", f});
  }

  void afterMotion(agents::Agent& agent) {
    ctl_.readNow();
    ctl_.storeState(dbs_.robot);
    dbs_.refresh();
    agents::notify(agent, dbAgents(), "UpdateRobotDB",
                   robotStateFields(dbs_.robot, dbs_.robot.armJointNames(), hw_.clock->now_s()));
  }

  /// The command's span on the hardware's clock, at full precision: the truth observer
  /// takes its samples at these times.
  void addTimes(CommandResult& r, double t_start_s) const {
    r.values.emplace_back("t_start_s", detail::exact(t_start_s));
    r.values.emplace_back("t_end_s", detail::exact(hw_.clock->now_s()));
  }

  CommandResult controlMoveP(agents::Agent& agent, const Envelope& e) {
    const ControlMoveP m = decodeControlMoveP(e.message.fields, dbs_.context, e.peer);
    if (const std::string why = cannotMove("ControlMoveP"); !why.empty())
      return CommandResult::failure(why);
    const servo::MoveP movep(dbs_.robot, dbs_.env);
    const servo::PaperMotionParameters motion{m.velocity_cmps, m.angular_velocity_degps,
                                              m.sampling_ms};
    const servo::MovePPlan plan = movep.planPlanned(m.T_base_start, m.T_base_goal, m.robot_frame,
                                                    motion, m.control_period_s, 1e-6, ctl_);
    if (!plan.ok()) return CommandResult::failure(detail::oneLine(plan.message));
    log::info("system", std::string(kName) + ": ControlMoveP: executing a " +
                            detail::fixed(plan.trajectory.duration(), 3) + " s move");
    const double t0 = hw_.clock->now_s();
    const servo::MovePSummary s =
        movep.execute(plan, ctl_, [&] { return waitPeriod(agent, m.control_period_s, nullptr); });
    afterMotion(agent);
    CommandResult r;
    // Not settled is a failure: the arm did not reach the goal (e.g. the bolt touched).
    r.status = s.status == servo::MovePStatus::kDone ? tasks::CommandStatus::Succeeded
                                                     : tasks::CommandStatus::Failed;
    r.message = detail::oneLine(s.report());
    detail::addValue(r, "path_length_mm", 1e3 * s.path_length_m, 2);
    detail::addValue(r, "model_final_error_mm", 1e3 * s.tracking.final_position_error_m, 4);
    addTimes(r, t0);
    return r;
  }

  servo::MoveVFRequest moveVFRequest(const tasks::CommandLine& line,
                                     const std::string& hole) const {
    const models::Kinematics kin(dbs_.robot);
    const Eigen::Isometry3d T_bw = dbs_.T_base_world();
    servo::MoveVFRequest req;
    req.T_base_left = T_bw * kin.fkWorld(dbs_.robot.state, dbs_.robot.stereo->frame);
    req.T_left_hole = req.T_base_left.inverse() * T_bw * dbs_.env.worldPose(hole);
    req.gain.law =
        line.word("gain") == "Adaptive" ? servo::GainLaw::kAdaptive : servo::GainLaw::kConstant;
    req.gain.lambda_0 = line.number("lambda_0");
    req.gain.lambda_inf = line.number("lambda_inf");
    req.gain.lambda_slope_0 = line.number("lambda_slope_0");
    req.filter_time_constant_s = line.number("filter");
    req.tolerance_px = line.number("tolerance");
    req.hold_frames = int(std::lround(line.number("hold_frames")));
    req.approach_m = line.number("approach");
    req.timeout_s = line.number("timeout");
    req.max_velocity_mps = line.number("max_velocity");
    req.max_angular_velocity_radps = line.number("max_angular_velocity");
    return req;
  }

  CommandResult moveVF(agents::Agent& agent, const tasks::CommandLine& line,
                       const tasks::CancelToken& cancel) {
    if (const std::string why = cannotMove("MoveVF"); !why.empty())
      return CommandResult::failure(why);
    if (!env_.rig) return CommandResult::failure("MoveVF: no stereo calibration");
    std::optional<vision::StereoBoltFeatures> from_images;
    std::string why_no_features;
    models::ServoFeatureSource* const source = boltFeatures(from_images, why_no_features);
    if (!source) return CommandResult::failure("MoveVF: " + why_no_features);
    const std::string hole = line.word("target");
    servo::PoseStreamerOptions so;
    so.period_s = hw_.camera_period_s;  // one camera frame
    so.max_linear_mps = line.number("max_velocity");
    so.max_angular_radps = line.number("max_angular_velocity");
    servo::PoseStreamer streamer(dbs_.robot, *hw_.arm, tip_, so);
    if (streamer.start() != servo::StreamStatus::kOk)
      return CommandResult::failure("MoveVF: cannot start the arm stream: " + streamer.lastError());
    models::ServoFeatureSource* features = source;
    std::optional<RecordedFeatures> recorded;
    if (env_.recorder) {
      env_.recorder->beginMoveVF();
      features = &recorded.emplace(*source, *hw_.clock, *env_.recorder, tip_, hole);
    }
    if (features->start() != models::DeviceStatus::kOk)
      return CommandResult::failure("MoveVF: the bolt features cannot start: " +
                                    features->lastError());
    const servo::MoveVFRequest req = moveVFRequest(line, hole);
    const double t0 = hw_.clock->now_s();
    const servo::MoveVF vf(*env_.rig);
    const servo::MoveVFSummary s =
        vf.run(req, streamer, *features, [&] { return waitPeriod(agent, so.period_s, &cancel); });
    afterMotion(agent);
    CommandResult r;
    r.status = s.ok() ? tasks::CommandStatus::Succeeded : tasks::CommandStatus::Failed;
    r.message =
        detail::oneLine("MoveVF " + std::string(servo::toString(s.status)) + ": " + s.report());
    r.values.emplace_back("feature_source", features->sourceName());
    if (s.ok()) addPredictedAxisError(hole, req, s, r);  // before the hole is re-placed
    if (s.ok()) replaceHole(agent, hole, req.approach_m, r);
    detail::addValue(r, "iterations", double(s.iterations), 0);
    detail::addValue(r, "final_error_px", s.final_error_px, 3);
    detail::addValue(r, "final_controllable_error_px", s.final_controllable_error_px, 4);
    detail::addValue(r, "final_standard_error_px", s.final_standard_error_px, 4);
    detail::addValue(r, "settle_frames", double(s.settle_frames), 0);
    detail::addValue(r, "settle_corrections", double(s.settle_corrections), 0);
    // MoveVF's hole input, for the truth observer's true_input_* figures.
    r.values.emplace_back("hole_input_left_m", detail::vectorText(req.T_left_hole.translation()));
    r.values.emplace_back("hole_input_axis_left",
                          detail::vectorText(req.T_left_hole.linear().col(2)));
    addTimes(r, t0);
    if (!env_.config.out_dir.empty()) {
      std::vector<std::vector<double>> rows;
      for (const auto& h : s.history) rows.push_back({h.t_s, h.error_px});
      writeServoData(env_.config.out_dir + "/movevf.dat",
                     "t_s error_px (MoveVF image error, RMS of 8 coordinates)", rows);
    }
    return r;
  }

  /// MoveVF's predicted end error across the hole axis (servo/move_vf_error.hpp) in the
  /// believed hole frame's x, y: predicted_axis_cov_mm2 = xx,xy,yy (mm^2) and
  /// predicted_axis_sigma_mm = sqrt(trace). Nothing when the hole has no measured
  /// covariance or MoveVF did not settle.
  void addPredictedAxisError(const std::string& hole, const servo::MoveVFRequest& req,
                             const servo::MoveVFSummary& s, CommandResult& r) const {
    const auto it = dbs_.covariance.find(hole);
    if (it == dbs_.covariance.end()) return;
    const Eigen::Matrix3d R_world_left =
        dbs_.T_base_world().linear().transpose() * req.T_base_left.linear();
    const std::optional<Eigen::Matrix2d> cov = servo::predictedAxisCovariance(
        dbs_.env.worldPose(hole), it->second, req.approach_m,
        R_world_left * s.final_tip_covariance_left_m2 * R_world_left.transpose());
    if (!cov) return;
    const Eigen::Matrix2d mm2 = 1e6 * *cov;
    r.values.emplace_back(
        "predicted_axis_cov_mm2",
        detail::exact(mm2(0, 0)) + "," + detail::exact(mm2(0, 1)) + "," + detail::exact(mm2(1, 1)));
    detail::addValue(r, "predicted_axis_sigma_mm", std::sqrt(mm2.trace()), 3);
  }

  /// MoveVF's bolt points (SystemConfig::bolt_features): the hardware's own source, or the
  /// bolt measured in the stereo camera's frames, predicted from this agent's Robot DB at
  /// the arm's measured joints (the platform as the DB has it). nullptr with `why`.
  models::ServoFeatureSource* boltFeatures(std::optional<vision::StereoBoltFeatures>& images,
                                           std::string& why) {
    if (env_.config.bolt_features != "images") {
      if (!hw_.bolt_features) why = hw_.name + " has no bolt feature source";
      return hw_.bolt_features;
    }
    if (!hw_.stereo) {
      why = "bolt_features: images, but " + hw_.name + " has no stereo camera";
      return nullptr;
    }
    try {
      const vision::BoltShape shape = vision::BoltShape::fromRobot(dbs_.robot);
      auto kin = std::make_shared<const models::Kinematics>(dbs_.robot);
      const Eigen::VectorXd q_platform = kin->platformPositions(dbs_.robot.state);
      const std::string camera = dbs_.robot.stereo->frame;
      models::Arm* arm = hw_.arm;
      const std::string tip = tip_;
      auto predict = [kin, q_platform, camera, arm, tip](Eigen::Isometry3d& T_left_tip,
                                                         double& stamp_s, std::string& reason) {
        models::ArmState s;
        if (arm->read(s) != models::DeviceStatus::kOk) {
          reason = "the arm's joints: " + arm->lastError();
          return false;
        }
        T_left_tip = kin->fkWorld(q_platform, s.position, camera).inverse() *
                     kin->fkWorld(q_platform, s.position, tip);
        stamp_s = s.stamp_s;
        return true;
      };
      return &images.emplace(*hw_.stereo, *env_.rig, shape, std::move(predict));
    } catch (const std::exception& e) {
      why = std::string("the bolt cannot be measured in the images: ") + e.what();
      return nullptr;
    }
  }

  /// Aligned: the images say the tip is on the hole axis, approach_m before the entry. That
  /// relative measurement does not carry the mount error of Find's world pose (it keeps
  /// Find's own image error), so the hole is re-placed there (axis = the tip's z), in
  /// every agent's Environment DB, this one's included, by the one update path.
  void replaceHole(agents::Agent& agent, const std::string& hole, double approach_m,
                   CommandResult& r) {
    const models::Kinematics k(dbs_.robot);
    const Eigen::Isometry3d T_world_tip_model = k.fkWorld(dbs_.robot.state, tip_);
    EnvironmentUpdate u;
    u.feature = hole;
    u.source = "MoveVF";
    u.T_world_feature = T_world_tip_model;
    u.T_world_feature.translation() = T_world_tip_model * Eigen::Vector3d(0, 0, approach_m);
    const Eigen::Vector3d before = dbs_.env.worldPose(hole).translation();
    const std::vector<std::string> fields = encode(u);
    dbs_.applyEnvironmentUpdate(decodeEnvironmentUpdate(fields, dbs_.context, kName));
    detail::addValue(r, "hole_update_mm",
                     1e3 * (dbs_.env.worldPose(hole).translation() - before).norm(), 2);
    agents::notify(agent, dbAgents(), "UpdateEnvironmentDB", fields);
  }

  servo::MoveFCRequest moveFCRequest(const tasks::CommandLine& line,
                                     const std::string& hole) const {
    servo::MoveFCRequest req;
    req.T_base_hole = dbs_.T_base_world() * dbs_.env.worldPose(hole);
    req.force_N = line.number("force");
    req.depth_m = line.number("depth");
    req.force_limit_N = line.number("force_limit");
    req.spiral_pitch_m = line.number("spiral_pitch");
    req.spiral_radius_m = line.number("spiral_radius");
    req.spiral_speed_mps = line.number("spiral_speed");
    req.timeout_s = line.number("timeout");
    req.mass_kg = line.number("mass");
    req.damping_ratio = line.number("damping_ratio");
    req.lateral_stiffness_Npm = line.number("lateral_stiffness");
    req.tilt_stiffness_Nmprad = line.number("tilt_stiffness");
    req.force_filter_hz = line.number("force_filter");
    return req;
  }

  CommandResult moveFC(agents::Agent& agent, const tasks::CommandLine& line,
                       const tasks::CancelToken& cancel) {
    if (const std::string why = cannotMove("MoveFC"); !why.empty())
      return CommandResult::failure(why);
    if (!hw_.wrist_ft)
      return CommandResult::failure("MoveFC: " + hw_.name + " has no wrist F/T sensor");
    const std::string hole = line.word("target");
    servo::PoseStreamerOptions so;
    so.period_s = 0.002;
    servo::PoseStreamer streamer(dbs_.robot, *hw_.arm, tip_, so);
    if (streamer.start() != servo::StreamStatus::kOk)
      return CommandResult::failure("MoveFC: cannot start the arm stream: " + streamer.lastError());
    const servo::MoveFCRequest req = moveFCRequest(line, hole);
    const double t0 = hw_.clock->now_s();
    const servo::MoveFC fc(dbs_.robot);
    const servo::MoveFCSummary s = fc.run(req, streamer, *hw_.wrist_ft,
                                          [&] { return waitPeriod(agent, so.period_s, &cancel); });
    afterMotion(agent);
    CommandResult r;
    r.status = s.ok() ? tasks::CommandStatus::Succeeded : tasks::CommandStatus::Failed;
    r.message =
        detail::oneLine("MoveFC " + std::string(servo::toString(s.status)) + ": " + s.report());
    detail::addValue(r, "model_depth_mm", 1e3 * s.depth_m, 3);
    detail::addValue(r, "peak_force_N", s.peak_force_N, 3);
    r.values.emplace_back("searched", s.searched ? "true" : "false");
    addTimes(r, t0);
    if (!env_.config.out_dir.empty()) {
      std::vector<std::vector<double>> rows;
      for (const auto& h : s.history)
        rows.push_back({h.t_s, 1e3 * h.depth_m, h.axial_force_N, h.lateral_force_N});
      writeServoData(env_.config.out_dir + "/movefc.dat",
                     "t_s depth_mm axial_force_N lateral_force_N (MoveFC)", rows);
    }
    return r;
  }

  CommandResult gripper(const tasks::CommandLine& line) {
    const std::string action = line.word("action");
    if (const std::string why = cannotMove("Gripper"); !why.empty())
      return CommandResult::failure(why);
    if (!hw_.gripper) return CommandResult::failure("Gripper: " + hw_.name + " has no gripper");
    const auto cmd =
        action == "Close" ? models::GripperCommand::kClose : models::GripperCommand::kOpen;
    if (hw_.gripper->command(cmd) != models::DeviceStatus::kOk)
      return CommandResult::failure("Gripper " + action + ": " + hw_.gripper->lastError());
    CommandResult r =
        CommandResult::success(hw_.gripper->describe() + ": " + action + " acknowledged");
    r.values.emplace_back("action", action);
    return r;
  }

  tasks::CommandRegistry registry_;
  AgentDbs dbs_;
  models::HardwareSet& hw_;
  servo::ArmController ctl_;
  std::string tcp_, tip_;
  int period_count_ = 0;
};

}  // namespace

std::unique_ptr<HostedAgent> makeArmController(const AgentEnv& env) {
  return std::make_unique<ArmControllerAgent>(env);
}

}  // namespace linework::system
