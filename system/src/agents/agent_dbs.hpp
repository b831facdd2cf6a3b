// An agent's own Robot and Environment DBs and the one path that changes them: every
// agent, the sender of an update included, applies UpdateRobotDB and UpdateEnvironmentDB
// through these functions, from the message as it travels (messages.hpp), so that all DBs
// hold the same numbers.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <linework/agents/agent.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>
#include <linework/tasks/registry.hpp>

#include "messages.hpp"

namespace linework::system {

struct AgentDbs {
  models::RobotModel robot;
  models::Environment env;
  tasks::SheetContext context;  ///< The two DBs as the command typing sees them.
  /// The covariance of each feature's last measured pose ([t (m); r (rad)]).
  std::map<std::string, Eigen::Matrix<double, 6, 6>> covariance;
  /// When the robot state was measured (the hardware's clock; -inf before any update).
  double robot_stamp_s = -std::numeric_limits<double>::infinity();

  AgentDbs(const models::RobotModel& robot, const models::Environment& env);
  /// After a change of robot or env: the context sees the new DBs.
  void refresh();
  Eigen::VectorXd platformPositions() const;
  Eigen::Isometry3d T_base_world() const;

  /// joint=value fields into the Robot DB's state, and stamp_s=T (when the joints were
  /// measured) into robot_stamp_s. Throws std::invalid_argument naming a field that is not
  /// joint=value or a joint the Robot DB does not have.
  int applyRobotUpdate(const std::vector<std::string>& fields);
  /// A feature's new world pose (the one path: vision::updateEnvironment's rule, which
  /// moves the owning object instead when a drilled hole would leave its face). Returns
  /// what was updated.
  std::string applyEnvironmentUpdate(const EnvironmentUpdate& update);

  /// Handlers of UpdateRobotDB, UpdateEnvironmentDB and QueryEnvironmentDB/<name> (the
  /// reply: name=N, T_world=<16 numbers, row major, m>, covariance=<36> when known).
  void serve(agents::Agent& agent);
};

/// The agents that hold DBs (every update goes to all of them but the sender).
const std::vector<std::string>& dbAgents();

/// stamp_s=T, then joint=value fields of the Robot DB's present state of `joints`
/// (UpdateRobotDB).
std::vector<std::string> robotStateFields(const models::RobotModel& robot,
                                          const std::vector<std::string>& joints, double stamp_s);

}  // namespace linework::system
