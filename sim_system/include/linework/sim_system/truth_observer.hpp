// The simulation's truth observer: what a run truly did, beyond what the controller
// believes. It samples the World after every step of the simulated clock (the true bolt
// tip, TCP and left camera, the contact force on the bolt) and, after the task, adds the
// true_* figures to the report's records. Only the simulation's side calls it.
//
// Figures, per command of the table (by the record's index; a command that did not
// succeed or fail gets none, nor a motion without times: refused before it moved). Times are the
// results' t_start_s and t_end_s (robot time on the simulated clock); the sample at a time is the
// last one taken at or before it.
//   Find    error_mm               |found centre - true hole centre| (centre_world_m)
//           true_axis_error_deg    angle of the found axis (axis_world) to the true axis
//   MoveP   true_tcp_error_mm      true TCP against the commanded pose on the TRUE
//                                  instruction frame (the sheet's frame and target)
//           true_tip_error_mm, true_tip_error_deg   the same for the bolt tip (the target
//                                  moved by the nominal T_tcp_tip), position and z axis
//   MoveVF  true_axis_distance_mm, true_axis_angle_deg, true_standoff_mm   the true tip
//                                  against the true hole axis at the end
//           true_overshoot_pct     how far the true tip went past its goal (the true hole
//                                  frame's (0, 0, -approach)) along the start's error e0:
//                                  100 max(0, -min_k (e_k . e0) / |e0|^2)
//           true_input_error_mm, true_input_depth_error_mm (+: farther along the line of
//           sight), true_input_axis_error_deg   MoveVF's hole input (hole_input_left_m,
//                                  hole_input_axis_left) against a perfect Find at the
//                                  start (sim::measureHoleForServo without noise)
//           true_axis_nees         e^T S^-1 e, e the true tip's x, y in the true hole frame
//                                  (mm) and S MoveVF's predicted_axis_cov_mm2 (2 degrees
//                                  of freedom: mean 2 over trials when S is right)
//   MoveFC  true_depth_mm          true tip past the true entry at the end
//           true_peak_contact_force_N   largest contact force on the bolt in the command
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/robot.hpp>
#include <linework/tasks/planner.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::sim {
class World;
struct SimStereoCameraSetup;
}  // namespace linework::sim

namespace linework::sim_system {

struct TruthSample {
  double t_s = 0.0;
  Eigen::Isometry3d T_world_tip = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_tcp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_left = Eigen::Isometry3d::Identity();  ///< True left camera.
  double contact_force_N = 0.0;
};

class TruthObserver {
 public:
  /// `world` and `setup` must outlive the observer. Takes the first sample.
  TruthObserver(const sim::World& world, const sim::SimStereoCameraSetup& setup,
                const models::RobotModel& nominal_robot);
  /// After a step, with the World's lock held.
  void sample();
  /// Adds the figures of the file comment to `report` (the World's lock held).
  void score(const tasks::CommandTable& table, tasks::TaskReport& report) const;
  const std::vector<TruthSample>& samples() const { return samples_; }

 private:
  const TruthSample& at(double t_s) const;
  void scoreFind(const tasks::CommandLine& line, tasks::CommandRecord& r) const;
  void scoreMoveP(const tasks::CommandLine& line, const TruthSample& end,
                  tasks::CommandRecord& r) const;
  void scoreMoveVF(const tasks::CommandLine& line, const TruthSample& end,
                   tasks::CommandRecord& r) const;
  double overshoot(const Eigen::Isometry3d& T_world_hole, double approach_m, double t_start_s,
                   double t_end_s) const;
  void scoreMoveFC(const tasks::CommandLine& line, const TruthSample& end,
                   tasks::CommandRecord& r) const;
  const sim::World& world_;
  const sim::SimStereoCameraSetup& setup_;
  std::string tcp_, tip_, left_frame_;
  Eigen::Isometry3d T_tcp_tip_ = Eigen::Isometry3d::Identity();  ///< Nominal.
  std::vector<TruthSample> samples_;
};

/// The simulation's check of a succeeded task, beyond what the controller believes: every
/// MoveFC that reported success must have the bolt's tip truly inside the bore by at least
/// half the depth it reached by the model (true_depth_mm >= model_depth_mm / 2; the true
/// depth differs from the model's by the entry-plane error, a few mm, when it is in).
/// A MoveFC pushed into the air beside a wrongly found hole feels no force either, and
/// only the truth tells it from a clean insertion. Returns "" or the reason.
std::string truthCheck(const tasks::TaskReport& report);

}  // namespace linework::sim_system
