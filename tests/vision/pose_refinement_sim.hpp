// The pose-refinement scenario shared by tests/vision/pose_refinement_test.cpp and
// bench/vision_pose_refinement_bench.cpp: the main job's Find situation
// (find_sim.hpp's PerturbedFindSim: the lw6_boom robot at its present state, the default
// perturbation drawn with a seed, one rendered stereo pair), the crossarm assembly
// (crossarm + insulators, in the crossarm's frame, from the NOMINAL Environment DB) as the
// tracker model, and the prior T_left_crossarm that the controller believes (nominal
// kinematics and DB).
//
// Errors are in the left camera frame (what the tracker measures; the camera mount error
// of the perturbation does not enter there). The axis error is the angle between the hole
// axis (Hole_RoadSide_CrossArm's z) carried by the estimated and by the true crossarm
// pose, both with the DB's T_crossarm_hole: the error of the tracked crossarm as the hole
// axis sees it. The true hole also has its own drilling error relative to the crossarm
// (0.3 deg per axis in default.yaml), which no crossarm pose can see:
// hole_axis_error_deg includes it.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/pose_refinement.hpp>
#include <linework/vision/tracker_model.hpp>

#include "vision/find_sim.hpp"

namespace linework::testing {

struct PoseRefinementSim {
  static constexpr const char* kObject = "CrossArm";
  PerturbedFindSim sim;
  std::string model_file;

  PoseRefinementSim() {
    model_file = (std::filesystem::temp_directory_path() /
                  ("linework_pose_refinement_" + std::to_string(::getpid()) + ".cao"))
                     .string();
    models::writeCao(model_file, vision::assemblyTrackerModel(sim.nominal, kObject));
  }
  ~PoseRefinementSim() { std::filesystem::remove(model_file); }
  PoseRefinementSim(const PoseRefinementSim&) = delete;
  PoseRefinementSim& operator=(const PoseRefinementSim&) = delete;

  /// The controller's prior: nominal kinematics and Environment DB.
  Eigen::Isometry3d prior() const {
    return sim.believedWorldLeft().inverse() * sim.nominal.worldPose(kObject);
  }
  static Eigen::Isometry3d truth(const PerturbedFindSim::Draw& d) {
    return d.T_world_left_true.inverse() * d.truth.worldPose(kObject);
  }
  /// Hole axis in the crossarm frame per the DB.
  Eigen::Vector3d holeAxisInObject() const {
    return sim.nominal.relativePose(kObject, PerturbedFindSim::kFeature).linear().col(2);
  }

  struct Errors {
    double translation_mm = 0, rotation_deg = 0, axis_deg = 0, hole_axis_deg = 0;
  };
  Errors errors(const Eigen::Isometry3d& T_left_obj, const PerturbedFindSim::Draw& d) const {
    const Eigen::Isometry3d T = truth(d);
    const Eigen::Vector3d a = holeAxisInObject();
    const Eigen::Vector3d est = T_left_obj.linear() * a;
    const Eigen::Vector3d tru = T.linear() * a;
    const Eigen::Vector3d hole = (d.T_world_left_true.inverse() * d.trueHole()).linear().col(2);
    const auto angle = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
      return std::atan2(x.cross(y).norm(), x.dot(y)) * 180.0 / M_PI;
    };
    Errors e;
    e.translation_mm = (T_left_obj.translation() - T.translation()).norm() * 1e3;
    e.rotation_deg = models::rotationDistance(T_left_obj.linear(), T.linear()) * 180.0 / M_PI;
    e.axis_deg = angle(est, tru);
    e.hole_axis_deg = angle(est, hole);
    return e;
  }
};

}  // namespace linework::testing
