// An agent's DBs and their one update path (agent_dbs.hpp).
#include "agent_dbs.hpp"

#include <linework/models/kinematics.hpp>
#include <linework/vision/find.hpp>

#include "../util.hpp"

namespace linework::system {

using agents::Envelope;
using agents::Message;

AgentDbs::AgentDbs(const models::RobotModel& r, const models::Environment& e) : robot(r), env(e) {
  refresh();
}

void AgentDbs::refresh() {
  context.robot = std::make_shared<const models::RobotModel>(robot);
  context.environment = std::make_shared<const models::Environment>(env);
}

Eigen::VectorXd AgentDbs::platformPositions() const {
  return models::Kinematics(robot).platformPositions(robot.state);
}

Eigen::Isometry3d AgentDbs::T_base_world() const {
  return models::Kinematics(robot).worldBase(platformPositions()).inverse();
}

int AgentDbs::applyRobotUpdate(const std::vector<std::string>& fields) {
  int n = 0;
  for (const auto& kv : fields) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("expected joint=value, got '" + kv + "'");
    const std::string joint = kv.substr(0, eq);
    if (joint == "stamp_s") {
      robot_stamp_s = detail::toNumber(kv.substr(eq + 1), "stamp_s");
      continue;
    }
    if (!robot.findJoint(joint))
      throw std::invalid_argument("no joint '" + joint + "' in the Robot DB");
    robot.state.positions[joint] = detail::toNumber(kv.substr(eq + 1), joint);
    ++n;
  }
  refresh();
  return n;
}

std::string AgentDbs::applyEnvironmentUpdate(const EnvironmentUpdate& u) {
  const std::string what = vision::updateEnvironment(env, u.feature, u.T_world_feature);
  if (u.covariance)
    covariance[u.feature] = *u.covariance;
  else
    covariance.erase(u.feature);
  refresh();
  return what;
}

void AgentDbs::serve(agents::Agent& agent) {
  agent.on("UpdateRobotDB", [this, &agent](const Envelope& e) {
    const int n = applyRobotUpdate(e.message.fields);
    return Message{agent.name(), "UpdateRobotDB", {"updated", std::to_string(n)}};
  });
  agent.on("UpdateEnvironmentDB", [this, &agent](const Envelope& e) {
    const EnvironmentUpdate u = decodeEnvironmentUpdate(e.message.fields, context, e.peer);
    const std::string what = applyEnvironmentUpdate(u);
    return Message{agent.name(), "UpdateEnvironmentDB", {"updated", detail::oneLine(what)}};
  });
  agent.on("QueryEnvironmentDB", [this, &agent](const Envelope& e) {
    if (e.message.fields.size() != 1 || !env.hasFrame(e.message.fields[0]))
      throw std::invalid_argument(
          "QueryEnvironmentDB needs one object or feature of the Environment DB");
    const std::string& name = e.message.fields[0];
    const Eigen::Matrix4d M = env.worldPose(name).matrix();
    std::string pose;
    for (int i = 0; i < 16; ++i) pose += (i ? "," : "") + detail::exact(M(i / 4, i % 4));
    std::vector<std::string> f = {"name=" + name, "T_world=" + pose};
    if (const auto it = covariance.find(name); it != covariance.end()) {
      std::string c;
      for (int i = 0; i < 36; ++i) c += (i ? "," : "") + detail::exact(it->second(i / 6, i % 6));
      f.push_back("covariance=" + c);
    }
    return Message{agent.name(), "QueryEnvironmentDB", f};
  });
}

const std::vector<std::string>& dbAgents() {
  static const std::vector<std::string> names = {"MotionPlanner", "ArmController",
                                                 "VehicleController", "VisionSystem", "CGDisplay"};
  return names;
}

std::vector<std::string> robotStateFields(const models::RobotModel& robot,
                                          const std::vector<std::string>& joints, double stamp_s) {
  std::vector<std::string> f = {"stamp_s=" + detail::exact(stamp_s)};
  for (const auto& j : joints) {
    const auto it = robot.state.positions.find(j);
    f.push_back(j + "=" + detail::exact(it == robot.state.positions.end() ? 0.0 : it->second));
  }
  return f;
}

}  // namespace linework::system
