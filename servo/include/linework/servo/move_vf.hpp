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
// stays under tolerance_px for hold_frames consecutive frames (settle_error_px = 0), else
// the settle phase below begins.
//
// ## Settle (settle_error_px > 0, the default)
//
// The servo loop above averages the noise only over its closed-loop time constant (about
// 80 frames at lambda = 1/s and 40 Hz), and the stereo depth is coarse: Z^2 / (f b) =
// 1.56^2 / (554 * 0.3) = 15 mm per pixel of disparity, so 0.1 px of noise per coordinate
// and frame is ~2 mm of depth per frame, and the hole axis is 40 deg off the line of sight.
// Once near the goal the scene is static, so the information grows with the frames: when
// the servo's controllable error is under max(settle_start_px, tolerance_px) for
// hold_frames frames the arm holds (zero twist: the commanded pose stays) and:
//
//   1. settle_wait_frames frames are ignored (latency, joint servos settling);
//   2. the features (the 8 reprojected coordinates s and the two triangulated points) are
//      accumulated: weighted sums of s, s s^T, T and B, weight n (frames);
//   3. every settle_batch_frames frames: m = mean of s, the tail goal at L = |B_m - T_m|
//      (the length of the averaged points: the mean of per-frame |B - T| is biased up by
//      the depth noise), e = m - s*, J at the averaged points, the controllable error
//      J J+ e and its standard error SE = sqrt(tr(D P C P^T D) / 8 / n) (C the per-frame
//      covariance of s from the sums, P = J J+, D the pixel scale): RMS px like error_px;
//   4. if SE <= SE* and |J J+ e| < max(tolerance_px, SE*): the last correction
//      d = -J+ e is commanded, settle_wait_frames pass, kAligned. Else if the error is
//      significant (> 2 SE) or SE is reached: the correction d = -J+ e (a displacement of
//      the tip frame, m and rad) is commanded over the fewest frames that respect
//      max_velocity_mps and max_angular_velocity_radps, then step 1. Else: step 2.
//
// SE* = max(settle_error_px, b / 10), b the source's systematic error per coordinate
// (ServoFeatureSource::systematicError_px; 0 for the projected points): averaging the
// noise below a tenth of a bias that stays changes the end error's RMS by under 0.5 %,
// and a tolerance under the standard error could not be decided. The reported tip
// covariance adds b^2 per coordinate to the averaged noise's.
//
// A correction does not discard the frames averaged so far: they are shifted by its
// predicted image change a = J d (sums: s += a, s s^T and T, B accordingly; |d| is small,
// so the linear prediction is exact to ~|d|^2 / Z), and, as a Kalman filter's time update
// with a process noise of (0.1 |a|)^2 (10 %: the mount's 1 deg, the calibration's ~1.4 %
// and the joint zeros' ~1 % error of the executed motion, with margin) against the
// per-frame variance, their weight shrinks: n <- n / (1 + n q / var). The commanded pose
// moves exactly by d in the model (PoseStreamer integrates from the last command).
// A lost frame in the settle phase is not averaged (max_lost_frames applies as in the
// servo phase); timeouts count the whole run.
//
// Accuracy (bench/servo_move_vf_bench.cpp, sim/perturbations/movevf.yaml, 0.1 px per bolt
// coordinate and frame, 0.01 px on the hole, 100 trials, seeds 1000..1099): the per-frame
// controllable error is ~0.085 px RMS, so SE 0.004 px takes ~450 frames (12 s at 40 Hz);
// 95 of 100 end within 0.3 mm and 0.5 deg (axis mean 0.127 mm, p99 0.346 mm; angle p99
// 0.412 deg; time to converge 17.6 s on average). The misses (0.31-0.53 mm off the axis,
// one at 0.518 deg) are the hole input's own error plus what the bolt's depth noise
// leaves (LINEWORK_BENCH_VERBOSE=1 splits the end error into the two: the input is the
// measurement against the same measurement without noise). The bolt's share is along the
// stereo depth (15 mm per px of disparity) and shrinks only as 1/sqrt(frames) (with the
// earlier hole model, SE 0.003 px, ~790 frames, 26 s, gave one more trial in; 0.002 px,
// 51 s, two). With noise-free bolt points (settle_error_px = 0, tolerance 0.002 px) 98 of
// 100 (axis p99 0.316 mm, angle p99 0.364 deg): the ceiling that the hole measurement sets
// (0.01 px on the entry centre, i.e. ~0.2 mm of depth 40 deg off the axis, and the
// tracker-like 0.119 deg per axis, sim/servo_features.hpp), measured once. With the hole
// exact (0 px, 0 deg) and the bolt at 0.1 px, 100 of 100 (axis max 0.239 mm, angle max
// 0.324 deg): MoveVF's own share; at 0.005 px 98, at 0.005 px and 0.06 deg 99. Re-measuring the
// hole every frame would not raise it: what a detector or tracker gets wrong on a static
// scene is a bias of the trial, which averaging keeps. With settle_error_px = 0 the loop
// stops at the servo stop test (83 of 100 within 0.3 mm and 0.5 deg at 0.015 px, measured
// before the set-up's standoff change).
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
// The settle phase runs in the same loop (one frame per call; a correction takes >= 1).
// Every stop (aligned, timeout, lost, refused, stopped) calls streamer.hold().
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <limits>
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
  /// Settle phase (file comment, "Settle"): after the stop test above the arm holds and
  /// the features are averaged; aligned when the standard error of the averaged
  /// controllable error is at most settle_error_px and the averaged controllable error is
  /// under tolerance_px. 0: no settle phase (aligned at the stop test, as before).
  double settle_error_px = 0.004;
  /// The servo phase hands over to the settle phase when its controllable error is under
  /// max(settle_start_px, tolerance_px) for hold_frames frames (settle phase only).
  double settle_start_px = 0.1;
  int settle_batch_frames = 20;  ///< Frames averaged between two decisions, >= 2.
  /// Frames ignored after each commanded correction (latency + joint servo settling), >= 0.
  int settle_wait_frames = 5;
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
  double lambda = 0.0;                 ///< Gain used, 1/s (0 in the settle phase).
  /// Settle phase only (else 0): the standard error of the averaged controllable error, px.
  double standard_error_px = 0.0;
  bool settling = false;  ///< A settle-phase decision (one per batch), not a servo frame.
};

struct MoveVFSummary {
  MoveVFStatus status = MoveVFStatus::kInvalidRequest;
  std::string message;
  int iterations = 0;
  double duration_s = 0.0;
  double final_error_px = 0.0;
  double final_controllable_error_px = 0.0;  ///< What the stop test compares, px.
  int lost_frames = 0;
  double settle_start_s = -1.0;          ///< When the settle phase began; -1: it did not.
  int settle_frames = 0;                 ///< Frames averaged in the settle phase.
  int settle_corrections = 0;            ///< Corrections commanded in the settle phase.
  double final_standard_error_px = 0.0;  ///< Of the averaged controllable error (settle), px.
  /// The covariance of the tip's place against the goal that the images put it at, from
  /// the last settle decision: J+ (C / n) J+^T (C the per-frame covariance of the 8
  /// features, n the frames averaged, J+ as in the control law), its translation block in
  /// the believed left camera frame, m^2, with the source's stated systematic error added
  /// per coordinate (file comment, "Settle"). What it leaves out: the hole measurement (the
  /// goal's own error, request.T_left_hole), biases of the features beyond the stated one, the last
  /// correction's execution error (10 % of a step that is itself within the standard error). NaN
  /// without a settle phase.
  Eigen::Matrix3d final_tip_covariance_left_m2 =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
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
