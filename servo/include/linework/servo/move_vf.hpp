// MoveVF: align the held bolt with the hole under stereo visual feedback (issue 7).
// CONTRACT HEADER: the declarations below are used by the task system (system/); the
// implementation may add to them but must keep these signatures.
//
// ## What is servoed (eye-to-hand, endpoint closed-loop)
//
// The stereo pair on the platform sees the bolt in the gripper and the hole. Two points of
// the bolt's axis are servoed in BOTH images at once: the tip T and the tail point B, a
// distance b = features.tailOffset_m() behind the tip. Their goals are on the hole axis,
// from the hole frame H measured by Find (request.T_left_hole, believed left camera):
//
//   T* = T_left_hole (0, 0, -approach_m),   B* = T_left_hole (0, 0, -approach_m - b)
//
// Features: s = [x, y] of T and B in the left and the right camera (8 numbers), normalised
// coordinates. Each measured pixel pair is triangulated with the BELIEVED rig
// (vision/triangulation.hpp, maximum likelihood) and reprojected into both believed
// cameras: the measurements moved onto the believed rig's epipolar geometry, as the goals
// are (raw undistorted points keep an epipolar residual, ~0.4 px with calibration error,
// that no motion removes and that leaks into the disparity, where 1 px is 15 mm of depth
// at 1.56 m with the 0.3 m baseline). s* the same of T*, B* (the right camera through the
// believed T_right_left). The tail goal uses the bolt's length as the believed rig sees it,
// L_b = running mean over the frames of |B - T| (triangulated), instead of b: the believed
// stereo space is the true one slightly distorted (a 1.5 px principal-point error scales
// depths by ~1.4 %), so goals b apart are not reachable by the rigid bolt and the image
// least-squares fit resolves the mismatch by tilting the bolt in depth, where pixels are
// cheap (1 deg measured before this was done). Both goals stay on the measured axis line.
// The image error e = s_f - s*, s_f the low-pass filtered features (first order,
// s_f += a (s - s_f), a = 1 - exp(-dt / tau), tau = filter_time_constant_s, dt the
// streamer's period; tau = 0: no filter). error_px = RMS over the 8 coordinates of e
// scaled to pixels (x fx, y fy).
//
// ## Control law
//
// The velocity computed is the twist u = [v_T; w] of the tip frame (origin velocity and
// angular velocity) in the left camera frame. A point P of the bolt moves with
// P' = v_T + w x (P - T). ViSP's point interaction matrix L(x, y, Z) (vpFeaturePoint) is
// for a moving camera and a still point, s' = L [v_c; w_c]; a still camera seeing a moving
// body is the opposite relative motion, and the body's velocity at the camera origin is
// v_T + [T]x w, so per point and camera c
//
//   s'_P,c = -L(x, y, Z) [I [T_c]x; 0 I] Ad_c u,   Ad_left = I, Ad_right = diag(R_rl, R_rl)
//
// (T_c, Z: the tip and the point in camera c, from the filtered triangulated points; x, y
// of L also from them, so that J is the exact Jacobian of a rigid two-point body seen by the
// believed rig). The four 2x6 blocks are stacked into J (8x6) and
//
//   u = -lambda(e) J+ e,   lambda = vpAdaptiveGain(lambda_0, lambda_inf, lambda_slope_0)
//                          of |e|_inf (normalised units), or lambda_0 (kConstant)
//
// then scaled as a whole (direction kept) to max_velocity_mps and
// max_angular_velocity_radps, turned into the base frame with the rotation of
// request.T_base_left and sent with PoseStreamer::commandTwist (the streamer's frame is
// the bolt tip; its own speed limits apply on top).
//
// Rank: two points fix 5 of the 6 degrees of freedom; a rotation about the line T-B
// moves neither. J has rank 5 and J+ (vpMatrix::pseudoInverse, singular values below 1e-6
// of the largest dropped) gives the minimum-norm twist: no roll is ever commanded, and the
// roll stays what MoveP left. The 3 remaining image dimensions are the measurements'
// disagreement with any rigid placement of the two points (noise, calibration error): that
// part of e cannot be servoed away, so the stop test uses the controllable error
// J J+ e (controllable_error_px, RMS over the 8 coordinates in pixels): aligned when it
// stays under tolerance_px for hold_frames consecutive frames.
//
// Accuracy and noise (tests/servo/move_vf_test.cpp, bench/servo_move_vf_bench.cpp): with
// noise-free features and a 0.001 px tolerance the tip ends within 0.005 mm and 0.01 deg of
// the true axis (3 seeds) despite the kinematic, mount and calibration errors of
// sim/perturbations/movevf.yaml. With noise the end point is limited by the stereo depth
// resolution: Z^2 / (f b) = 1.56^2 / (554 * 0.3) = 15 mm per pixel of disparity, and the
// hole axis is 40 deg off the line of sight, so a disparity error of 0.02 px moves the tip
// 0.2 mm off the axis. At 0.1 px of bolt noise (0.01 px on the hole) 83 of 100 trials end
// within 0.3 mm and 0.5 deg (issue 7 asks 99). ViSP's adaptive gain raises the gain at
// small errors, which passes more noise at the end; a constant gain of ~1/s did best in
// `linework tune-vf` (docs/images/tune_vf_summary.png).
//
// Why this beats the arm's model and the mount calibration: the end point is where the
// TRUE cameras see the bolt points on the pixels of the hole axis; the kinematics and
// T_base_left only set the direction of the commanded twist (their error slows the
// convergence: a rotation error theta of T_base_left multiplies the closed-loop rate by
// about cos(theta)). What remains is the image noise of the hole (measured once) and of the
// bolt (averaged by the loop), and the believed rig's error on the 2 cm approach offset.
//
// Loop (one iteration per call of wait_next_period = one camera frame = the streamer's
// period): measure; a frame without features commands a zero twist and counts as lost
// (max_lost_frames in a row: hold, kFeaturesLost); compute e, stop test, u; command; wait.
// Every stop (aligned, timeout, lost, refused, stopped) calls streamer.hold().
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/vision/servo_features.hpp>

namespace linework::servo {

enum class GainLaw { kConstant, kAdaptive };

/// lambda(x) = (lambda_0 - lambda_inf) exp(-lambda_slope_0 x / (lambda_0 - lambda_inf)) +
/// lambda_inf (ViSP's vpAdaptiveGain); kConstant uses lambda_0.
struct VfGain {
  GainLaw law = GainLaw::kAdaptive;
  double lambda_0 = 1.0;         ///< 1/s
  double lambda_inf = 0.3;       ///< 1/s
  double lambda_slope_0 = 30.0;  ///< 1/s per unit of normalised image error
};

struct MoveVFRequest {
  /// The hole frame (origin at the entry centre, z into the material) in the believed
  /// left camera frame, as Find measured it.
  Eigen::Isometry3d T_left_hole = Eigen::Isometry3d::Identity();
  /// The believed left camera in the arm base (Robot DB kinematics and mount). Only the
  /// direction of the commanded twist depends on it: its error slows the convergence,
  /// it does not move the end point.
  Eigen::Isometry3d T_base_left = Eigen::Isometry3d::Identity();
  VfGain gain;
  double filter_time_constant_s = 0.0;  ///< Feature low-pass; 0: none.
  double tolerance_px = 0.5;  ///< Aligned when the controllable image error is under this...
  int hold_frames = 5;        ///< ...for this many consecutive frames.
  double approach_m = 0.02;   ///< The tip ends this far before the entry.
  double timeout_s = 20.0;
  double max_velocity_mps = 0.02;
  double max_angular_velocity_radps = 0.1745;
  int max_lost_frames = 5;  ///< Consecutive frames without features before stopping.
};

enum class MoveVFStatus {
  kAligned,         ///< Image error under the tolerance for hold_frames frames.
  kTimeout,         ///< Not aligned within timeout_s; arm stopped.
  kFeaturesLost,    ///< Features missing for max_lost_frames frames; arm stopped.
  kArmRefused,      ///< The streamer refused a step (limit, reach); arm stopped.
  kDeviceFault,     ///< Camera or arm fault; arm stopped.
  kInvalidRequest,  ///< Checked before moving; nothing moved.
  kStopped,         ///< wait_next_period returned false; arm stopped.
};
std::string_view toString(MoveVFStatus status);

struct MoveVFSample {
  double t_s = 0.0;
  double error_px = 0.0;  ///< RMS over the 8 image coordinates (2 points x 2 cameras x u,v).
  double controllable_error_px = 0.0;  ///< The same of J J+ e (see the file comment).
  double lambda = 0.0;                 ///< Gain used, 1/s.
};

struct MoveVFSummary {
  MoveVFStatus status = MoveVFStatus::kInvalidRequest;
  std::string message;
  int iterations = 0;
  double duration_s = 0.0;
  double final_error_px = 0.0;
  double final_controllable_error_px = 0.0;  ///< What the stop test compares, px.
  int lost_frames = 0;
  std::vector<MoveVFSample> history;
  bool ok() const { return status == MoveVFStatus::kAligned; }
  std::string report() const;  ///< One line.
};

class MoveVF {
 public:
  /// `rig` is the believed calibration (what the controller has).
  explicit MoveVF(const models::StereoRig& rig);
  /// Runs the servo loop: one measure() + one streamer command per call of
  /// wait_next_period (which advances one camera frame). The streamer's frame must be the
  /// bolt tip, already started. Never throws.
  MoveVFSummary run(const MoveVFRequest& request, PoseStreamer& streamer,
                    vision::ServoFeatureSource& features,
                    const std::function<bool()>& wait_next_period) const;

 private:
  models::StereoRig rig_;
};

}  // namespace linework::servo
