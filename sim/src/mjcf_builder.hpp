// Private: the MJCF text of a World, generated from the Robot DB and the Environment DB
// (DESIGN.md section 6), and the geometry helpers it uses. No MuJoCo types here: the
// builder only writes text, so its geometry can be tested without a simulator.
//
// ## What the generated MJCF holds (and the names World::Impl maps)
//
// - Robot: one <body> per link, named as the link, nested along the joint tree from
//   the root link, at T_parent_joint; movable joints are <joint>s named as the DB joint
//   (hinge or slide, axis in the child frame, range = the DB limits, armature = the
//   drive's reflected inertia). The root link is welded to the world at
//   T_world_vehicle (no platform: at the identity, as models::Kinematics assumes).
//   Named frames and sensor frames are <site>s named as the frame.
// - Servos: one <general> actuator "servo:<joint>" per movable platform and arm joint,
//   an affine PD position servo (see ServoGains), ctrlrange = joint limits, forcerange
//   = +-effort limit.
// - Wrist F/T: <force> "ft:force" and <torque> "ft:torque" on the site of the F/T
//   frame, which sits on the tool-side body (see buildMjcf).
// - Environment: one static <body> per object at its world pose, named as the object,
//   with a <site> per feature, named as the feature. Drawn and collision shapes are
//   separate where they differ: a drilled box draws as its mesh (Environment::mesh) and
//   collides as boxes around open holes (drilledBoxCollision); long boxes and cylinders
//   collide in short pieces. Collision pieces sit in static child bodies
//   "<object>:part:<k>" (see kMaxBoxAspect for why).
// - A visual ground plane ("ground", no contact) at the root link's frame when the robot
//   has a platform (the vehicle stands on the ground), and one directional light.
// - <custom> metadata that World::fromMjcf reads back (so that a dumped MJCF file is a
//   complete world): "linework:arm_joints" / "linework:platform_joints" (joint names in
//   the Robot DB's order), "linework:velocity_limit:<joint>" (rad/s or m/s),
//   "linework:bolt" ("<bolt body> <tip site>").
// - <keyframe> "linework:initial": the Robot DB's present state (qpos) and the servo
//   targets at that state (ctrl).
//
// Names with a ':' are generated helpers (geoms "<link>:visual:<i>", "<object>:collision:<i>",
// actuators "servo:<joint>", ...); DB names cannot contain one, and World::Impl's frame
// maps skip them. Geom groups and contact bits: see the constants below.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include <linework/models/environment.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/world.hpp>

namespace linework::sim::detail {

// --- Geom groups (MuJoCo renders groups 0-2 by default) -------------------------------
constexpr int kGroupVisual = 0;         ///< Drawn; collides too where the shape serves both.
constexpr int kGroupCollisionOnly = 3;  ///< Not drawn: hole rings, bolt shank/chamfer/head.
constexpr int kGroupSites = 4;          ///< Frame sites (not drawn by default).

// --- Contact filter bits (MuJoCo: two geoms collide when (contype1 & conaffinity2) or
// (contype2 & conaffinity1) is non-zero) -------------------------------------------------
// Environment geoms have contype 1, conaffinity 0: they never collide with each other.
// Robot links and the bolt have contype 0 and conaffinity 1: they collide with the
// environment only (no self-collision: the arm controller keeps the arm clear of itself,
// and the primitive link outlines overlap at every joint of a compact arm).
constexpr int kContypeEnvironment = 1;
constexpr int kConaffinityRobot = 1;

// --- Contact model (steel bolt in a steel crossarm at a 1 ms step) --------------------
// friction: mu = 0.3, dry-to-lightly-oiled galvanised steel on steel (handbook range
//   0.2-0.4 for such pairs; clean dry steel is higher, greased lower). Torsional and
//   rolling coefficients are unused at condim 3.
// condim 3: normal force plus 2-D sliding friction (a pyramidal cone), which is what a
//   peg-in-hole needs; torsional friction (condim 4) would only resist spinning the bolt.
// solref (timeconst 4 ms, damping ratio 1): MuJoCo's contact is a spring-damper on the
//   penetration with time constant tau; it must be >= 2 steps to be stable (MuJoCo's
//   rule), and 4 steps at 1 ms is as stiff as stays well clear of that limit. Critical
//   damping: no bounce and no chatter when the arm presses the bolt on an edge.
// solimp (0.95, 0.99, 1 mm): the impedance d rises from 0.95 at first touch to 0.99 at
//   1 mm penetration. At rest the penetration is r = (1 - d) / d * a0 / k with
//   k = 1 / (d_max tau zeta)^2 = 6.4e4 s^-2 and a0 the acceleration the pushing force
//   would give the free contact point; for 1 kN on a 50 kg effective mass (a0 = 20 m/s^2)
//   r ~ 17 um: no visible sinking into the walls.
constexpr double kFriction = 0.3;
constexpr double kContactTimeConstant_s = 0.004;
constexpr double kContactDampingRatio = 1.0;
constexpr double kSolimpDmin = 0.95;
constexpr double kSolimpDmax = 0.99;
constexpr double kSolimpWidth_m = 0.001;
/// The largest timestep for which the contact time constant is >= 2 steps.
constexpr double kMaxTimestep_s = kContactTimeConstant_s / 2.0;

// --- Servos ------------------------------------------------------------------------------
// Each movable joint has a PD position servo with gravity feed-forward (applied by the
// World each step, see sim_devices.hpp). Gains are set from the joint-space inertia
// M_ii at the initial state (armature included) for a critically damped loop of natural
// frequency omega: kp = M_ii omega^2, kv = 2 zeta M_ii omega. 10 Hz for the arm is the
// position-loop bandwidth of an industrial arm; the boom platform is slower (5 Hz).
constexpr double kArmServoBandwidth_Hz = 10.0;
constexpr double kPlatformServoBandwidth_Hz = 5.0;
constexpr double kServoDampingRatio = 1.0;
// Reflected drive inertia J_rotor N^2 (the DB gives none): a 1e-4 kg m^2 rotor through a
// 100:1 gear gives 1 kg m^2; through a 10 mm-lead ball screw (N = 2 pi / 0.01 rad/m)
// 1e-4 * 628^2 ~ 40 kg.
constexpr double kRevoluteArmature_kgm2 = 1.0;
constexpr double kPrismaticArmature_kg = 40.0;
// Effort limit when the DB gives none (effort 0): E = kp (e_margin + 2 v_max / omega),
// i.e. the torque at the following error of full-speed tracking (a critically damped
// loop lags a ramp by 2 v / omega) plus 0.1 rad (or 0.1 m) for loads and accelerations.
constexpr double kDefaultEffortMargin = 0.1;
// Density of links without mass_kg (the arm links of lw6_boom): water, MuJoCo's own
// default; a placeholder until the DB gives masses.
constexpr double kDefaultDensity_kgm3 = 1000.0;

// --- Hole rings --------------------------------------------------------------------------
/// Ring boxes around each hole: a regular 16-gon whose inscribed circle is the hole's
/// true radius, so the clearance for the bolt is never smaller than the drawing's
/// (the corners bulge 1/cos(pi/16) - 1 = 2% of r, 0.18 mm for an 18 mm hole).
constexpr int kHoleRingSegments = 16;
/// The ring fills a square cell of half-width r + 3 mm around the hole.
constexpr double kHoleCellWall_m = 0.003;

struct ServoGains {
  double kp = 1.0;      ///< N m/rad or N/m.
  double kv = 0.0;      ///< N m s/rad or N s/m.
  double effort = 0.0;  ///< N m or N (> 0).
};

/// An oriented box: centre and axes T_obj_box, half edge lengths.
struct CollisionBox {
  Eigen::Isometry3d T_obj_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_size_m = Eigen::Vector3d::Zero();
};

/// Collision pieces are kept short: MuJoCo 2.2 prunes geom pairs by bounding spheres only
/// (no AABB midphase), so a 1.8 m crossarm slab or a 12 m pole as one geom would be
/// tested in the narrow phase against every nearby robot geom, every step (measured: the
/// default world spent 100 of its 118 us per step colliding). Boxes are at most
/// kMaxBoxAspect times the box's middle dimension long; cylinders and cones are cut into
/// pieces at most kMaxCylinderAspect diameters long.
constexpr double kMaxBoxAspect = 2.0;
constexpr double kMaxCylinderAspect = 2.0;

/// Convex boxes that fill a box of size_m (centred on the origin) except the holes:
/// the box is cut by a rectilinear grid into cells (no cell longer than kMaxBoxAspect
/// times the middle dimension), a square cell of half-width r + kHoleCellWall_m around
/// each hole is left out, the remaining solid cells are merged greedily into boxes (longest
/// axis first, up to the same length), and each hole cell gets a ring of `ring_segments` boxes
/// whose inner faces are the tangents of the hole circle (so the hole is a polygon whose
/// inscribed circle is the true hole) and which cover the cell up to its border. Ring
/// boxes may reach a little past their cell into the neighbouring solid boxes (overlap is
/// harmless for static geoms) but never outside the box or into another hole's cell.
/// Throws std::invalid_argument naming the hole when it is too close to a face or to
/// another hole for its ring.
std::vector<CollisionBox> drilledBoxCollision(const Eigen::Vector3d& size_m,
                                              const std::vector<models::BoxHole>& holes,
                                              int ring_segments = kHoleRingSegments);

/// Mass properties of a link from its shapes (box, cylinder, sphere analytic; meshes by
/// the divergence theorem) at a uniform density: mass_kg / total volume when the DB
/// gives the mass, else kDefaultDensity_kgm3. A link with a mass but no shapes is a
/// point-like mass (a 5 cm sphere's inertia); a link with neither has mass 0.
struct MassProperties {
  double mass_kg = 0.0;
  Eigen::Vector3d com_link_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_com_kgm2 = Eigen::Matrix3d::Zero();  ///< About the COM, link axes.
};
MassProperties linkMassProperties(const models::LinkSpec& link);

/// Volume [m^3], centroid and second moment of volume about the origin,
/// C = integral of p p^T dV [m^5], of a closed outward-oriented mesh.
struct VolumeMoments {
  double volume_m3 = 0.0;
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second_moment_m5 = Eigen::Matrix3d::Zero();
};
VolumeMoments meshVolumeMoments(const models::Mesh& mesh);

/// The MJCF text of the world. `gains` by joint name (missing joints get kp = 1, kv = 0,
/// effort 1e9: the first build, whose inertia sets the gains). Throws
/// std::invalid_argument when the DBs cannot be simulated (name clashes, a held bolt
/// without its tip frame, an F/T link the sensor cannot be placed on, holes whose rings
/// do not fit, unreadable meshes).
std::string buildMjcf(const models::RobotModel& robot, const models::Environment& environment,
                      const WorldOptions& options,
                      const std::map<std::string, ServoGains>& gains = {});

/// Servo gains from the joint-space inertia M_ii (armature included) at the initial
/// state: critically damped at the group's bandwidth; effort from the DB or the default.
ServoGains servoGains(const models::JointSpec& joint, double inertia_ii, bool platform_joint);

}  // namespace linework::sim::detail
