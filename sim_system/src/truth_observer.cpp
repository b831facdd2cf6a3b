// The truth observer (truth_observer.hpp).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <sstream>

#include <linework/models/kinematics.hpp>
#include <linework/models/number_text.hpp>
#include <linework/sim/servo_features.hpp>
#include <linework/sim/world.hpp>
#include <linework/sim_system/truth_observer.hpp>

namespace linework::sim_system {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::string* valueOf(const tasks::CommandRecord& r, const std::string& key) {
  for (const auto& [k, v] : r.values)
    if (k == key) return &v;
  return nullptr;
}

double number(const tasks::CommandRecord& r, const std::string& key) {
  const std::string* v = valueOf(r, key);
  return v ? models::numberOrNaN(*v) : kNaN;
}

/// "x,y,z" -> a vector; NaN entries when absent or malformed.
Eigen::Vector3d vector3(const tasks::CommandRecord& r, const std::string& key) {
  Eigen::Vector3d out = Eigen::Vector3d::Constant(kNaN);
  const std::string* v = valueOf(r, key);
  if (!v) return out;
  std::istringstream in(*v);
  std::string part;
  for (int i = 0; i < 3 && std::getline(in, part, ','); ++i) {
    out[i] = models::numberOrNaN(part);
  }
  return out;
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void add(tasks::CommandRecord& r, const std::string& key, double value, int digits = 3) {
  r.values.emplace_back(key, models::fixedText(value, digits));
}

}  // namespace

TruthObserver::TruthObserver(const sim::World& world, const sim::SimStereoCameraSetup& setup,
                             const models::RobotModel& nominal_robot)
    : world_(world),
      setup_(setup),
      tcp_(nominal_robot.tool.tcp_frame),
      tip_(nominal_robot.tool.held_object ? nominal_robot.tool.held_object->tip_frame
                                          : nominal_robot.tool.tcp_frame),
      left_frame_(setup.left_frame) {
  // The tip is rigid on the TCP's link: the nominal T_tcp_tip is the same at every q.
  const models::Kinematics kin(nominal_robot);
  const Eigen::VectorXd q = kin.armPositions(nominal_robot.state);
  T_tcp_tip_ = kin.fk(q, tcp_).inverse() * kin.fk(q, tip_);
  sample();
}

void TruthObserver::sample() {
  TruthSample s;
  s.t_s = world_.time_s();
  s.T_world_tip = world_.trueWorldPose(tip_);
  s.T_world_tcp = world_.trueWorldPose(tcp_);
  s.T_world_left = world_.trueWorldPose(left_frame_) * setup_.T_frame_left_true;
  s.contact_force_N = world_.trueBoltContactWrench().force_N.norm();
  samples_.push_back(s);
}

const TruthSample& TruthObserver::at(double t_s) const {
  // Samples are in time order; the last one at or before t_s (the first when before all).
  const auto it = std::upper_bound(samples_.begin(), samples_.end(), t_s + 1e-9,
                                   [](double t, const TruthSample& s) { return t < s.t_s; });
  return it == samples_.begin() ? samples_.front() : *(it - 1);
}

void TruthObserver::score(const tasks::CommandTable& table, tasks::TaskReport& report) const {
  for (tasks::CommandRecord& r : report.records) {
    if (r.status != tasks::CommandStatus::Succeeded && r.status != tasks::CommandStatus::Failed)
      continue;
    if (r.index >= table.commands.size()) continue;
    const tasks::CommandLine& line = table.commands[r.index];
    if (r.command == "Find") scoreFind(line, r);
    // A motion that did not run (refused before it moved) has no times and no figures.
    const double t_end = number(r, "t_end_s");
    if (!std::isfinite(t_end)) continue;
    const TruthSample& end = at(t_end);
    if (r.command == "MoveP") scoreMoveP(line, end, r);
    if (r.command == "MoveVF") scoreMoveVF(line, end, r);
    if (r.command == "MoveFC") scoreMoveFC(line, end, r);
  }
}

void TruthObserver::scoreFind(const tasks::CommandLine& line, tasks::CommandRecord& r) const {
  const Eigen::Isometry3d T_world_hole = world_.trueWorldPose(line.word("target"));
  const Eigen::Vector3d centre = vector3(r, "centre_world_m");
  const Eigen::Vector3d axis = vector3(r, "axis_world");
  if (!centre.allFinite()) return;
  add(r, "error_mm", 1e3 * (centre - T_world_hole.translation()).norm());
  if (axis.allFinite())
    add(r, "true_axis_error_deg", angleBetween(axis, T_world_hole.linear().col(2)) / kDeg);
}

void TruthObserver::scoreMoveP(const tasks::CommandLine& line, const TruthSample& end,
                               tasks::CommandRecord& r) const {
  const std::string frame = line.word("frame");
  const Eigen::Isometry3d T_world_frame =
      frame == "world" ? Eigen::Isometry3d::Identity() : world_.trueWorldPose(frame);
  const Eigen::Isometry3d T_world_target = T_world_frame * line.pose("target");
  const Eigen::Isometry3d T_world_tip_goal = T_world_target * T_tcp_tip_;
  add(r, "true_tcp_error_mm",
      1e3 * (end.T_world_tcp.translation() - T_world_target.translation()).norm());
  add(r, "true_tip_error_mm",
      1e3 * (end.T_world_tip.translation() - T_world_tip_goal.translation()).norm());
  add(r, "true_tip_error_deg",
      angleBetween(end.T_world_tip.linear().col(2), T_world_tip_goal.linear().col(2)) / kDeg);
}

void TruthObserver::scoreMoveVF(const tasks::CommandLine& line, const TruthSample& end,
                                tasks::CommandRecord& r) const {
  const std::string hole = line.word("target");
  const Eigen::Isometry3d T_world_hole = world_.trueWorldPose(hole);
  const Eigen::Isometry3d T_hole_tip = T_world_hole.inverse() * end.T_world_tip;
  const Eigen::Vector3d p = T_hole_tip.translation();
  add(r, "true_axis_distance_mm", 1e3 * std::hypot(p.x(), p.y()));
  add(r, "true_axis_angle_deg",
      angleBetween(T_hole_tip.linear().col(2), Eigen::Vector3d::UnitZ()) / kDeg);
  add(r, "true_standoff_mm", -1e3 * p.z());
  // MoveVF's own prediction of that error: the normalised estimation error squared,
  // 2 degrees of freedom (expected value 2 when the prediction is right).
  const Eigen::Vector3d c = vector3(r, "predicted_axis_cov_mm2");
  if (c.allFinite()) {
    Eigen::Matrix2d cov;
    cov << c(0), c(1), c(1), c(2);
    const Eigen::Vector2d e_mm = 1e3 * p.head<2>();
    if (cov.determinant() > 0) add(r, "true_axis_nees", e_mm.dot(cov.ldlt().solve(e_mm)));
  }
  const double t_start = number(r, "t_start_s");
  add(r, "true_overshoot_pct",
      overshoot(T_world_hole, line.number("approach"), t_start, number(r, "t_end_s")));
  // MoveVF's input against a perfect Find at the start (file comment): the part of the
  // errors above that no servoing can remove.
  const Eigen::Vector3d input = vector3(r, "hole_input_left_m");
  const Eigen::Vector3d input_axis = vector3(r, "hole_input_axis_left");
  if (!std::isfinite(t_start) || !input.allFinite() || !input_axis.allFinite()) return;
  sim::HoleMeasurementOptions ideal;
  ideal.position_sigma_px = 0.0;
  ideal.rotation_sigma_rad = 0.0;
  const sim::HoleMeasurement m =
      sim::measureHoleForServo(setup_, hole, T_world_hole, at(t_start).T_world_left, ideal);
  if (!m.ok) return;
  const Eigen::Vector3d d = input - m.T_left_hole.translation();
  const Eigen::Vector3d los = m.T_left_hole.translation().normalized();
  add(r, "true_input_error_mm", 1e3 * d.norm());
  add(r, "true_input_depth_error_mm", 1e3 * d.dot(los));
  add(r, "true_input_axis_error_deg",
      angleBetween(input_axis, m.T_left_hole.linear().col(2)) / kDeg);
}

double TruthObserver::overshoot(const Eigen::Isometry3d& T_world_hole, double approach_m,
                                double t_start_s, double t_end_s) const {
  if (!std::isfinite(t_start_s) || !std::isfinite(t_end_s)) return kNaN;
  const Eigen::Vector3d goal = T_world_hole * Eigen::Vector3d(0, 0, -approach_m);
  const Eigen::Vector3d e0 = at(t_start_s).T_world_tip.translation() - goal;
  if (!(e0.squaredNorm() > 0)) return 0.0;
  double most_negative = 0.0;
  for (const TruthSample& s : samples_)
    if (s.t_s > t_start_s && s.t_s <= t_end_s + 1e-9)
      most_negative =
          std::min(most_negative, (s.T_world_tip.translation() - goal).dot(e0) / e0.squaredNorm());
  return -100.0 * most_negative;
}

void TruthObserver::scoreMoveFC(const tasks::CommandLine& line, const TruthSample& end,
                                tasks::CommandRecord& r) const {
  const Eigen::Isometry3d T_hole_tip =
      world_.trueWorldPose(line.word("target")).inverse() * end.T_world_tip;
  add(r, "true_depth_mm", 1e3 * T_hole_tip.translation().z());
  const double t_start = number(r, "t_start_s"), t_end = number(r, "t_end_s");
  double peak = 0.0;
  for (const TruthSample& s : samples_)
    if (s.t_s > t_start && s.t_s <= t_end + 1e-9) peak = std::max(peak, s.contact_force_N);
  add(r, "true_peak_contact_force_N", peak);
}

std::string truthCheck(const tasks::TaskReport& report) {
  if (report.status != tasks::TaskStatus::Succeeded) return "";
  for (const auto& c : report.records) {
    if (c.command != "MoveFC" || c.status != tasks::CommandStatus::Succeeded) continue;
    const double true_mm = number(c, "true_depth_mm");
    const double model_mm = number(c, "model_depth_mm");
    if (!std::isfinite(true_mm) || !std::isfinite(model_mm)) continue;
    if (true_mm < 0.5 * model_mm)
      return c.where.str() + ": MoveFC reported " + models::fixedText(model_mm, 2) +
             " mm in, but the bolt's tip is truly " + models::fixedText(true_mm, 2) +
             " mm past the true entry (less than half): not inserted";
  }
  return "";
}

}  // namespace linework::sim_system
