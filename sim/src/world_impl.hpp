// Private: what World holds. Shared by the physics (world.cpp), the devices and the
// renderer inside sim/src.
//
// The MJCF that build() generates (mjcf_builder.hpp) names bodies after the robot's links
// and the environment's objects, and sites after the robot's named and sensor frames and
// the environment's features; the maps below are filled from those names (generated
// helpers, whose names contain ':', such as the collision parts "CrossArm:part:3", are
// left out). Geom groups:
// 0 drawn (and colliding where the drawn shape is also the collision shape), 3 collision
// only (hole rings, the bolt's shank/chamfer/head; not drawn by MuJoCo's default
// options), 4 sites. After World::step and reset the kinematics (xpos, geom_xpos,
// site_xpos) are those of the present qpos.
#pragma once

#include <mujoco/mujoco.h>

#include <map>
#include <memory>
#include <string>

#include <linework/sim/world.hpp>

#include "sim_devices.hpp"

namespace linework::sim {

struct World::Impl {
  std::string mjcf;
  WorldOptions options;
  mjModel* model = nullptr;
  mjData* data = nullptr;
  // Name of each Linework frame -> how to find it in MuJoCo (filled by the builder).
  // A frame is a body or a site; for features and named frames a site is preferred.
  std::map<std::string, int> site_of_frame;  ///< frame name -> mjOBJ_SITE id
  std::map<std::string, int> body_of_frame;  ///< frame name -> mjOBJ_BODY id

  // Devices (always present; of 0 joints / without sensor when the MJCF has none).
  std::unique_ptr<detail::SimJointGroup> arm;
  std::unique_ptr<detail::SimJointGroup> platform;
  std::unique_ptr<detail::SimForceTorque> ft;
  int initial_key = -1;    ///< Keyframe "linework:initial", or -1 (reset to qpos0).
  int bolt_body = -1;      ///< The held bolt's body, or -1.
  int bolt_tip_site = -1;  ///< Its tip frame's site, or -1 (torques about the body origin).
  int warning_count = 0;   ///< MuJoCo's BADQACC + CONTACTFULL + CNSTRFULL warnings seen.

  ~Impl() {
    arm.reset();
    platform.reset();
    ft.reset();
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

}  // namespace linework::sim
