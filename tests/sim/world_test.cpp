// The simulated world built from the DBs: MJCF generation and dump, the hole collision
// geometry, bolt insertion physics, the F/T sensor, determinism, the arm servos, and the
// ground truth against the models' kinematics. Tolerances are derived where they are
// used. Run from the source tree (models/ paths are relative to it).
//
// LINEWORK_DUMP_MJCF=<path> writes the default world's MJCF there (for MuJoCo's viewer:
// `simulate <path>`).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <support/insertion_rig.hpp>

#include <linework/models/kinematics.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/world.hpp>

#include "../../sim/src/mjcf_builder.hpp"  // the builder's geometry, tested without MuJoCo
#include "support/default_models.hpp"

namespace {

using namespace linework;
namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.81;

using linework::testing::lw6;
const models::Environment& scene() { return linework::testing::poleCrossarm(); }

/// Prints a measured figure (for the record; the assertions are separate).
void figure(const std::string& what) { std::printf("[ figure   ] %s\n", what.c_str()); }
std::string mm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4f mm", m * 1e3);
  return b;
}
std::string sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// Penetration bounds (mjcf_builder.hpp: contact time constant tau = 4 ms, critically
// damped). Struck at speed v, a critically damped contact penetrates at most
// v tau / e (x(t) = v t exp(-t / tau) peaks at t = tau): 0.147 mm at the rig's top speed
// of 0.1 m/s. Pressed statically, it sinks r = (1 - d) / d * a0 / k ~ 10 um at ~700 N
// (a0 = F / m_eff, m_eff ~ 57 kg on the rig's x axis).
constexpr double kMaxImpactPenetration_m = 0.15e-3;
constexpr double kMaxStaticPenetration_m = 0.02e-3;

double maxPenetration(const sim::World& w) {
  double p = 0;
  for (const auto& c : w.trueBoltContacts()) p = std::max(p, c.penetration_m);
  return p;
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return models::rotationDistance(a.linear(), b.linear());
}

models::RobotModel gantryRig(const linework::testing::RigOptions& o) {
  return linework::testing::gantryRig(lw6(), o);
}

/// The bolt tip in the frame of the default scene's road-side hole: z = depth past the
/// entry plane, (x, y) the lateral offset. Hole frame: z = world +x, y = world y.
Eigen::Vector3d tipInHole(const sim::World& w) {
  return models::inverse(w.trueWorldPose("Hole_RoadSide_CrossArm")) *
         w.trueWorldPose("bolt_tip").translation();
}

/// A point at `depth` along the hole axis and `lateral_y` to its side (world).
Eigen::Vector3d holePoint(double depth, double lateral_y) {
  return scene().worldPose("Hole_RoadSide_CrossArm") * Eigen::Vector3d(0, lateral_y, depth);
}

struct RunStats {
  double max_penetration_m = 0.0;
  double max_speed_mps = 0.0;
  int contact_steps = 0;
  bool finite = true;
};

/// Commands the rig's tip to `tip_target_world` and steps `steps` ms, recording the
/// deepest contact and the fastest the tip moved.
RunStats driveTip(sim::World& w, const models::RobotModel& rig,
                  const Eigen::Vector3d& tip_target_world, int steps) {
  const Eigen::Vector3d tip0 =
      models::Kinematics(rig).fk(Eigen::VectorXd::Zero(3), "bolt_tip").translation();
  Eigen::VectorXd q = tip_target_world - tip0;
  EXPECT_EQ(w.arm().commandPosition(q), models::DeviceStatus::kOk) << w.arm().lastError();
  RunStats s;
  Eigen::Vector3d prev = w.trueWorldPose("bolt_tip").translation();
  for (int i = 0; i < steps; ++i) {
    w.step();
    const auto contacts = w.trueBoltContacts();
    if (!contacts.empty()) ++s.contact_steps;
    for (const auto& c : contacts)
      s.max_penetration_m = std::max(s.max_penetration_m, c.penetration_m);
    const Eigen::Vector3d p = w.trueWorldPose("bolt_tip").translation();
    s.finite = s.finite && p.allFinite();
    s.max_speed_mps = std::max(s.max_speed_mps, (p - prev).norm() / 0.001);
    prev = p;
  }
  return s;
}

// ---------------------------------------------------------------------------------------

TEST(WorldOptions, Validate) {
  EXPECT_EQ(sim::WorldOptions{}.validate(), "");
  sim::WorldOptions o;
  o.timestep_s = 0.005;  // the 4 ms contact time constant needs two steps
  EXPECT_NE(o.validate().find("timestep_s"), std::string::npos);
  o = {};
  o.ft_noise_force_N = -1;
  EXPECT_NE(o.validate().find("noise"), std::string::npos);
  o = {};
  o.ft_bias[2] = NAN;
  EXPECT_NE(o.validate().find("ft_bias"), std::string::npos);
  EXPECT_THROW(sim::World::build(lw6(), scene(), o), std::invalid_argument);
}

TEST(World, DefaultWorldHasEveryFrameAndDumpsLoadableMjcf) {
  sim::World w = sim::World::build(lw6(), scene());
  const models::Kinematics kin(lw6());
  for (const std::string& f : kin.frameNames()) EXPECT_NO_THROW(w.trueWorldPose(f)) << f;
  for (const auto& o : scene().objects()) {
    EXPECT_NO_THROW(w.trueWorldPose(o.name)) << o.name;
    for (const auto& f : o.features) EXPECT_NO_THROW(w.trueWorldPose(f.name)) << f.name;
  }
  EXPECT_TRUE(w.trueWorldPose("world").isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_THROW(w.trueWorldPose("no_such_frame"), std::out_of_range);
  EXPECT_EQ(w.arm().dof(), 6);
  EXPECT_EQ(w.arm().jointNames(), lw6().armJointNames());
  EXPECT_EQ(w.platform().jointNames(), lw6().platformJointNames());

  // The MJCF names its sources and carries the generated pieces.
  const std::string& mjcf = w.mjcf();
  EXPECT_NE(mjcf.find("lw6_boom"), std::string::npos);
  EXPECT_NE(mjcf.find("servo:joint_3"), std::string::npos);
  EXPECT_NE(mjcf.find("CrossArm:collision:"), std::string::npos);
  EXPECT_NE(mjcf.find("bolt:collision:chamfer"), std::string::npos);

  // Dump to a file and let MuJoCo read it from disk: the same world comes back
  // (meshes are inline, devices from <custom>), pose for pose, bit for bit.
  const char* dump = std::getenv("LINEWORK_DUMP_MJCF");
  const fs::path path =
      dump ? fs::path(dump) : fs::temp_directory_path() / "linework_world_test.xml";
  w.writeMjcf(path.string());
  sim::World back = sim::World::fromMjcfFile(path.string());
  if (!dump) fs::remove(path);
  EXPECT_EQ(back.mjcf(), mjcf);
  EXPECT_EQ(back.arm().jointNames(), w.arm().jointNames());
  for (const std::string& f : kin.frameNames()) {
    EXPECT_TRUE(back.trueWorldPose(f).matrix() == w.trueWorldPose(f).matrix()) << f;
  }
  models::Wrench a, b;
  ASSERT_EQ(w.forceTorque().read(a), models::DeviceStatus::kOk);
  ASSERT_EQ(back.forceTorque().read(b), models::DeviceStatus::kOk);
  EXPECT_EQ(a.force_N, b.force_N);

  EXPECT_THROW(sim::World::fromMjcf("<mujoco><worldbody><bad"), std::invalid_argument);
  EXPECT_THROW(sim::World::fromMjcfFile("/nonexistent/world.xml"), std::invalid_argument);
}

TEST(World, PlainMjcfSceneHasNoDevices) {
  sim::World w = sim::World::fromMjcf(
      "<mujoco><worldbody><body name='box' pos='0 0 1'><geom type='box' size='.1 .1 .1'/>"
      "<site name='corner' pos='.1 .1 .1'/></body></worldbody></mujoco>");
  EXPECT_EQ(w.arm().dof(), 0);
  models::Wrench f;
  EXPECT_EQ(w.forceTorque().read(f), models::DeviceStatus::kFault);
  EXPECT_NE(w.forceTorque().lastError().find("no F/T sensor"), std::string::npos);
  EXPECT_TRUE(w.trueWorldPose("corner").translation().isApprox(Eigen::Vector3d(.1, .1, 1.1)));
  EXPECT_EQ(w.trueBoltContactWrench().force_N, Eigen::Vector3d::Zero());
}

// ---------------------------------------------------------------------------------------
// Hole rings: geometry of the builder's decomposition (no simulator).

TEST(HoleRings, CrossArmBoxesLeaveEveryHoleOpenAndFillTheRest) {
  const models::Object& arm = *scene().findObject("CrossArm");
  const std::vector<models::BoxHole> holes = scene().drilledHoles(arm);
  ASSERT_EQ(holes.size(), 5u);
  const auto boxes = sim::detail::drilledBoxCollision(arm.shape.size_m, holes);
  const Eigen::Vector3d half = 0.5 * arm.shape.size_m;
  auto inside = [&](const Eigen::Vector3d& p) {
    for (const auto& b : boxes) {
      const Eigen::Vector3d local = models::inverse(b.T_obj_box) * p;
      if ((local.cwiseAbs().array() < b.half_size_m.array()).all()) return true;
    }
    return false;
  };
  // Every box stays inside the crossarm.
  for (const auto& b : boxes) {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner =
          b.T_obj_box * Eigen::Vector3d(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1)
                            .cwiseProduct(b.half_size_m);
      EXPECT_TRUE((corner.cwiseAbs().array() <= half.array() + 1e-12).all());
    }
  }
  // Samples on a 1 mm-spaced grid in the (u, v) plane around each hole, at three depths:
  // inside the true circle (r < 9 mm) nothing collides (the ring's inscribed circle is
  // the hole); beyond the polygon's corners (r > 9 mm / cos(pi/16) = 9.18 mm) inside the
  // crossarm everything is solid.
  const double r_corner = 0.009 / std::cos(M_PI / sim::detail::kHoleRingSegments);
  for (const auto& h : holes) {
    const int u = h.axis == 0 ? 1 : 0, v = h.axis == 2 ? 1 : 2;
    const double r = 0.5 * h.diameter_m;
    for (double a : {-0.9, 0.0, 0.9}) {
      for (int i = -25; i <= 25; ++i) {
        for (int j = -25; j <= 25; ++j) {
          Eigen::Vector3d p;
          p[h.axis] = a * half[h.axis];
          p[u] = h.centre_m[0] + 0.001 * i + 0.0002;  // off the grid planes
          p[v] = h.centre_m[1] + 0.001 * j + 0.0003;
          const double rho = std::hypot(p[u] - h.centre_m[0], p[v] - h.centre_m[1]);
          if (rho < r - 1e-9) {
            EXPECT_FALSE(inside(p)) << h.name << " rho " << rho;
          } else if (rho > r_corner + 1e-9 && (p.cwiseAbs().array() < half.array()).all()) {
            EXPECT_TRUE(inside(p)) << h.name << " rho " << rho << " at " << p.transpose();
          }
        }
      }
    }
  }
  // And far from any hole the crossarm is solid.
  for (double y : {-0.6, 0.0, 0.5}) EXPECT_TRUE(inside(Eigen::Vector3d(0.01, y, -0.02)));
}

TEST(HoleRings, RefusesHolesTooCloseToAFace) {
  // An 18 mm hole whose centre is 10 mm from a face has a 1 mm wall: no room for a ring.
  std::vector<models::BoxHole> holes = {{0, Eigen::Vector2d(0.0, 0.0275), 0.018, "Hole_Edge"}};
  try {
    sim::detail::drilledBoxCollision(Eigen::Vector3d(0.075, 0.3, 0.075), holes);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Hole_Edge"), std::string::npos) << e.what();
  }
}

TEST(MassProperties, BoxAndMeshMatchTheFormulas) {
  // A 0.1 x 0.2 x 0.3 box of 6 kg: I = m/12 (b^2 + c^2, a^2 + c^2, a^2 + b^2).
  models::LinkSpec box{"b", {}, Eigen::Vector4d::Ones(), 6.0};
  models::LinkShape s;
  s.box_size_m = Eigen::Vector3d(0.1, 0.2, 0.3);
  s.T_link_shape.translation() = Eigen::Vector3d(0.5, 0, 0);
  box.shapes.push_back(s);
  const auto mp = sim::detail::linkMassProperties(box);
  EXPECT_NEAR(mp.mass_kg, 6.0, 1e-12);
  EXPECT_TRUE(mp.com_link_m.isApprox(Eigen::Vector3d(0.5, 0, 0), 1e-12));
  EXPECT_TRUE(mp.inertia_com_kgm2.isApprox(
      Eigen::Vector3d(0.5 * (0.04 + 0.09), 0.5 * (0.01 + 0.09), 0.5 * (0.01 + 0.04))
          .asDiagonal()
          .toDenseMatrix(),
      1e-9));
  // The same box as a mesh gives the same moments.
  const auto vm = sim::detail::meshVolumeMoments(models::makeBox(s.box_size_m));
  EXPECT_NEAR(vm.volume_m3, 0.006, 1e-15);
  EXPECT_NEAR(vm.second_moment_m5(0, 0), 0.006 * 0.01 / 12, 1e-15);
}

// ---------------------------------------------------------------------------------------
// Bolt insertion in the default scene's hole (the gantry rig).

// (a) 0.5 mm lateral offset, half the 1 mm radial clearance (16 mm shank, 18 mm hole):
// the bolt goes in. Commanded 15 mm past the entry plane; the rig's servo tracks a
// position to ~um without contact, so the tip must be at 15 mm within 0.1 mm. The walls
// are not touched at all (0.5 mm < 1 mm clearance); the penetration bounds above hold
// anyway.
TEST(Insertion, HalfMillimetreOffsetEnters) {
  const double offset = 0.0005;
  const auto rig = gantryRig({holePoint(-0.010, offset)});
  sim::World w = sim::World::build(rig, scene());
  const RunStats s = driveTip(w, rig, holePoint(0.015, offset), 800);
  const Eigen::Vector3d tip = tipInHole(w);
  figure("0.5 mm offset: depth " + mm(tip.z()) + ", lateral " + mm(tip.y()) + ", contact steps " +
         std::to_string(s.contact_steps) + ", max penetration " + mm(s.max_penetration_m));
  EXPECT_NEAR(tip.z(), 0.015, 1e-4) << "depth past the entry plane";
  EXPECT_NEAR(tip.y(), offset, 1e-4);
  EXPECT_LE(s.max_penetration_m, kMaxImpactPenetration_m);
  EXPECT_LE(maxPenetration(w), kMaxStaticPenetration_m);
  EXPECT_TRUE(s.finite);
  EXPECT_LE(s.max_speed_mps, 0.1 * 1.05);  // the servo's velocity limit, no explosion
}

// (b) 2 mm offset: the 45 deg chamfer (from 8 mm radius down to 6.5 mm at the tip face)
// meets the hole's rim (9 mm): first contact when the chamfer radius is 9 - 2 = 7 mm, 0.5
// mm behind the tip face. With a stiff lateral axis the bolt stops there, and the contact
// force on the bolt pushes it back (-axial) and towards the hole axis (-y): on a 45 deg
// face without friction |F_lateral| = |F_axial|; static friction mu = 0.3 can tilt the
// force within the cone, |F_lat| / |F_ax| in [(1 - mu)/(1 + mu), (1 + mu)/(1 - mu)] =
// [0.54, 1.86].
TEST(Insertion, ChamferOnTheRimPushesTowardsTheAxis) {
  const double offset = 0.002;
  const auto rig = gantryRig({holePoint(-0.010, offset)});
  sim::World w = sim::World::build(rig, scene());
  // Command 1 mm further than the first contact (the servo then presses ~200 N).
  const RunStats s = driveTip(w, rig, holePoint(0.0015, offset), 600);
  const models::Wrench f = w.trueBoltContactWrench();
  const Eigen::Matrix3d R_world_hole = w.trueWorldPose("Hole_RoadSide_CrossArm").linear();
  const Eigen::Vector3d f_hole = R_world_hole.transpose() * f.force_N;
  EXPECT_LT(f_hole.z(), -10.0) << "the rim pushes the bolt back";
  EXPECT_LT(f_hole.y(), 0.0) << "the rim pushes the bolt towards the hole axis";
  const double ratio = -f_hole.y() / -f_hole.z();
  figure("2 mm offset, stiff: contact force on the bolt (hole frame) " +
         std::to_string(f_hole.x()) + ", " + std::to_string(f_hole.y()) + ", " +
         std::to_string(f_hole.z()) + " N, |F_lat|/|F_ax| " + std::to_string(ratio) + ", tip " +
         mm(tipInHole(w).y()) + " lateral, " + mm(tipInHole(w).z()) + " deep, max penetration " +
         mm(s.max_penetration_m));
  EXPECT_GT(ratio, 0.5);
  EXPECT_LT(ratio, 1.9);
  EXPECT_LT(std::abs(f_hole.x()), 0.05 * std::abs(f_hole.z()));  // symmetric about the offset
  // The wrist F/T sensor sees the same contact: at rest the tool is in equilibrium, so
  // what it applies to the sensor is its weight plus the contact force (hardware.hpp:
  // a push back towards the arm adds a force pointing from the tool to the arm).
  models::Wrench ft;
  ASSERT_EQ(w.forceTorque().read(ft), models::DeviceStatus::kOk);
  const Eigen::Matrix3d R_world_sensor = w.trueWorldPose("ft_frame").linear();
  const Eigen::Vector3d expected =
      R_world_sensor.transpose() * (f.force_N + 1.333 * Eigen::Vector3d(0, 0, -kG));
  EXPECT_LE((ft.force_N - expected).norm(), 0.01 * f.force_N.norm())
      << ft.force_N.transpose() << " vs " << expected.transpose();
  // The stiff y servo still yields to the lateral push (~0.5 mm at ~100 N): the bolt
  // stops where the chamfer meets the rim at its actual offset y, depth = (r_hole - y) -
  // r_tip_face, within the contact penetration (0.1 mm).
  const Eigen::Vector3d tip = tipInHole(w);
  EXPECT_LT(tip.y(), offset);
  EXPECT_GT(tip.y(), 0.001) << "not in the hole";
  EXPECT_NEAR(tip.z(), (0.009 - tip.y()) - 0.0065, 1e-4)
      << "stopped where the chamfer meets the rim";
  EXPECT_LE(s.max_penetration_m, kMaxImpactPenetration_m);
  EXPECT_LE(maxPenetration(w), kMaxStaticPenetration_m);
  EXPECT_TRUE(s.finite);
}

// (b') The same with a compliant lateral axis (its drive limited to 2 N): the chamfer's
// lateral push exceeds it, the bolt slides towards the axis and enters; it ends with the
// shank against the far wall, which the y servo (target still 2 mm off) pushes it onto:
// lateral offset = the 1 mm radial clearance (to the contact penetration, < 0.1 mm).
TEST(Insertion, CompliantBoltIsCentredByTheChamferAndEnters) {
  const double offset = 0.002;
  const auto rig = gantryRig({holePoint(-0.010, offset), 2.0});
  sim::World w = sim::World::build(rig, scene());
  const RunStats s = driveTip(w, rig, holePoint(0.015, offset), 1500);
  const Eigen::Vector3d tip = tipInHole(w);
  figure("2 mm offset, 2 N lateral drive: depth " + mm(tip.z()) + ", lateral " + mm(tip.y()) +
         ", max penetration " + mm(s.max_penetration_m));
  EXPECT_GT(tip.z(), 0.010) << "entered";
  EXPECT_NEAR(tip.y(), 0.001, 1e-4) << "shank on the wall: offset = radial clearance";
  EXPECT_LE(s.max_penetration_m, kMaxImpactPenetration_m);
  EXPECT_LE(maxPenetration(w), kMaxStaticPenetration_m);
  EXPECT_TRUE(s.finite);
}

// (b'') 3 mm offset lands the flat tip face (13 mm across) on the crossarm's face at the
// rim: 3 + 6.5 = 9.5 mm > 9 mm, so the chamfer never reaches the edge. The contact
// normal is axial: no centring force, only friction against the 2 N lateral drive; the
// bolt does not enter. (The chamfer catches offsets between the 1 mm clearance and
// 9 - 6.5 = 2.5 mm.)
TEST(Insertion, ThreeMillimetreOffsetLandsTheTipFaceOnTheFace) {
  const double offset = 0.003;
  const auto rig = gantryRig({holePoint(-0.010, offset), 2.0});
  sim::World w = sim::World::build(rig, scene());
  const RunStats s = driveTip(w, rig, holePoint(0.003, offset), 800);
  const Eigen::Matrix3d R_world_hole = w.trueWorldPose("Hole_RoadSide_CrossArm").linear();
  const Eigen::Vector3d f_hole = R_world_hole.transpose() * w.trueBoltContactWrench().force_N;
  const Eigen::Vector3d tip = tipInHole(w);
  figure("3 mm offset: depth " + mm(tip.z()) + ", lateral " + mm(tip.y()) + ", force (hole) " +
         std::to_string(f_hole.y()) + " lateral, " + std::to_string(f_hole.z()) +
         " axial N, max penetration " + mm(s.max_penetration_m));
  EXPECT_LT(tip.z(), 1e-4) << "stays at the entry plane";
  EXPECT_NEAR(tip.y(), offset, 1e-4) << "not pushed towards the axis";
  EXPECT_LT(f_hole.z(), -100.0);
  EXPECT_LE(std::abs(f_hole.y()), 0.3 * std::abs(f_hole.z()) + 0.1) << "friction only";
  for (const auto& c : w.trueBoltContacts()) {
    EXPECT_GT((R_world_hole.transpose() * c.normal_world).z(), -1.0 - 1e-9);
    EXPECT_LT((R_world_hole.transpose() * c.normal_world).z(), -0.99) << "axial normal";
  }
  EXPECT_LE(s.max_penetration_m, kMaxImpactPenetration_m);
  EXPECT_LE(maxPenetration(w), kMaxStaticPenetration_m);
}

// Away from the holes the crossarm is solid: pushed 3 mm into the face (~650 N from the
// stiff servo), the tip stays at the face within the 0.1 mm penetration bound, without
// tunnelling or blowing up.
TEST(Insertion, SolidFaceStopsTheBolt) {
  const double offset = 0.030;
  const auto rig = gantryRig({holePoint(-0.010, offset)});
  sim::World w = sim::World::build(rig, scene());
  const RunStats s = driveTip(w, rig, holePoint(0.003, offset), 800);
  figure("solid face: depth " + mm(tipInHole(w).z()) + ", force " +
         std::to_string(w.trueBoltContactWrench().force_N.x()) + " N, max penetration " +
         mm(s.max_penetration_m) + ", max tip speed " + std::to_string(s.max_speed_mps) + " m/s");
  EXPECT_LT(tipInHole(w).z(), 1e-4);
  EXPECT_GT(tipInHole(w).z(), -1e-4);
  EXPECT_GT(s.contact_steps, 100);
  EXPECT_LE(s.max_penetration_m, kMaxImpactPenetration_m);
  EXPECT_LE(maxPenetration(w), kMaxStaticPenetration_m);
  EXPECT_TRUE(s.finite);
  const Eigen::Vector3d f = w.trueBoltContactWrench().force_N;
  EXPECT_LT(f.x(), -100.0) << "the face pushes the bolt back along -x";
}

// The default robot itself: lw6_boom's arm pushes the bolt into the scene's hole along
// its axis with a 0.5 mm lateral offset, the joint targets from a damped Newton IK on
// models::Kinematics every 1 ms along a straight tool path at 20 mm/s. The 10 Hz joint
// loops lag the path by 2 v / omega = 0.6 mm along it; laterally the path is straight
// to the IK's 1e-12, so the bolt passes the 1 mm clearance without touching.
Eigen::VectorXd tipIk(const models::Kinematics& kin, Eigen::VectorXd q,
                      const Eigen::Isometry3d& T_base_goal) {
  for (int it = 0; it < 30; ++it) {
    const Eigen::Isometry3d T = kin.fk(q, "bolt_tip");
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = T_base_goal.translation() - T.translation();
    e.tail<3>() = models::toRotationVector(T_base_goal.linear() * T.linear().transpose());
    if (e.norm() < 1e-13) break;
    q += kin.jacobian(q, "bolt_tip").colPivHouseholderQr().solve(e);
  }
  return q;
}

TEST(Insertion, DefaultArmInsertsTheBoltAlongTheHoleAxis) {
  const models::RobotModel& robot = lw6();
  const models::Kinematics kin(robot);
  sim::World w = sim::World::build(robot, scene());
  models::ArmState s, p;
  w.arm().read(s);
  w.platform().read(p);
  const Eigen::Isometry3d T_world_base = kin.worldBase(p.position);
  const Eigen::Isometry3d T_base_tip0 = kin.fk(s.position, "bolt_tip");
  const double offset = 0.0005;
  const Eigen::Vector3d approach = models::inverse(T_world_base) * holePoint(-0.010, offset);
  const Eigen::Vector3d inside = models::inverse(T_world_base) * holePoint(0.015, offset);
  const double speed = 0.02;
  Eigen::VectorXd q_cmd = s.position;
  double max_penetration = 0;
  auto follow = [&](const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    const int n = int(std::ceil((to - from).norm() / speed / 0.001));
    for (int i = 1; i <= n; ++i) {
      Eigen::Isometry3d goal = T_base_tip0;  // the bolt stays along +x
      goal.translation() = from + (to - from) * double(i) / n;
      q_cmd = tipIk(kin, q_cmd, goal);
      ASSERT_EQ(w.arm().commandPosition(q_cmd), models::DeviceStatus::kOk) << w.arm().lastError();
      w.step();
      for (const auto& c : w.trueBoltContacts())
        max_penetration = std::max(max_penetration, c.penetration_m);
    }
  };
  follow(T_base_tip0.translation(), approach);
  follow(approach, inside);
  w.step(500);
  const Eigen::Vector3d tip = tipInHole(w);
  figure("lw6_boom arm, 0.5 mm offset: depth " + mm(tip.z()) + ", lateral " + mm(tip.y()) + ", " +
         mm(tip.x()) + ", max penetration " + mm(max_penetration));
  EXPECT_NEAR(tip.z(), 0.015, 1e-4);
  EXPECT_NEAR(tip.y(), offset, 1e-4);
  EXPECT_NEAR(tip.x(), 0.0, 1e-4);
  EXPECT_LE(max_penetration, kMaxImpactPenetration_m);
}

// ---------------------------------------------------------------------------------------
// (c) F/T at rest: the weight of everything distal of the sensor, m g in the sensor frame.

double distalMass(const models::RobotModel& r, const std::string& link) {
  double m = 0;
  for (const auto* j : r.allJoints()) {
    if (j->parent_link != link) continue;
    m += r.findLink(j->child_link)->mass_kg.value_or(0.0) + distalMass(r, j->child_link);
  }
  return m;
}

TEST(ForceTorque, AtRestReadsTheToolWeight) {
  const models::RobotModel& robot = lw6();
  sim::World w = sim::World::build(robot, scene());
  const double m_tool = distalMass(robot, robot.ft->link);  // gripper 1.2 + bolt 0.133
  EXPECT_NEAR(m_tool, 1.333, 1e-12);
  for (int steps : {0, 500}) {
    w.step(steps);
    models::Wrench f;
    ASSERT_EQ(w.forceTorque().read(f), models::DeviceStatus::kOk);
    const Eigen::Matrix3d R_world_sensor = w.trueWorldPose(robot.ft->frame).linear();
    const Eigen::Vector3d weight =
        m_tool * (R_world_sensor.transpose() * Eigen::Vector3d(0, 0, -kG));
    figure("F/T at rest t = " + std::to_string(w.time_s()) +
           " s: |F - m g| / |m g| = " + sci((f.force_N - weight).norm() / weight.norm()));
    EXPECT_LE((f.force_N - weight).norm(), 0.01 * weight.norm())
        << "t = " << w.time_s() << ": " << f.force_N.transpose() << " vs " << weight.transpose();
    // Torque of the weight about the sensor origin: c x F, the tool's centre of mass c on
    // the sensor's z axis (gripper and bolt are symmetric about it) at the mass-weighted
    // mean of the gripper's boxes and the bolt's centroid.
    const auto& gripper = *robot.findLink("gripper");
    double v = 0, vz = 0;
    for (const auto& s : gripper.shapes) {
      v += s.box_size_m.prod();
      vz += s.box_size_m.prod() * s.T_link_shape.translation().z();
    }
    const auto bolt_mesh =
        models::importMeshes(robot.findLink("bolt")->shapes[0].mesh_path, {1.0, true})[0];
    const double bolt_z = sim::detail::meshVolumeMoments(bolt_mesh).centroid_m.z();
    const double T_sensor_gripper_z = 0.0;  // ft_frame is the gripper's mounting face
    const double c_z =
        T_sensor_gripper_z +
        (1.2 * vz / v +
         0.133 * (robot.findJoint("bolt_grasp")->T_parent_joint.translation().z() + bolt_z)) /
            m_tool;
    const Eigen::Vector3d torque = Eigen::Vector3d(0, 0, c_z).cross(weight);
    EXPECT_LE((f.torque_Nm - torque).norm(), 0.01 * torque.norm())
        << f.torque_Nm.transpose() << " vs " << torque.transpose();
  }
}

TEST(ForceTorque, BiasAndSeededNoise) {
  sim::WorldOptions o;
  o.ft_bias << 1, -2, 3, 0.1, -0.2, 0.3;
  o.ft_noise_force_N = 0.5;
  o.ft_noise_torque_Nm = 0.02;
  o.seed = 42;
  sim::World clean = sim::World::build(lw6(), scene());
  sim::World noisy = sim::World::build(lw6(), scene(), o);
  models::Wrench truth;
  ASSERT_EQ(clean.forceTorque().read(truth), models::DeviceStatus::kOk);
  // n reads of the same state: the mean is truth + bias within 5 sigma / sqrt(n), the
  // sample standard deviation within 10% (its relative standard error is 1/sqrt(2n) =
  // 1.1% for n = 4000).
  const int n = 4000;
  Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero(), sum2 = sum;
  for (int i = 0; i < n; ++i) {
    models::Wrench f;
    ASSERT_EQ(noisy.forceTorque().read(f), models::DeviceStatus::kOk);
    Eigen::Matrix<double, 6, 1> e;
    e << f.force_N - truth.force_N, f.torque_Nm - truth.torque_Nm;
    e -= o.ft_bias;
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  for (int k = 0; k < 6; ++k) {
    const double sigma = k < 3 ? o.ft_noise_force_N : o.ft_noise_torque_Nm;
    const double mean = sum[k] / n;
    const double sd = std::sqrt(sum2[k] / n - mean * mean);
    EXPECT_LT(std::abs(mean), 5 * sigma / std::sqrt(n)) << k;
    EXPECT_NEAR(sd, sigma, 0.1 * sigma) << k;
  }
}

// ---------------------------------------------------------------------------------------
// (d) Same seed, same commands: bitwise identical trajectories.

struct Trace {
  std::vector<double> q;
  std::vector<double> ft;
};

Trace runScript(sim::World& w) {
  Trace t;
  models::ArmState s;
  w.arm().read(s);
  Eigen::VectorXd target = s.position;
  for (int k = 0; k < 3; ++k) {
    target[0] += 5 * kDeg;
    target[2] -= 3 * kDeg;
    target[5] += 20 * kDeg;
    EXPECT_EQ(w.arm().commandPosition(target), models::DeviceStatus::kOk);
    for (int i = 0; i < 10; ++i) {
      w.step(40);
      models::ArmState a, p;
      w.arm().read(a);
      w.platform().read(p);
      t.q.insert(t.q.end(), a.position.data(), a.position.data() + a.position.size());
      t.q.insert(t.q.end(), a.velocity.data(), a.velocity.data() + a.velocity.size());
      t.q.insert(t.q.end(), p.position.data(), p.position.data() + p.position.size());
      models::Wrench f;
      w.forceTorque().read(f);
      t.ft.insert(t.ft.end(), f.force_N.data(), f.force_N.data() + 3);
    }
  }
  return t;
}

bool bitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(World, SameSeedGivesBitwiseIdenticalTrajectories) {
  sim::WorldOptions o;
  o.ft_noise_force_N = 0.3;
  o.seed = 7;
  sim::World a = sim::World::build(lw6(), scene(), o);
  sim::World b = sim::World::build(lw6(), scene(), o);
  const Trace ta = runScript(a), tb = runScript(b);
  EXPECT_TRUE(bitwiseEqual(ta.q, tb.q));
  EXPECT_TRUE(bitwiseEqual(ta.ft, tb.ft));
  // reset() replays the same run.
  a.reset();
  EXPECT_EQ(a.time_s(), 0.0);
  const Trace ta2 = runScript(a);
  EXPECT_TRUE(bitwiseEqual(ta.q, ta2.q));
  EXPECT_TRUE(bitwiseEqual(ta.ft, ta2.ft));
  // Another seed: the same physics (noise does not feed back), other F/T noise.
  o.seed = 8;
  sim::World c = sim::World::build(lw6(), scene(), o);
  const Trace tc = runScript(c);
  EXPECT_TRUE(bitwiseEqual(ta.q, tc.q));
  EXPECT_FALSE(bitwiseEqual(ta.ft, tc.ft));
}

// ---------------------------------------------------------------------------------------
// (e) The arm servos.

TEST(Arm, TracksATargetWithinTheVelocityLimits) {
  const models::RobotModel& robot = lw6();
  sim::World w = sim::World::build(robot, scene());
  models::ArmState s;
  ASSERT_EQ(w.arm().read(s), models::DeviceStatus::kOk);
  const Eigen::VectorXd q0 = s.position;
  Eigen::VectorXd delta(6);
  delta << -10, -10, -8, 20, -10, 30;  // away from the crossarm and insulators
  const Eigen::VectorXd target = q0 + delta * kDeg;
  ASSERT_EQ(w.arm().commandPosition(target), models::DeviceStatus::kOk) << w.arm().lastError();
  std::vector<double> vmax(6);
  for (int i = 0; i < 6; ++i) vmax[i] = robot.findJoint(robot.armJointNames()[i])->velocity_limit;
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(6);
  for (int k = 0; k < 1000; ++k) {
    w.step();
    w.arm().read(s);
    peak = peak.cwiseMax(s.velocity.cwiseAbs());
    ASSERT_TRUE(w.trueBoltContacts().empty()) << "the test motion must stay clear";
  }
  // The rate-limited reference reaches the target within max |delta| / v = 67 ms
  // (joint_6: 30 deg at 450 deg/s). The critically damped loops then settle as
  // (1 + w t) e^(-w t); the slowest is the platform's 5 Hz (w = 31 /s), which the arm's
  // reaction disturbs by ~0.2 mm: after the remaining ~0.9 s that is 29 e^-29 ~ 1e-11 of
  // it. The gravity feed-forward is exact at rest, so nothing else remains: 1e-6 rad is
  // a wide bound (measured ~1e-9).
  figure("arm tracking after 1 s: max |q - target| = " +
         sci((s.position - target).cwiseAbs().maxCoeff()) + " rad, peak |dq|/v_max = " +
         sci((peak.array() / Eigen::Map<Eigen::ArrayXd>(vmax.data(), 6)).maxCoeff()));
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(s.position[i], target[i], 1e-6) << robot.armJointNames()[i];
    // Velocity within the limit: the closed loop omega^2 / (s + omega)^2 following a
    // ramp of slope v_max does not overshoot in velocity; 2% allows the coupling
    // between joints.
    EXPECT_LE(peak[i], 1.02 * vmax[i]) << robot.armJointNames()[i];
    EXPECT_GT(peak[i], 0.5 * vmax[i]) << robot.armJointNames()[i] << " moved at its limit";
  }
  // The platform is back at its DB state (same settling argument).
  models::ArmState p;
  w.platform().read(p);
  const models::Kinematics kin(robot);
  EXPECT_LT((p.position - kin.platformPositions(robot.state)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Arm, RefusesBadCommandsWithReasons) {
  sim::World w = sim::World::build(lw6(), scene());
  models::ArmState s;
  w.arm().read(s);
  const Eigen::VectorXd good = s.position;

  EXPECT_EQ(w.arm().commandPosition(Eigen::VectorXd::Zero(5)), models::DeviceStatus::kInvalidInput);
  EXPECT_NE(w.arm().lastError().find("expected 6 joint targets"), std::string::npos)
      << w.arm().lastError();
  EXPECT_NE(w.arm().lastError().find("got 5"), std::string::npos);

  Eigen::VectorXd q = good;
  q[1] = NAN;
  EXPECT_EQ(w.arm().commandPosition(q), models::DeviceStatus::kInvalidInput);
  EXPECT_NE(w.arm().lastError().find("joint_2: target is not finite"), std::string::npos)
      << w.arm().lastError();

  q = good;
  q[2] = 70 * kDeg;  // joint_3: -60 .. 65 deg
  EXPECT_EQ(w.arm().commandPosition(q), models::DeviceStatus::kInvalidInput);
  EXPECT_NE(w.arm().lastError().find("joint_3: target 70 deg"), std::string::npos)
      << w.arm().lastError();
  EXPECT_NE(w.arm().lastError().find("above the upper limit 65 deg"), std::string::npos)
      << w.arm().lastError();

  q = good;
  q[1] = -101 * kDeg;  // joint_2: -100 .. 110 deg
  EXPECT_EQ(w.arm().commandPosition(q), models::DeviceStatus::kInvalidInput);
  EXPECT_NE(w.arm().lastError().find("below the lower limit -100 deg"), std::string::npos)
      << w.arm().lastError();

  // Refused commands change nothing: the arm holds its state.
  w.step(200);
  models::ArmState after;
  w.arm().read(after);
  EXPECT_LT((after.position - good).cwiseAbs().maxCoeff(), 1e-6);
  // A good command clears the error.
  EXPECT_EQ(w.arm().commandPosition(good), models::DeviceStatus::kOk);
  EXPECT_EQ(w.arm().lastError(), "");
}

// ---------------------------------------------------------------------------------------
// (f) Ground truth against the models.

TEST(World, TruePosesEqualTheModels) {
  const models::RobotModel& robot = lw6();
  sim::World w = sim::World::build(robot, scene());
  const models::Kinematics kin(robot);
  // Move the arm somewhere else first, so that the comparison is not only at the DB state.
  models::ArmState s;
  w.arm().read(s);
  Eigen::VectorXd target = s.position;
  target << 20 * kDeg, 30 * kDeg, 10 * kDeg, -40 * kDeg, 50 * kDeg, 60 * kDeg;
  ASSERT_EQ(w.arm().commandPosition(target), models::DeviceStatus::kOk);
  for (int phase = 0; phase < 2; ++phase) {
    models::ArmState a, p;
    w.arm().read(a);
    w.platform().read(p);
    // Both sides compose the same double-precision transforms (MuJoCo from the 17-digit
    // MJCF text, KDL from the DB): they agree to a few ulp per joint, ~1e-15 m over 15
    // frames at ~10 m from the origin; 1e-9 leaves room for either's conventions.
    double worst_m = 0, worst_rad = 0;
    for (const std::string& f : kin.frameNames()) {
      const Eigen::Isometry3d T_model = kin.fkWorld(p.position, a.position, f);
      const Eigen::Isometry3d T_sim = w.trueWorldPose(f);
      worst_m = std::max(worst_m, (T_model.translation() - T_sim.translation()).norm());
      worst_rad = std::max(worst_rad, rotationError(T_model, T_sim));
      EXPECT_LT((T_model.translation() - T_sim.translation()).norm(), 1e-9) << f;
      EXPECT_LT(rotationError(T_model, T_sim), 1e-9) << f;
    }
    figure("FK vs simulation, worst over frames: " + sci(worst_m) + " m, " + sci(worst_rad) +
           " rad");
    w.step(400);  // phase 1: mid-motion
  }
  for (const auto& o : scene().objects()) {
    std::vector<std::string> names = {o.name};
    for (const auto& f : o.features) names.push_back(f.name);
    for (const auto& n : names) {
      const Eigen::Isometry3d T_env = scene().worldPose(n), T_sim = w.trueWorldPose(n);
      EXPECT_LT((T_env.translation() - T_sim.translation()).norm(), 1e-12) << n;
      EXPECT_LT(rotationError(T_env, T_sim), 1e-12) << n;
    }
  }
}

// The hole the renderer draws (and the collision ring) is the hole of the truth queries,
// also when the crossarm and the hole are perturbed, as in `linework run`. Find measures
// the drawn hole, and every true figure of MoveVF / MoveFC uses World::trueWorldPose(hole).
// A camera on the TRUE hole axis, d = 0.12 m before the entry, looks along the axis
// (z into the material). Through the 75 mm bore it sees the background in the disc where
// the exit circle (radius r at d + depth) lies inside the entry circle. Both circles are
// centred on the drawn bore's axis, so the see-through disc (r f / (d + depth) = 69 px) is
// centred on the principal point exactly when the drawn bore is on the site's axis. It is
// taken from the depth image without MSAA, so that depth is sampled at pixel centres.
// The bore is a regular 32-gon, which is symmetric about the axis, and the pixel set of a
// centred disc is symmetric, so the expected offset is 0 up to edge pixels: < 0.05 px.
// Tolerance 0.5 px = 65 um at the exit, 0.023 px at Find's 1.57 m. The drawn bore
// follows the box axis (Environment::drilledHoles); a site that kept the perturbed hole's
// 0.4 deg tilt (the bug this catches) is 0.5 mm off at the exit: measured 2.2-4.1 px
// here for these seeds.
TEST(World, DrilledHoleIsDrawnOnTheTrueHoleAxisOfAPerturbedWorld) {
  const std::string hole = "Hole_RoadSide_CrossArm";
  const sim::PerturbationSpec spec = sim::PerturbationSpec::load("sim/perturbations/default.yaml");
  for (const std::uint64_t seed : {85ull, 1ull, 7ull}) {
    const sim::Perturbation p = sim::drawPerturbation(spec, seed, lw6(), scene());
    const sim::World w =
        sim::World::build(sim::perturbRobot(lw6(), p), sim::perturbEnvironment(scene(), p));
    const Eigen::Isometry3d T_world_hole = w.trueWorldPose(hole);
    const models::Feature* f = scene().findFeature(hole);
    ASSERT_NE(f, nullptr);
    const double d_m = 0.12, f_px = 1500.0;
    const int n = 256;
    const double c = 0.5 * (n - 1);
    Eigen::Isometry3d T_world_cam = T_world_hole;
    T_world_cam.translation() = T_world_hole * Eigen::Vector3d(0, 0, -d_m);
    sim::RendererOptions ro;
    ro.max_width_px = ro.max_height_px = n;
    ro.znear_m = 0.01;
    // The depth is read where the colour is resolved: without MSAA, at the pixel centre
    // (with 4x MSAA the depth image is that of sample 0, measured here 0.39 px off).
    ro.multisamples = 0;
    ro.zfar_m = 50.0;
    sim::Renderer renderer(w, ro);
    models::Image rgb;
    models::DepthImage depth;
    ASSERT_EQ(renderer.renderPinhole(w, models::PinholeCamera(n, n, f_px, f_px, c, c), T_world_cam,
                                     rgb, &depth),
              sim::RenderStatus::kOk)
        << renderer.lastError();
    // See-through pixels: depth beyond the exit face (the crossarm's far side).
    const double far_m = d_m + f->depth_m + 0.01;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double count = 0;
    for (int v = 0; v < n; ++v)
      for (int u = 0; u < n; ++u)
        if (const float z = depth.depth_m[std::size_t(v) * n + u]; z == 0.0f || z > far_m) {
          sum += Eigen::Vector2d(u, v);
          count += 1;
        }
    ASSERT_GT(count, 0.0);
    const Eigen::Vector2d centroid = sum / count;
    const double r_exit_px = 0.5 * f->diameter_m * f_px / (d_m + f->depth_m);
    figure("seed " + std::to_string(seed) + ": see-through disc " + sci(count) + " px (expected " +
           sci(M_PI * r_exit_px * r_exit_px) + "), centroid offset " +
           sci((centroid - Eigen::Vector2d(c, c)).norm()) + " px (" + sci(centroid.x() - c) + ", " +
           sci(centroid.y() - c) + ")");
    EXPECT_NEAR(count, M_PI * r_exit_px * r_exit_px, 0.1 * M_PI * r_exit_px * r_exit_px);
    EXPECT_LT((centroid - Eigen::Vector2d(c, c)).norm(), 0.5) << "seed " << seed;
  }
}

}  // namespace
