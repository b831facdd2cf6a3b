// The bundled default Robot DB (lw6_boom) and Environment DB (pole_crossarm), loaded
// once per test program. Tests and benchmarks run from the source tree.
#pragma once

#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>

namespace linework::testing {

inline const models::RobotModel& lw6() {
  static const models::RobotModel robot = models::loadRobot("models/robots/lw6_boom/robot.yaml");
  return robot;
}

inline const models::Environment& poleCrossarm() {
  static const models::Environment env =
      models::Environment::load("models/scenes/pole_crossarm/environment.yaml");
  return env;
}

}  // namespace linework::testing
