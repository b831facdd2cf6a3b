// Robot DB: the robot model (kinematic tree, joint limits, link shapes, tool
// frames, sensor mounts, present joint state) and its YAML file format.
//
// ## Kinematic convention (URDF-like, not Denavit-Hartenberg)
//
// Every joint has an origin pose `T_parent_joint` (the joint frame in its parent
// link's frame at q = 0) and a unit `axis` expressed in the joint frame. The child
// link's frame is the joint frame moved by q along or about that axis:
//
//   revolute:  T_parent_child(q) = T_parent_joint * [Rot(axis, q), 0]   (right hand)
//   prismatic: T_parent_child(q) = T_parent_joint * [I, axis * q]
//   fixed:     T_parent_child    = T_parent_joint
//
// so a chain composes as T_base_tip(q) = prod_i T_parent_child_i(q_i) * T_link_tip.
// We use this rather than DH because each origin is a pose a person can read off a
// drawing or a URDF, joints need not meet DH's axis rules, and the same form
// carries fixed mounts (tool, sensors). Joint positions are SI inside the code
// (rad for revolute, m for prismatic); the file speaks degrees and metres with the
// unit in every key name (`lower_deg`, `velocity_m_s`).
//
// ## Frames
//
// The links form one tree rooted at the vehicle link (`platform.root_link`):
//
//   world --T_world_vehicle--> vehicle --platform joints--> arm base
//         --arm joints--> last arm link --tool joints (fixed)--> gripper, held bolt
//
// Named frames (`frames:`) and the sensor frames are fixed frames attached to a
// link; together with the links they are the frames the kinematics answers for.
// Without a `platform:` section the arm base is the root and T_world_base = I.
//
// ## The file (see models/robots/lw6_boom/robot.yaml for a complete one)
//
//   version: 1
//   name: lw6_boom
//   platform: {T_world_vehicle: <pose>, root_link: vehicle, joints: [<joint>...]}
//   arm: {base_link: base_link, joints: [<joint>...]}        # movable joints in chain order
//   tool: {tcp_frame: tool, joints: [<fixed joint>...], held_object: {...}}
//   links: [{name, colour_rgba: [r,g,b,a], mass_kg, shapes: [<shape>...]}...]
//   frames: [{name, link, origin: <pose>}...]
//   sensors: {stereo: {link, frame, origin, calibration: <file>},
//             ft: {link, frame, origin, force_range_N: [x,y,z], torque_range_Nm: [x,y,z]}}
//   state: {revolute_deg: {<joint>: deg...}, prismatic_m: {<joint>: m...}}
//
//   <joint>: {name, type: revolute|prismatic|fixed, parent, child, origin: <pose>,
//             axis: [x,y,z], limits: {lower_deg, upper_deg, velocity_deg_s, effort_Nm}}
//            (prismatic: lower_m, upper_m, velocity_m_s, effort_N; fixed: no axis, no limits)
//   <shape>: {type: box, size_m: [x,y,z]} | {type: cylinder, radius_m, length_m}
//            | {type: sphere, radius_m} | {type: mesh, file, scale: [x,y,z]}, each with
//            an optional `origin` (box/cylinder/sphere centred there, cylinder along z)
//   <pose>:  {xyz: [m], rpy_deg: [roll, pitch, yaw]} or {xyz: [m], quat_wxyz: [...]}
//
// `origin` is always the pose of the thing in the link (or parent link) it hangs
// on. File paths are relative to the robot file. Unknown keys are errors.
//
// ## Writing
//
// Two writers, for two jobs. saveRobotState() is what runs in service (the arm
// controller's UpdateRobotDB): it rewrites only the top-level `state:` block as
// text and leaves every other byte alone, so the comments that say where the
// dimensions come from survive. writeRobot() emits a whole model (e.g. built in
// code or imported from CAD) in a fixed, tidy key order; yaml-cpp keeps no
// comments, so a file written this way has only the header comment it adds.
// Either way the result loads back to an equal model.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace linework::models {

enum class JointType { revolute, prismatic, fixed };
/// "revolute", "prismatic" or "fixed" (the words the file uses).
std::string_view toString(JointType type);

/// One joint of the tree. Positions in SI: rad (revolute) or m (prismatic).
struct JointSpec {
  std::string name;
  JointType type = JointType::fixed;
  std::string parent_link;
  std::string child_link;
  /// Pose of the joint frame in the parent link frame at q = 0.
  Eigen::Isometry3d T_parent_joint = Eigen::Isometry3d::Identity();
  /// Unit axis in the joint frame (rotation axis, right-handed; or translation
  /// direction). Unused for fixed joints.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double position_lower = 0.0;  ///< rad or m; lower < upper for movable joints.
  double position_upper = 0.0;  ///< rad or m.
  double velocity_limit = 0.0;  ///< rad/s or m/s; > 0 for movable joints.
  double effort_limit = 0.0;    ///< N m or N; 0 when the file does not give it.

  bool movable() const { return type != JointType::fixed; }
  /// T_parent_child(q) by the convention in the file comment above.
  Eigen::Isometry3d T_parent_child(double q) const;
};

enum class ShapeType { box, cylinder, sphere, mesh };
std::string_view toString(ShapeType type);

/// A visual/collision shape of a link, in metres.
struct LinkShape {
  ShapeType type = ShapeType::box;
  /// Pose of the shape in the link frame: the centre of a box, cylinder or sphere
  /// (a cylinder's axis is the shape's z), the origin of a mesh.
  Eigen::Isometry3d T_link_shape = Eigen::Isometry3d::Identity();
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Zero();  ///< Box: full edge lengths.
  double radius_m = 0.0;                                 ///< Cylinder, sphere.
  double length_m = 0.0;                                 ///< Cylinder: along shape z.
  std::string mesh_path;  ///< Mesh: absolute path (the file names it relative to itself).
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();  ///< Mesh units to metres, per axis.
};

struct LinkSpec {
  std::string name;
  std::vector<LinkShape> shapes;
  Eigen::Vector4d colour_rgba{0.7, 0.7, 0.7, 1.0};  ///< Each in [0, 1].
  std::optional<double> mass_kg;                    ///< > 0 when given.
};

/// A named frame fixed to a link (flange, tool centre point, bolt tip, ...).
struct FrameSpec {
  std::string name;
  std::string link;
  Eigen::Isometry3d T_link_frame = Eigen::Isometry3d::Identity();
};

/// The movable platform the arm stands on (vehicle with boom slew and lift).
struct PlatformSpec {
  /// Pose of the vehicle (root link) in the world (z up).
  Eigen::Isometry3d T_world_vehicle = Eigen::Isometry3d::Identity();
  /// Root of the link tree; empty when the file has no platform (root = arm base).
  std::string root_link;
  /// Movable ones form one chain root_link -> arm base in this order; fixed ones
  /// may also carry side branches (a camera mast).
  std::vector<JointSpec> joints;
};

struct ArmSpec {
  std::string base_link;  ///< The "base" frame of fk() and jacobian().
  /// Movable ones form one serial chain from base_link in this order; that order
  /// is the order of q_arm.
  std::vector<JointSpec> joints;
};

/// What the gripper holds (the bolt to insert).
struct HeldObjectSpec {
  std::string kind;         ///< "bolt".
  std::string designation;  ///< Free text, e.g. "M16x60 hex bolt (ISO 4017)".
  std::string link;         ///< The link whose shapes draw it.
  std::string tip_frame;    ///< A frame at its tip, z along its axis out of the tip.
  double shank_diameter_m = 0.0;
  double length_m = 0.0;   ///< Under the head to the tip.
  double chamfer_m = 0.0;  ///< Axial length of the 45 deg tip chamfer; 0 for none.
};

/// The end effector. Its joints are fixed mounts hung below the last arm joint.
struct ToolSpec {
  std::string tcp_frame;  ///< The frame that MoveP/MoveVF command ("tool"); may be empty.
  std::vector<JointSpec> joints;
  std::optional<HeldObjectSpec> held_object;
};

/// Stereo pair: the pose of the left camera (x right, y down, z forward); the right
/// camera follows from the calibration's T_right_left.
struct StereoMount {
  std::string frame;  ///< Name of the left-camera frame, e.g. "stereo_left".
  std::string link;
  Eigen::Isometry3d T_link_left = Eigen::Isometry3d::Identity();
  std::string calibration_path;  ///< Absolute; OpenCV FileStorage stereo calibration.
};

/// Wrist force/torque sensor: its measurement frame and range.
struct FtMount {
  std::string frame;  ///< Name of the measurement frame, e.g. "ft_frame".
  std::string link;
  Eigen::Isometry3d T_link_sensor = Eigen::Isometry3d::Identity();
  Eigen::Vector3d force_range_N = Eigen::Vector3d::Zero();  ///< |Fx|,|Fy|,|Fz| max; 0 = not given.
  Eigen::Vector3d torque_range_Nm = Eigen::Vector3d::Zero();  ///< |Tx|,|Ty|,|Tz| max.
};

/// Joint positions by joint name, SI (rad or m). A movable joint that is absent is at 0.
struct JointState {
  std::map<std::string, double> positions;
};

struct RobotModel {
  std::string name;
  std::string description;
  std::string source_file;  ///< Path it was loaded from ("" if built in code); not compared.
  PlatformSpec platform;
  ArmSpec arm;
  ToolSpec tool;
  std::vector<LinkSpec> links;
  std::vector<FrameSpec> frames;
  std::optional<StereoMount> stereo;
  std::optional<FtMount> ft;
  JointState state;

  /// platform.root_link, or arm.base_link when there is no platform.
  const std::string& rootLink() const;
  /// All joints: platform, then arm, then tool, each in file order.
  std::vector<const JointSpec*> allJoints() const;
  const JointSpec* findJoint(std::string_view name) const;  ///< nullptr if absent.
  const LinkSpec* findLink(std::string_view name) const;
  const FrameSpec* findFrame(std::string_view name) const;  ///< frames: only, not sensors.
  /// Movable arm joints in chain order (the order of q_arm).
  std::vector<std::string> armJointNames() const;
  /// Movable platform joints in chain order (the order of q_platform).
  std::vector<std::string> platformJointNames() const;
};

/// Reads and validates a Robot DB file. Every error is a ParseError naming the
/// file and the line of the offending node ("file:line:column: message").
///
/// Checks: version 1; unknown keys; names unique (joints; links, frames and sensor
/// frames share one namespace) and made of letters, digits, '_', '-', '.'; joint
/// parents/children are declared links; the joints make a tree rooted at the root
/// link that reaches every link; platform movable joints lie on the chain root ->
/// arm base, arm movable joints on one serial chain below the base in file order,
/// tool joints are fixed and hang below the last arm joint; limits lower < upper,
/// velocity > 0, effort >= 0; axes of unit length within 1e-6 (hand-typed axes
/// such as [0, 0.707107, 0.707107] are off by ~3e-7; a typo like [0, 1, 1] is far
/// outside; accepted axes are then normalised exactly); shape sizes and masses
/// > 0, colours in [0, 1]; referenced files (meshes, calibration) exist relative to
/// the robot file; state names are movable joints of the matching kind and
/// positions lie within limits (to 1e-9 rad or m, the rounding of written degrees).
RobotModel loadRobot(const std::string& path);

/// The semantic checks of loadRobot() for a model built in code. Throws ParseError
/// located at model.source_file (no line) on the first problem.
void validate(const RobotModel& model);

/// Writes the whole model (validated first) in a fixed key order with a header
/// comment and the state block of saveRobotState(). Mesh and calibration paths are
/// written relative to the new file's folder when the two share a top-level folder
/// (a file beside its meshes gets "meshes/bolt.obj"), else absolute. Throws
/// ParseError when the model is invalid, std::runtime_error when the file cannot be
/// written.
void writeRobot(const std::string& path, const RobotModel& model);

/// Updates the present state in the robot file at `path`: joints named in
/// `state` take the new positions, the others keep theirs. Only the top-level
/// `state:` block is rewritten (appended if absent); the rest of the file, comments
/// included, is kept byte for byte. The new text is loaded and checked before it
/// replaces the file (written to a temporary file and renamed). Throws
/// std::invalid_argument for an unknown or fixed joint, a non-finite position or
/// one outside the limits; ParseError if the file itself does not load.
void saveRobotState(const std::string& path, const JointState& state);

/// Multi-line summary for people: name, platform, joints with limits (deg, mm),
/// tool, frames, sensors, present state and the tool pose in the world (mm, deg).
std::string describe(const RobotModel& model);

/// "" when a and b are equal (strings exactly; numbers, pose matrix entries and
/// joint positions within `tolerance`), else one line per difference. source_file
/// is not compared.
std::string compareRobots(const RobotModel& a, const RobotModel& b, double tolerance = 1e-9);

}  // namespace linework::models
