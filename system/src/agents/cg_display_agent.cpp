// The CGDisplay (system.hpp): draws what the controller believes, as the paper's CG
// display does: the robot from its Robot DB at the state the controllers report
// (UpdateRobotDB, the "robot_state" stream) and the work objects from its Environment DB
// (UpdateEnvironmentDB); the "tracked_pose" stream is kept as the last measurement of each
// object, with its covariance (what the vision system saw, beside what the DB holds).
// Snapshot/<name> writes a picture of that scene, from a viewpoint near the bolt and the
// hole, through the hardware seam's SceneRenderer.
#include <cstdlib>
#include <map>

#include <linework/models/kinematics.hpp>
#include <linework/models/log.hpp>
#include <linework/vision/overlay.hpp>

#include "../util.hpp"
#include "agent_dbs.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Envelope;
using agents::Message;

class CGDisplayAgent final : public HostedAgent {
 public:
  explicit CGDisplayAgent(const AgentEnv& env)
      : HostedAgent(env), dbs_(env.robot, env.environment), hw_(*env.hardware) {}

  void serve(agents::Agent& agent) override {
    dbs_.serve(agent);
    agent.link().subscribe("robot_state");
    agent.link().subscribe("tracked_pose");
    agent.on("Snapshot", [this](const Envelope& e) { return snapshot(e); });
    agent.unsolicited = [](const Envelope&) {};
  }

  void loop(agents::Agent& agent) override {
    while (!env_.stop.load()) {
      agent.runOnce(std::chrono::milliseconds(20));
      while (auto s = agent.link().receiveState(std::chrono::seconds(0)))
        onState(s->first, s->second);
      env_.count(agent);
    }
  }

 private:
  static constexpr const char* kName = "CGDisplay";

  /// A streamed state: the arm's joints (robot_state: time, then the arm's joints in the
  /// Robot DB's order) or a tracked pose; a malformed one is logged and dropped. The stream
  /// and the UpdateRobotDB commands come by different sockets: a stream message measured
  /// before the state the DB holds (robot_stamp_s) is old and dropped.
  void onState(const std::string& topic, const Message& m) {
    try {
      if (topic == "robot_state") {
        const auto names = dbs_.robot.armJointNames();
        if (m.fields.size() != names.size() + 1)
          throw std::invalid_argument("robot_state needs the time and " +
                                      std::to_string(names.size()) + " joints");
        const double stamp_s = detail::toNumber(m.fields[0], "robot_state time");
        if (stamp_s <= dbs_.robot_stamp_s) return;
        dbs_.robot_stamp_s = stamp_s;
        for (std::size_t i = 0; i < names.size(); ++i)
          dbs_.robot.state.positions[names[i]] =
              detail::toNumber(m.fields[i + 1], "robot_state " + names[i]);
        dbs_.refresh();
      } else if (topic == "tracked_pose") {
        TrackedPoseMessage t = decodeTrackedPose(m.fields, dbs_.context, m.sender);
        tracked_[t.object] = std::move(t);
      }
    } catch (const std::exception& e) {
      log::warn("system", std::string(kName) + ": dropped a " + topic + " message: " + e.what());
    }
  }

  /// The first hole feature of the Environment DB; "" when it has none.
  std::string firstHole() const {
    for (const auto& o : dbs_.env.objects())
      for (const auto& f : o.features)
        if (f.type == models::FeatureType::Hole) return f.name;
    return "";
  }

  /// Looks at the middle of the believed bolt tip and the first hole of the scene.
  models::SceneView view() const {
    const models::Kinematics kin(dbs_.robot);
    const std::string tip = dbs_.robot.tool.held_object ? dbs_.robot.tool.held_object->tip_frame
                                                        : dbs_.robot.tool.tcp_frame;
    const Eigen::Vector3d p_tip = kin.fkWorld(dbs_.robot.state, tip).translation();
    Eigen::Vector3d p_hole = p_tip;
    if (const std::string hole = firstHole(); !hole.empty())
      p_hole = dbs_.env.worldPose(hole).translation();
    models::SceneView v;
    v.look_at_world_m = 0.5 * (p_tip + p_hole);
    v.eye_world_m = v.look_at_world_m + Eigen::Vector3d(-0.16, -0.30, 0.12);
    v.width_px = 800;
    v.height_px = 600;
    v.fovy_deg = 35.0;
    return v;
  }

  Message snapshot(const Envelope& e) {
    if (e.message.fields.empty() || !agents::isValidName(e.message.fields[0]))
      throw std::invalid_argument("Snapshot needs a picture name (letters, digits, - _ .)");
    if (env_.config.out_dir.empty())
      return Message{kName, "Snapshot", {"skipped", "no output folder"}};
    if (!hw_.renderer)
      return Message{kName, "Snapshot", {"skipped", hw_.name + " has no renderer"}};
    models::Image rgb;
    if (hw_.renderer->render(dbs_.robot, dbs_.env, view(), rgb) != models::DeviceStatus::kOk)
      throw std::runtime_error(hw_.renderer->lastError());
    const std::string path = env_.config.out_dir + "/" + e.message.fields[0] + ".png";
    vision::writePng(path, rgb);
    return Message{kName, "Snapshot", {"written", path}};
  }

  AgentDbs dbs_;
  models::HardwareSet& hw_;
  std::map<std::string, TrackedPoseMessage> tracked_;  ///< The last tracked pose per object.
};

}  // namespace

std::unique_ptr<HostedAgent> makeCGDisplay(const AgentEnv& env) {
  return std::make_unique<CGDisplayAgent>(env);
}

}  // namespace linework::system
