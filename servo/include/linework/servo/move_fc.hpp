// MoveFC: insert the held bolt under admittance control on the wrist F/T sensor (issue 7).
// CONTRACT HEADER: the declarations below are used by the task system (system/); the
// implementation may add to them but must keep these signatures.
//
// ## Frames
//
// H is the hole frame as the controller believes it (request.T_base_hole): origin at the
// entry centre, z along the axis into the material. The streamer's frame is the bolt tip
// (z out of the tip). The F/T frame S is rigid to the tip: T_tip_S from the model.
//
// ## Sensing, once per control period dt (= the streamer's period_s)
//
//   bias   b  = mean of the raw wrench over bias_time_s at rest before moving (it holds
//               the sensor offset and the tool's weight in S: hardware.hpp)
//   filter w_k = w_k-1 + a (raw_k - b - w_k-1),  a = 1 - exp(-2 pi force_filter_hz dt)
//   f_H    = R_BH^T R_BS f_S                  contact force on the bolt, hole axes, N
//   tau_H  = R_BH^T (R_BS tau_S - (p_tip - p_S) x R_BS f_S)   torque about the tip, N m
//   depth  = z of the tip in H, from the model FK of the measured joints (m)
//
// The weight is removed as it was at rest: tilting the tool by a angle a afterwards leaves
// m g sin(a) in f (0.46 N for the lw6 tool, 1.33 kg, at 2 deg).
//
// ## Control law (admittance, per axis in H, implicit Euler so it is stable for any dt)
//
//   axial    M z'' + Da z'                      = F_push + f_H.z   (F_push = force_N;
//                                                 search_force_N while searching)
//   lateral  M e'' + Dl e' + Kl e               = f_H.xy           (e about the spiral point)
//   tilt     J t'' + Dt t' + Kt t               = tau_H.xy         (t: rotation vector about
//                                                 the tip, reference = bolt on the H axis)
//   Da = 2 zeta sqrt(M Kc), Dl = 2 zeta sqrt(M (Kl + Kc)), Dt = 2 zeta sqrt(J (Kt + Kc L^2))
//
// with zeta = damping_ratio, M = mass_kg, J = tilt_inertia_kgm2, Kc = contact_stiffness_Npm
// (the arm's position-servo stiffness at the tip against rigid contact, which is in series
// with the virtual spring once the bolt touches: the damping ratio is that of the coupled
// system, so contact does not ring) and L = depth_m (the longest lever of a wall contact).
// For the lw6 arm in the default world Kc is 4.4e4 N/m along the hole axis (measured: the
// tip commanded 0.1 .. 0.4 mm into the crossarm face presses 4.5 .. 17.9 N); the default
// 1e5 N/m over-estimates it, which damps the coupled axial loop at zeta = 1.5 and leaves
// margin for the lag of one 4 ms period and the 50 Hz filter.
// In free space the bolt advances at F_push / Da, clamped to max_axial_speed_mps (and to
// entry_speed_mps from 2 mm before the entry plane to chamfer + 1 mm past it). Commanded
// tip: p = T_BH (s + e, z), R = exp(R_BH t) R_ref (tilt about the tip), sent with
// PoseStreamer::commandPose every period. At rest against a face the axial force settles at
// F_push: the law regulates the force, the force limit guards impacts.
//
// ## Phases
//
//   insert  push; done when depth >= depth_m (hold there).
//   stall   no depth gain of progress_m for stall_time_s while the axial force is at least
//           half of F_push: the tip rests on something. Beside the hole (depth below
//           entry_depth_m = chamfer + 1 mm + entry_uncertainty_m) it starts the spiral
//           search; deeper (the bore is blocked) it aborts with kTimeout "stalled ...".
//           The first landing also fixes the entry plane: the tip rests on the face, so
//           from then on depth is measured from where it landed (the believed entry along
//           the axis can be off by Find's depth error; MoveFCSummary::entry_correction_m).
//   search  Archimedean spiral about the landing point: r = pitch phi / 2 pi, advanced at the
//           tangential speed v: dphi/dt = v / sqrt(r^2 + (pitch / 2 pi)^2); the lateral spring
//           is search_lateral_stiffness_Npm so friction does not stall the spiral. The hole
//           is found when the depth grows by chamfer / 2 past the landing depth: the spiral
//           point is frozen there and insert resumes. r > spiral_radius_m: kSearchFailed.
//   abort   |f| > force_limit_N (filtered): hold, back off backoff_m along -z of H at
//           max_axial_speed_mps, hold (kForceLimit). Timeout, search failure and stall also
//           back off; a refused streamer step, a device fault or wait_next_period false hold.
//
// The defaults are validated on the lw6 arm in the default simulated world at a 4 ms
// period (bench/servo_move_fc_bench.cpp, tests/servo/move_fc_test.cpp): from believed-hole
// errors up to 2 mm and 2 deg the chamfer centres the bolt under the lateral and tilt
// compliance (no search), the true contact force stays below 30 N; the search takes over
// between the chamfer's 2.5 mm catch and spiral_radius_m + 2.5 mm.
//
// ## Degenerate cases
//
// kInvalidRequest (nothing moved) for non-finite or out-of-range fields (the message names
// the field and the value), a non-rigid T_base_hole, or a streamer whose frame is not the
// bolt tip. run() never throws: anything thrown inside holds the arm and reports
// kDeviceFault with the exception text.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/hardware.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/pose_streamer.hpp>

namespace linework::servo {

struct MoveFCRequest {
  /// The hole frame in the arm base as the controller believes it (Environment DB after
  /// Find): origin at the entry centre, z along the axis into the material.
  Eigen::Isometry3d T_base_hole = Eigen::Isometry3d::Identity();
  double force_N = 10.0;            ///< Push along the hole axis.
  double depth_m = 0.020;           ///< Stop when the tip is this far past the entry.
  double force_limit_N = 30.0;      ///< Abort above this force magnitude.
  double spiral_pitch_m = 0.001;    ///< Radial growth per turn.
  double spiral_radius_m = 0.003;   ///< Largest radius; 0: no search.
  double spiral_speed_mps = 0.005;  ///< Tangential speed.
  double timeout_s = 15.0;
  double mass_kg = 2.0;  ///< Admittance virtual mass per translational axis.
  double damping_ratio = 1.0;
  double lateral_stiffness_Npm = 500.0;  ///< Across the hole axis; 0: free.
  double tilt_stiffness_Nmprad = 11.46;  ///< Tilt about the tip; 0: free.
  double force_filter_hz = 50.0;         ///< F/T low-pass cut-off.
  // --- added by the implementation (defaults fit the lw6 arm in the default world) -----
  double tilt_inertia_kgm2 = 0.01;       ///< Admittance virtual inertia of the tilt, > 0.
  double contact_stiffness_Npm = 1.0e5;  ///< Kc: arm stiffness at the tip on contact, > 0.
  double max_axial_speed_mps = 0.005;    ///< Axial speed limit (also of the back-off), > 0.
  /// Axial speed limit near the entry (believed depth in [-2 mm - u, chamfer + 1 mm + u],
  /// u = entry_uncertainty_m until the tip has landed, then 0), where the bolt meets the
  /// rim or the face: the impact force grows with the speed. (0, max_axial_speed].
  double entry_speed_mps = 0.002;
  double search_force_N = 5.0;                   ///< Push while searching, (0, force_N].
  double search_lateral_stiffness_Npm = 5000.0;  ///< Lateral spring while searching, >= 0.
  double bias_time_s = 0.1;                      ///< Bias averaging at rest, >= 0 (>= 1 period).
  double stall_time_s = 0.5;                     ///< No progress for this long: stalled, > 0.
  double progress_m = 0.0001;                    ///< Depth gain that counts as progress, > 0.
  double backoff_m = 0.002;                      ///< Retreat after an abort, >= 0.
  /// How far the true entry may lie beyond the believed one along the axis (Find's depth
  /// error), >= 0: a stall less than entry_depth + this deep is a landing on the face
  /// beside the hole, not a blocked bore (see "Phases").
  double entry_uncertainty_m = 0.005;
};

enum class MoveFCStatus {
  kInserted,        ///< Reached depth_m; arm holding there.
  kForceLimit,      ///< Force above force_limit_N; arm stopped (backed off).
  kTimeout,         ///< Not inserted within timeout_s (or stalled in the bore); arm stopped.
  kSearchFailed,    ///< Spiral searched out to its radius without finding the hole.
  kArmRefused,      ///< The streamer refused a step; arm stopped.
  kDeviceFault,     ///< Arm or F/T sensor fault; arm stopped.
  kInvalidRequest,  ///< Checked before moving; nothing moved.
  kStopped,         ///< wait_next_period returned false; arm stopped.
};
std::string_view toString(MoveFCStatus status);

struct MoveFCSample {
  double t_s = 0.0;
  double depth_m = 0.0;          ///< Tip past the entry along the hole axis (model FK).
  double axial_force_N = 0.0;    ///< Filtered, bias removed, along the hole axis.
  double lateral_force_N = 0.0;  ///< Filtered, across the axis.
};

struct MoveFCSummary {
  MoveFCStatus status = MoveFCStatus::kInvalidRequest;
  std::string message;
  double depth_m = 0.0;
  double peak_force_N = 0.0;  ///< Largest filtered force magnitude.
  double duration_s = 0.0;    ///< periods * period_s (bias and back-off included).
  bool searched = false;      ///< The spiral search ran.
  /// Where the face was found along the believed axis, relative to the believed entry
  /// (the first landing; 0 when the bolt went straight in), m.
  double entry_correction_m = 0.0;
  std::vector<MoveFCSample> history;
  int periods = 0;  ///< Control periods run (bias included).
  bool ok() const { return status == MoveFCStatus::kInserted; }
  std::string report() const;  ///< One line.
};

/// Empty when the request is usable, else the first problem ("force_limit_N (10) must be
/// greater than force_N (10)").
std::string validate(const MoveFCRequest& request);

class MoveFC {
 public:
  /// Throws std::invalid_argument when the robot has no F/T sensor or held bolt.
  explicit MoveFC(const models::RobotModel& robot);
  /// One F/T read + one streamer command per call of wait_next_period (one control
  /// period of the streamer). The streamer's frame must be the bolt tip, already started.
  /// Never throws.
  MoveFCSummary run(const MoveFCRequest& request, PoseStreamer& streamer,
                    models::ForceTorqueSensor& ft,
                    const std::function<bool()>& wait_next_period) const;

 private:
  models::RobotModel robot_;
  Eigen::Isometry3d T_tip_sensor_ = Eigen::Isometry3d::Identity();
  std::string tip_frame_;
  double chamfer_m_ = 0.0;
};

}  // namespace linework::servo
