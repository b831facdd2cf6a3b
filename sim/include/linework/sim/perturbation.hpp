// Perturbations: the simulated truth that differs from the nominal models (DESIGN.md
// section 6). A perturbation spec (YAML) says by how much the true robot kinematics,
// camera intrinsics and extrinsics, poses of work objects and features, and sensor
// imperfections differ from the Robot DB, the stereo calibration and the Environment DB:
// each item either by a fixed amount or drawn from a distribution with one seed. The draw
// gives a Perturbation, a plain struct of numbers: that is the ground truth of a run, and
// it is written as YAML beside the run's results (writePerturbation).
//
// The World is built from the perturbed models (perturbRobot, perturbEnvironment,
// worldOptions; the cameras from simCameraSetup/simCameraOptions) while the controller
// keeps the nominal ones.
//
// ## Pose errors: one convention everywhere
//
// A pose error E = [R(rotvec), xyz] is the pose of the TRUE frame in the NOMINAL frame,
// expressed in the nominal frame's own axes:
//
//   T_ref_true = T_ref_nominal * E,   E = [exp([rotvec]x), xyz]
//
// so xyz moves the frame along its own axes and rotvec turns it about its own origin
// (rotation vector = axis * angle, R = exp([rotvec]x)). For a hole, xyz z is along the
// hole axis; for a camera, z is along the optical axis; for a joint origin, the axes are
// those of the joint frame. Errors compose down the trees: a child keeps its nominal pose
// relative to its (perturbed) parent, times its own error.
//
// ## The spec file
//
//   format: linework-perturbation        # required
//   version: 1                           # required
//   robot:
//     joints:
//       all_arm_joints:                  # every movable arm joint, each its own draw
//         origin: {xyz_mm: <vec3>, rotvec_deg: <vec3>}   # error of T_parent_joint
//         length_scale: <scalar>         # relative error of the origin's translation
//         encoder_offset_deg: <scalar>   # revolute arm joints
//         encoder_offset_mm: <scalar>    # prismatic arm joints
//       joint_2:                         # any joint of the robot (platform, arm, tool);
//         origin: {...}                  # its keys replace those of all_arm_joints
//   camera:
//     mount: <pose error>                # pose of the true left camera in the nominal one
//     T_left_right: <pose error>         # pose of the true right camera in the nominal one
//                                        # (the left camera held fixed)
//     left: {fx_px, fy_px, cx_px, cy_px, k1, k2, p1, p2, k3}   # each a <scalar>:
//     right: {...}                       # true minus nominal (px; unitless for k, p)
//   environment:
//     CrossArm: <pose error>             # any object or feature of the Environment DB
//     Hole_RoadSide_CrossArm: <pose error>
//   sensors:
//     image_noise_sigma_dn: 1.0          # Gaussian image noise, 8-bit gray levels (>= 0)
//     latency_frames: 1                  # images delivered this many frames late (>= 0)
//     ft_bias_force_N: <vec3>            # F/T bias in the sensor frame
//     ft_bias_torque_Nm: <vec3>
//     ft_noise_sigma_force_N: 0.2        # per-axis standard deviations (>= 0)
//     ft_noise_sigma_torque_Nm: 0.005
//   drawn_from: {spec: <text>, seed: <int>}   # optional, informational (the writer's)
//
//   <pose error>: {xyz_mm: <vec3>, rotvec_deg: <vec3>}, either key optional
//   <vec3>:       [<scalar>, <scalar>, <scalar>], or one distribution map drawn for each
//                 component independently (`xyz_mm: {sigma: 0.5}`)
//   <scalar>:     a number (a fixed amount), or a distribution:
//                 {sigma: s}            normal, mean 0, standard deviation s >= 0
//                 {mean: m, sigma: s}   normal, mean m
//                 {uniform: [a, b]}     uniform on [a, b), a <= b
//
// Every section and key is optional (an empty spec is the nominal truth: see
// sim/perturbations/none.yaml); unknown keys are errors. What the joint keys do, with
// s = length_scale, dq = encoder offset, a = the joint axis, T_pj = [R, t] the nominal
// T_parent_joint:
//
//   T_parent_joint_true = [R, (1 + s) t] * E_origin * [Rot(a, dq) | dq a]
//
// (the last factor Rot(a, dq) for revolute joints, the translation dq a for prismatic ones),
// so that T_parent_child_true(q) = [R, (1 + s) t] * E_origin * T_joint(q + dq): the joint
// is truly at q + dq when its encoder reads q. The World reads and commands q.
//
// ## Draws: reproducible and independent of the rest of the spec
//
// Every scalar of the spec (each component of a vec3 separately) is drawn from its own
// std::mt19937_64 (fully specified by the C++ standard) seeded with
//
//   splitmix64(seed XOR fnv1a64(path))
//
// where path names the scalar after its expansion, e.g. "robot.joints.joint_2.origin.
// xyz_mm[0]", "camera.left.fx_px", "environment.CrossArm.rotvec_deg[2]",
// "sensors.ft_bias_force_N[1]" (a joint drawn through all_arm_joints uses its own name).
// Uniform doubles are the top 53 bits of one 64-bit output times 2^-53; a normal value is
// Box-Muller from two such uniforms u1, u2: mean + sigma sqrt(-2 ln(1 - u1)) cos(2 pi u2).
// (std::normal_distribution is not used: its algorithm differs between standard
// libraries.) So a seed always gives the same value for an item, whatever else the spec
// holds, in whatever order; fixed amounts consume nothing. (Bit for bit on one platform;
// another libm may round log or cos differently in the last bit.)
//
// ## Errors
//
// Bad specs throw models::ParseError "file:line:column: message": unknown keys, bad
// numbers, negative sigma, a distribution map with other keys or uniform bounds a > b,
// unknown joint, object or feature names (checked against the models at the draw), an
// encoder offset of the wrong kind for the joint, a camera mount error for a robot
// without a stereo mount.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>

namespace linework::sim {

/// The pose of a true frame in its nominal frame (see the file comment), SI units.
struct PoseError {
  Eigen::Vector3d xyz_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotvec_rad = Eigen::Vector3d::Zero();  ///< Axis * angle.

  /// E = [exp([rotvec]x), xyz]: T_ref_true = T_ref_nominal * E.
  Eigen::Isometry3d T_nominal_true() const;
  bool isZero() const { return xyz_m.isZero(0.0) && rotvec_rad.isZero(0.0); }
};

/// The true geometry of one joint relative to the Robot DB.
struct JointError {
  PoseError origin;           ///< Error of T_parent_joint (after the length scale).
  double length_scale = 0.0;  ///< t_true = (1 + length_scale) * t_nominal (unitless).
  /// rad (revolute) or m (prismatic): the joint is truly at q + encoder_offset when its
  /// encoder reads q. Always 0 for fixed joints.
  double encoder_offset = 0.0;
  /// The joint's type in the model it was drawn for (says whether encoder_offset is rad
  /// or m, and which key the writer uses).
  models::JointType joint_type = models::JointType::revolute;
  models::SourceLocation defined_at;  ///< The spec entry it was drawn from.

  bool isZero() const { return origin.isZero() && length_scale == 0.0 && encoder_offset == 0.0; }
};

/// True minus nominal intrinsics of one camera.
struct IntrinsicsError {
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  models::Distortion distortion;  ///< Added coefficient by coefficient.

  bool isZero() const {
    return fx_px == 0 && fy_px == 0 && cx_px == 0 && cy_px == 0 && distortion.isZero();
  }
};

struct CameraError {
  /// Pose of the true left camera in the nominal one: T_link_left_true =
  /// T_link_left * E (the whole rig moves with it).
  PoseError mount;
  /// T_left_right_true = T_left_right * E.
  PoseError T_left_right;
  IntrinsicsError left;
  IntrinsicsError right;
  models::SourceLocation mount_defined_at;

  bool isZero() const {
    return mount.isZero() && T_left_right.isZero() && left.isZero() && right.isZero();
  }
};

/// Pose error of an Environment DB object (T_parent_obj_true = T_parent_obj * E) or
/// feature (T_obj_feature_true = T_obj_feature * E).
struct FrameError {
  PoseError error;
  models::SourceLocation defined_at;
};

/// Sensor imperfections. Consumed by the simulated devices (worldOptions() for the F/T
/// sensor; image noise and latency by the simulated cameras).
struct SensorError {
  double image_noise_sigma_dn = 0.0;  ///< Per pixel and channel, 8-bit gray levels.
  int latency_frames = 0;             ///< Images arrive this many frames late.
  Eigen::Vector3d ft_bias_force_N = Eigen::Vector3d::Zero();    ///< Sensor frame.
  Eigen::Vector3d ft_bias_torque_Nm = Eigen::Vector3d::Zero();  ///< Sensor frame.
  double ft_noise_sigma_force_N = 0.0;                          ///< Per axis.
  double ft_noise_sigma_torque_Nm = 0.0;                        ///< Per axis.

  bool isZero() const {
    return image_noise_sigma_dn == 0 && latency_frames == 0 && ft_bias_force_N.isZero(0.0) &&
           ft_bias_torque_Nm.isZero(0.0) && ft_noise_sigma_force_N == 0 &&
           ft_noise_sigma_torque_Nm == 0;
  }
};

/// The drawn truth: plain numbers, SI units (m, rad). What ground truth reports.
struct Perturbation {
  std::string spec_file;   ///< The spec it was drawn from ("" when built in code).
  std::uint64_t seed = 0;  ///< The seed of the draw.
  std::map<std::string, JointError> joints;  ///< By joint name.
  CameraError camera;
  std::map<std::string, FrameError> environment;  ///< By object or feature name.
  SensorError sensors;

  /// True when applying it changes nothing (the "none" spec).
  bool isZero() const;
};

/// A parsed spec (the YAML document with its locations), ready to be drawn.
class PerturbationSpec {
 public:
  /// Reads and checks the file's structure, numbers and distributions (names are
  /// checked at the draw, against the models). Throws models::ParseError.
  static PerturbationSpec load(const std::string& path);
  /// Same on in-memory text; `name` is the file name used in messages.
  static PerturbationSpec parse(const std::string& yaml_text, const std::string& name);

  ~PerturbationSpec();
  PerturbationSpec(const PerturbationSpec&);
  PerturbationSpec& operator=(const PerturbationSpec&);
  PerturbationSpec(PerturbationSpec&&) noexcept;
  PerturbationSpec& operator=(PerturbationSpec&&) noexcept;

  const std::string& file() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit PerturbationSpec(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Draws every item of the spec with `seed` (see "Draws" above). The robot and the
/// environment give the names that all_arm_joints expands to and against which the names
/// of the spec are checked (ParseError at the offending key).
Perturbation drawPerturbation(const PerturbationSpec& spec, std::uint64_t seed,
                              const models::RobotModel& robot,
                              const models::Environment& environment);

/// PerturbationSpec::load(path) then drawPerturbation().
Perturbation loadPerturbation(const std::string& path, std::uint64_t seed,
                              const models::RobotModel& robot,
                              const models::Environment& environment);

/// The true robot: joint origins and offsets changed as in the file comment, the stereo
/// mount by camera.mount. Everything else (limits, shapes, state) is the nominal model's,
/// so an all-zero perturbation returns a model equal to `nominal`. Throws ParseError at
/// the entry's spec location for a joint the model lacks, or a mount error without a
/// stereo mount; and ParseError from models::validate if the result is not a valid model.
models::RobotModel perturbRobot(const models::RobotModel& nominal, const Perturbation& p);

/// The true environment: objects first (T_parent_obj * E, through setPoseInParent), then
/// features (T_obj_feature * E, through setWorldPose relative to the true object).
/// Throws ParseError at the entry's location for an unknown name, or when the moved hole
/// of a drilled box could no longer be drilled (Environment::setWorldPose's rule).
models::Environment perturbEnvironment(const models::Environment& nominal, const Perturbation& p);

/// The true stereo rig: intrinsics plus the deltas, T_left_right * E. Throws
/// std::invalid_argument when a true camera is not a valid PinholeCamera (e.g. fx <= 0).
models::StereoRig perturbRig(const models::StereoRig& nominal, const Perturbation& p);

/// `base` with the F/T bias and noise of p.sensors (and `base`'s seed kept).
WorldOptions worldOptions(const Perturbation& p, WorldOptions base = {});

/// The simulated stereo camera of a perturbed run: believed_rig = `nominal` (what the
/// controller is told), true_rig = perturbRig(nominal, p), and T_frame_left_true =
/// identity, because the mount error is already in the stereo frame of
/// perturbRobot(...): build the World from the perturbed robot so that
/// World::trueWorldPose(left_frame) is the true left camera (do not add p.camera.mount
/// a second time).
SimStereoCameraSetup simCameraSetup(const models::StereoRig& nominal, const Perturbation& p,
                                    const std::string& left_frame = "stereo_left");

/// `base` with the pixel noise (image_noise_sigma_dn) and latency of p.sensors.
SimStereoCameraOptions simCameraOptions(const Perturbation& p, SimStereoCameraOptions base = {});

/// Multi-line summary for people, in mm, deg, px (only the non-zero items).
std::string describe(const Perturbation& p);

/// The drawn values as a spec of fixed amounts (mm, deg, px; 17 significant digits) with
/// a header comment and `drawn_from: {spec, seed}`: the ground truth of a run. Loading it
/// with any seed gives the same perturbation back (to the rounding of the unit
/// conversion, ~1e-16 relative).
std::string toYaml(const Perturbation& p);
/// Writes toYaml(p) to path. Throws std::runtime_error when it cannot.
void writePerturbation(const std::string& path, const Perturbation& p);

}  // namespace linework::sim
