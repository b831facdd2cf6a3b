// A rig for insertion physics tests and benchmarks (tests/sim/world_test.cpp,
// bench/sim_physics_bench.cpp): a 3-axis Cartesian gantry (prismatic x, y, z at the
// world origin) carrying a donor robot's tool chain (F/T sensor, gripper, M16 bolt),
// mounted so that the bolt points along world +x like the default robot's, in the
// default scene. The world is built by World::build from these models, so the
// crossarm's hole rings and the bolt's collision shapes are the default world's. The
// gantry makes the lateral compliance a parameter (the y axis' effort limit).
#pragma once

#include <string>

#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>

namespace linework::testing {

struct RigOptions {
  Eigen::Vector3d tip_start_world;  ///< Where the bolt tip starts.
  double y_effort_N = 0.0;          ///< 0: the default (stiff) servo limit.
};

inline models::RobotModel gantryRig(const models::RobotModel& donor, const RigOptions& o) {
  models::RobotModel r;
  r.name = "insertion_rig";
  r.arm.base_link = "gantry_base";
  r.links.push_back({"gantry_base", {}, Eigen::Vector4d(0.5, 0.5, 0.5, 1), std::nullopt});
  const char* axes[3] = {"x", "y", "z"};
  std::string parent = "gantry_base";
  for (int k = 0; k < 3; ++k) {
    const std::string child = std::string("carriage_") + axes[k];
    r.links.push_back({child, {}, Eigen::Vector4d(0.5, 0.5, 0.5, 1), 5.0});
    models::JointSpec j;
    j.name = std::string("slide_") + axes[k];
    j.type = models::JointType::prismatic;
    j.parent_link = parent;
    j.child_link = child;
    j.axis = Eigen::Vector3d::Unit(k);
    j.position_lower = -2.0;
    j.position_upper = 2.0;
    j.velocity_limit = 0.1;
    j.effort_limit = k == 1 ? o.y_effort_N : 0.0;
    r.arm.joints.push_back(j);
    parent = child;
  }
  r.tool = donor.tool;
  r.tool.joints.front().parent_link = parent;  // ft_mount: z out of the flange = world +x
  for (const auto& name : {"ft_sensor", "gripper", "bolt"})
    r.links.push_back(*donor.findLink(name));
  for (const auto& f : donor.frames) {
    if (f.link == "gripper" || f.link == "bolt") r.frames.push_back(f);
  }
  r.ft = donor.ft;
  // Place the carriages so that the tip starts at tip_start_world.
  const Eigen::Vector3d tip0 =
      models::Kinematics(r).fk(Eigen::VectorXd::Zero(3), "bolt_tip").translation();
  for (int k = 0; k < 3; ++k) {
    r.state.positions[std::string("slide_") + axes[k]] = o.tip_start_world[k] - tip0[k];
  }
  models::validate(r);
  return r;
}

}  // namespace linework::testing
