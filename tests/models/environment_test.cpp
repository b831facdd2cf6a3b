// Environment DB: world poses, updates from tracked poses, YAML round trip,
// validation errors (full text with file:line:column), describe(), the default scene
// and its generated tracker models.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>

#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>

#include "support/files.hpp"
#include "support/property.hpp"

namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

const std::string kScene = "models/scenes/pole_crossarm/environment.yaml";

fs::path tempDir() { return linework::testing::testTempDir(); }
using linework::testing::readText;
using linework::testing::writeText;

// Pose by hand from the DB's convention: R = Rz(yaw) Ry(pitch) Rx(roll), degrees.
Eigen::Isometry3d byHand(double x, double y, double z, double roll_deg = 0, double pitch_deg = 0,
                         double yaw_deg = 0) {
  const double k = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

void expectPoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol,
                    const std::string& what = "") {
  EXPECT_LE((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << what << "\ngot\n"
                                                                  << a.matrix() << "\nexpected\n"
                                                                  << b.matrix();
}

Eigen::Isometry3d randomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> t(-2.0, 2.0), u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  if (q.norm() < 1e-3) q = Eigen::Quaterniond::Identity();
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(t(rng), t(rng), t(rng));
  return T;
}

// A small DB with three nested levels and rotations everywhere.
const char* kNested = R"(format: linework-environment-db
version: 1
name: nested
objects:
  - name: Child
    parent: Base
    pose: {xyz: [0.1, -0.2, 0.3], rpy_deg: [10, -20, 30]}
  - name: Base
    pose: {xyz: [1, 2, 3], rpy_deg: [0, 0, 90]}
    mesh: {primitive: box, size_m: [0.2, 0.4, 0.2]}
  - name: GrandChild
    parent: Child
    pose: {xyz: [0, 0, 0.5], quat_wxyz: [0.7071067811865476, 0.7071067811865476, 0, 0]}
    features:
      - name: Hole_G
        type: hole
        pose: {xyz: [0.01, 0.02, 0.03], rpy_deg: [0, 90, 0]}
        diameter_m: 0.018
        depth_m: 0.05
      - name: Edge_G
        type: edge
        from_m: [0, 0, 0]
        to_m: [0, 0.3, 0.4]
)";

}  // namespace

// ---------------------------------------------------------------------------
// World poses.

TEST(EnvironmentPoses, NestedObjectsAndFeaturesComposeAsByHand) {
  const lm::Environment env = lm::Environment::parse(kNested, "nested.yaml");
  const Eigen::Isometry3d T_world_base = byHand(1, 2, 3, 0, 0, 90);
  const Eigen::Isometry3d T_base_child = byHand(0.1, -0.2, 0.3, 10, -20, 30);
  Eigen::Isometry3d T_child_grand = Eigen::Isometry3d::Identity();
  T_child_grand.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T_child_grand.translation() = Eigen::Vector3d(0, 0, 0.5);
  const Eigen::Isometry3d T_grand_hole = byHand(0.01, 0.02, 0.03, 0, 90, 0);

  expectPoseNear(env.worldPose("Base"), T_world_base, 1e-12, "Base");
  expectPoseNear(env.worldPose("Child"), T_world_base * T_base_child, 1e-12, "Child");
  const Eigen::Isometry3d T_world_grand = T_world_base * T_base_child * T_child_grand;
  expectPoseNear(env.worldPose("GrandChild"), T_world_grand, 1e-12, "GrandChild");
  expectPoseNear(env.worldPose("Hole_G"), T_world_grand * T_grand_hole, 1e-12, "Hole_G");
  expectPoseNear(env.worldPose("world"), Eigen::Isometry3d::Identity(), 0.0);

  // Hole axis = z of the hole frame: rpy (0, 90, 0) turns it onto the object's +x.
  EXPECT_LE((env.worldPose("Hole_G").linear().col(2) - T_world_grand.linear().col(0)).norm(),
            1e-12);
  // Edge: origin at from_m, x along the edge, length from the two ends.
  const lm::Feature* edge = env.findFeature("Edge_G");
  ASSERT_NE(edge, nullptr);
  EXPECT_NEAR(edge->length_m, 0.5, 1e-15);
  const Eigen::Vector3d to_world = env.worldPose("Edge_G") * Eigen::Vector3d(edge->length_m, 0, 0);
  EXPECT_LE((to_world - T_world_grand * Eigen::Vector3d(0, 0.3, 0.4)).norm(), 1e-12);
  // Relative poses between any two frames.
  expectPoseNear(env.relativePose("Base", "Hole_G"), T_base_child * T_child_grand * T_grand_hole,
                 1e-12, "T_base_hole");

  EXPECT_TRUE(env.hasFrame("Hole_G"));
  EXPECT_FALSE(env.hasFrame("Nope"));
  try {
    env.worldPose("Nope");
    FAIL() << "expected std::out_of_range";
  } catch (const std::out_of_range& e) {
    EXPECT_EQ(std::string(e.what()), "no object or feature 'Nope' in environment DB 'nested'");
  }
}

TEST(EnvironmentPoses, DefaultSceneHoleIsInFrontOfTheRobot) {
  const lm::Environment env = lm::Environment::load(kScene);
  // Composed by hand from the numbers in the file.
  const Eigen::Isometry3d T_world_pole = byHand(1.175, 0.84, -10.9);
  const Eigen::Isometry3d T_pole_arm = byHand(-0.1375, 0, 11.5);
  const Eigen::Isometry3d T_arm_hole = byHand(-0.0375, -0.84, 0, 0, 90, 0);
  const Eigen::Isometry3d T_world_hole = T_world_pole * T_pole_arm * T_arm_hole;
  expectPoseNear(env.worldPose("Hole_RoadSide_CrossArm"), T_world_hole, 1e-12);
  // 1 m in front of the arm base, 0.6 m up, axis along +x (the bolt's direction).
  EXPECT_LE((T_world_hole.translation() - Eigen::Vector3d(1.0, 0.0, 0.6)).norm(), 1e-12);
  EXPECT_LE((T_world_hole.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  expectPoseNear(env.T_world_robot_base(), Eigen::Isometry3d::Identity(), 0.0);
  // The crossarm's back face touches the pole (diameter 196.7 mm at that height).
  const double pole_radius = 0.5 * (0.190 + 0.5 / 75.0);
  EXPECT_NEAR(env.worldPose("Pole").translation().x() - pole_radius,
              env.worldPose("CrossArm").translation().x() + 0.0375, 0.002);
}

// ---------------------------------------------------------------------------
// Updates from tracked poses.

TEST(EnvironmentUpdate, TrackedObjectPoseMovesChildrenAlong) {
  auto rng = linework::testing::rng();
  const int n = linework::testing::trials(50);
  for (int trial = 0; trial < n; ++trial) {
    lm::Environment env = lm::Environment::load(kScene);
    const Eigen::Isometry3d T_arm_ins = env.relativePose("CrossArm", "Insulator_Pin_Middle");
    const Eigen::Isometry3d T_arm_hole = env.relativePose("CrossArm", "Hole_RoadSide_CrossArm");
    const Eigen::Isometry3d T_world_pole = env.worldPose("Pole");
    const Eigen::Isometry3d T_world_arm = randomPose(rng);  // what the tracker reports
    env.setWorldPose("CrossArm", T_world_arm);
    const std::string where =
        "trial " + std::to_string(trial) + " seed " + std::to_string(linework::testing::seed());
    expectPoseNear(env.worldPose("CrossArm"), T_world_arm, 1e-12, where);
    // Stored in its parent: T_pole_arm = inverse(T_world_pole) * T_world_arm.
    expectPoseNear(env.findObject("CrossArm")->T_parent_obj, T_world_pole.inverse() * T_world_arm,
                   1e-12, where);
    expectPoseNear(env.worldPose("Pole"), T_world_pole, 0.0, where);  // the parent stays
    expectPoseNear(env.worldPose("Insulator_Pin_Middle"), T_world_arm * T_arm_ins, 1e-12, where);
    expectPoseNear(env.worldPose("Hole_RoadSide_CrossArm"), T_world_arm * T_arm_hole, 1e-12, where);

    // A triangulated hole (Find/Hole): the feature moves within its object, here by up
    // to 5 mm and 5 degrees (a drilled hole must stay drillable).
    std::uniform_real_distribution<double> mm(-0.005, 0.005), deg(-5.0, 5.0);
    const Eigen::Isometry3d T_world_hole =
        env.worldPose("Hole_RoadSide_CrossArm") *
        byHand(mm(rng), mm(rng), mm(rng), deg(rng), deg(rng), deg(rng));
    env.setWorldPose("Hole_RoadSide_CrossArm", T_world_hole);
    expectPoseNear(env.worldPose("Hole_RoadSide_CrossArm"), T_world_hole, 1e-12, where);
    expectPoseNear(env.worldPose("CrossArm"), T_world_arm, 1e-12, where);
  }
  lm::Environment env = lm::Environment::load(kScene);
  // A hole moved 45 degrees off its axis could not be drilled: refused, DB unchanged.
  const Eigen::Isometry3d T_world_hole = env.worldPose("Hole_RoadSide_CrossArm");
  try {
    env.setWorldPose("Hole_RoadSide_CrossArm", T_world_hole * byHand(0, 0, 0, 45, 0, 0));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "update of 'Hole_RoadSide_CrossArm' refused: hole 'Hole_RoadSide_CrossArm' cannot be "
              "drilled through box 'CrossArm': its axis (z of its pose) [0.7071, -0.7071, "
              "0.0000] is more than 10 degrees from every box axis");
  }
  expectPoseNear(env.worldPose("Hole_RoadSide_CrossArm"), T_world_hole, 0.0);
  EXPECT_THROW(env.setWorldPose("Nope", Eigen::Isometry3d::Identity()), std::out_of_range);
  EXPECT_THROW(env.setWorldPose("world", Eigen::Isometry3d::Identity()), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Write-back.

TEST(EnvironmentFile, LoadWriteLoadRoundTripAfterUpdate) {
  const fs::path dir = tempDir();
  lm::Environment env = lm::Environment::load(kScene);
  env.setWorldPose("CrossArm", byHand(1.03, 0.85, 0.61, 0.5, -1.0, 2.0));
  // A measured hole, 1 mm and half a degree off where the moved crossarm has it.
  env.setWorldPose("Hole_RoadSide_CrossArm", env.worldPose("Hole_RoadSide_CrossArm") *
                                                 byHand(0.001, -0.0005, 0.0008, 0.3, -0.4, 0.2));
  const fs::path path = dir / "environment.yaml";
  env.save(path.string());
  const lm::Environment back = lm::Environment::load(path.string());

  EXPECT_EQ(back.name(), env.name());
  EXPECT_EQ(back.description(), env.description());
  ASSERT_EQ(back.objects().size(), env.objects().size());
  for (size_t i = 0; i < env.objects().size(); ++i) {
    const lm::Object& a = env.objects()[i];
    const lm::Object& b = back.objects()[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.parent, b.parent);
    expectPoseNear(b.T_parent_obj, a.T_parent_obj, 1e-12, a.name);
    expectPoseNear(back.worldPose(a.name), env.worldPose(a.name), 1e-11, a.name);
    EXPECT_EQ(a.shape.kind, b.shape.kind);
    EXPECT_EQ(a.shape.size_m, b.shape.size_m);
    EXPECT_EQ(a.shape.radius_m, b.shape.radius_m);
    EXPECT_EQ(a.shape.top_radius_m, b.shape.top_radius_m);
    EXPECT_EQ(a.shape.length_m, b.shape.length_m);
    EXPECT_EQ(a.shape.segments, b.shape.segments);
    EXPECT_EQ(a.shape.drill_holes, b.shape.drill_holes);
    EXPECT_EQ(fs::weakly_canonical(a.tracker_model), fs::weakly_canonical(b.tracker_model));
    EXPECT_EQ(a.colour_rgb, b.colour_rgb);
    EXPECT_EQ(a.note, b.note);
    ASSERT_EQ(a.features.size(), b.features.size());
    for (size_t k = 0; k < a.features.size(); ++k) {
      const lm::Feature& fa = a.features[k];
      const lm::Feature& fb = b.features[k];
      EXPECT_EQ(fa.name, fb.name);
      EXPECT_EQ(fa.type, fb.type);
      EXPECT_EQ(fa.diameter_m, fb.diameter_m);
      EXPECT_EQ(fa.depth_m, fb.depth_m);
      EXPECT_NEAR(fa.length_m, fb.length_m, 1e-15);
      EXPECT_EQ(fa.note, fb.note);
      expectPoseNear(back.worldPose(fa.name), env.worldPose(fa.name), 1e-11, fa.name);
    }
  }
  // Writing what was read gives the same text: the format is stable.
  EXPECT_EQ(back.toYaml(path.string()), readText(path));

  // Readable for a person: block style, one object per "- name:", poses on one line,
  // paths relative to the new file.
  const std::string text = readText(path);
  EXPECT_NE(text.find("\n  - name: CrossArm\n    parent: Pole\n    pose: {xyz: ["),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("        diameter_m: 0.018\n        depth_m: 0.075\n"), std::string::npos);
  EXPECT_NE(text.find("mesh: {primitive: box, size_m: [0.075, 1.8, 0.075], drill_holes: true, "
                      "segments: 32}"),
            std::string::npos);
  // Moved to another folder, the tracker path is rewritten (relative to the new file,
  // or absolute when the two share only the root) and still names the same file.
  const fs::path abs = fs::absolute("models/scenes/pole_crossarm/crossarm.cao").lexically_normal();
  const std::string key = "tracker_model: ";
  size_t found = std::string::npos;
  for (size_t pos = text.find(key); pos != std::string::npos; pos = text.find(key, pos + 1)) {
    const size_t end = text.find('\n', pos);
    const fs::path written = text.substr(pos + key.size(), end - pos - key.size());
    const fs::path resolved =
        (written.is_absolute() ? written : path.parent_path() / written).lexically_normal();
    if (resolved == abs) found = pos;
  }
  EXPECT_NE(found, std::string::npos) << "no tracker_model naming " << abs << " in\n" << text;
  // Saved beside the original, the paths stay as the person wrote them.
  EXPECT_NE(env.toYaml(kScene).find("tracker_model: crossarm.cao\n"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Validation: each error by its full text, with file:line:column.

class EnvironmentValidation : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tempDir();
    writeText(dir_ / "box.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  }
  // Loads `text` from a file and returns the error text ("no error" when it loads).
  std::string errorOf(const std::string& text) {
    const fs::path path = dir_ / "bad.yaml";
    writeText(path, text);
    try {
      lm::Environment::load(path.string());
    } catch (const lm::ParseError& e) {
      return e.what();
    }
    return "no error";
  }
  std::string file() const { return (dir_ / "bad.yaml").string(); }
  fs::path dir_;
};

const char* kHeader = "format: linework-environment-db\nversion: 1\nobjects:\n";

TEST_F(EnvironmentValidation, UnknownKeysAreRejected) {
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    color_rgb: [1, 0, 0]\n"),
            file() +
                ":5:5: unknown key 'color_rgb' in object 'A' (expected one of: name, parent, "
                "pose, mesh, tracker_model, colour_rgb, note, features)");
  EXPECT_EQ(errorOf(std::string("format: linework-environment-db\nversion: 1\nobject: []\n")),
            file() +
                ":3:1: unknown key 'object' in environment DB (expected one of: format, "
                "version, name, description, T_world_robot_base, objects)");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: H, type: hole, diameter: 0.018}\n"),
            file() +
                ":6:31: unknown key 'diameter' in feature 'H' (expected one of: name, type, "
                "pose, diameter_m, depth_m, note)");
  EXPECT_EQ(
      errorOf(std::string(kHeader) + "  - name: A\n    pose: {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n"),
      file() +
          ":5:28: unknown key 'rpy' in object 'A'.pose (expected one of: xyz, rpy_deg, "
          "quat_wxyz)");
}

TEST_F(EnvironmentValidation, NamesAreUnique) {
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n  - name: A\n"),
            file() + ":5:5: duplicate name 'A' (first defined at " + file() +
                ":4:5); object and feature names must be unique");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: A, type: point, pose: {}}\n"),
            file() + ":6:9: duplicate name 'A' (first defined at " + file() +
                ":4:5); object and feature names must be unique");
  EXPECT_EQ(
      errorOf(std::string(kHeader) + "  - name: Cross Arm\n"),
      file() + ":4:11: object name 'Cross Arm' may only use letters, digits, '_', '-' and '.'");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: world\n"),
            file() + ":4:11: 'world' is reserved for the world frame");
}

TEST_F(EnvironmentValidation, ParentsExistAndHaveNoCycles) {
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    parent: Nope\n"),
            file() + ":5:13: parent 'Nope' of object 'A' is not an object of this DB");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: P, type: point, pose: {}}\n"
                    "  - name: B\n    parent: P\n"),
            file() +
                ":8:13: parent 'P' of object 'B' is a feature of 'A'; a parent must be an "
                "object or world");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    parent: B\n  - name: B\n    parent: C\n  - name: C\n"
                    "    parent: A\n"),
            file() + ":5:13: parent cycle: A -> B -> C -> A");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    parent: A\n"),
            file() + ":5:13: parent cycle: A -> A");
}

TEST_F(EnvironmentValidation, DimensionsArePositive) {
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    mesh: {primitive: box, size_m: [0.1, 0, 0.1]}\n"),
            file() + ":5:36: object 'A'.mesh.size_m must be positive, got [0.1, 0, 0.1]");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    mesh: {primitive: cylinder, radius_m: -0.1, length_m: 1}\n"),
            file() + ":5:43: object 'A'.mesh.radius_m must be positive, got -0.1");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - name: H\n        type: hole\n"
                    "        pose: {}\n        diameter_m: 0\n        depth_m: 0.075\n"),
            file() + ":9:21: feature 'H'.diameter_m must be positive, got 0");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: H, type: hole, pose: {}, "
                    "diameter_m: 0.018}\n"),
            file() + ":6:9: missing key 'depth_m' in feature 'H'");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    mesh: {primitive: cylinder, radius_m: 0.1, length_m: 1, "
                    "segments: 2}\n"),
            file() + ":5:71: object 'A'.mesh.segments must be at least 3, got 2");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: E, type: edge, from_m: [0, 0, 0], "
                    "to_m: [0, 0, 0]}\n"),
            file() + ":6:56: feature 'E': to_m must differ from from_m");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    colour_rgb: [1, 2, 0]\n"),
            file() + ":5:17: object 'A'.colour_rgb values must be in [0, 1]");
}

TEST_F(EnvironmentValidation, ReferencedFilesExist) {
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {file: missing.obj}\n"),
            file() + ":5:18: object 'A'.mesh.file 'missing.obj' not found (looked for " +
                (dir_ / "missing.obj").string() + ")");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {file: box.ply}\n"),
            file() + ":5:18: object 'A'.mesh.file 'box.ply' must be one of: .obj, .stl, .cao");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {file: box.obj}\n"
                                           "    tracker_model: a.cao\n"),
            file() + ":6:20: object 'A'.tracker_model 'a.cao' not found (looked for " +
                (dir_ / "a.cao").string() + ")");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {file: box.obj}\n"), "no error");
}

TEST_F(EnvironmentValidation, HeaderShapeAndHoleErrors) {
  EXPECT_EQ(errorOf("format: something-else\nversion: 1\nobjects: []\n"),
            file() + ":1:9: format must be 'linework-environment-db', got 'something-else'");
  EXPECT_EQ(errorOf("format: linework-environment-db\nversion: 2\nobjects: []\n"),
            file() + ":2:10: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(errorOf("format: linework-environment-db\nversion: 1\n"),
            file() + ":1:1: missing key 'objects' in environment DB");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {primitive: sphere}\n"),
            file() + ":5:23: object 'A'.mesh.primitive 'sphere' is not one of: box, cylinder");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    mesh: {}\n"),
            file() + ":5:11: object 'A'.mesh needs exactly one of 'file' or 'primitive'");
  EXPECT_EQ(errorOf(std::string(kHeader) +
                    "  - name: A\n    features:\n      - {name: F, type: slot, pose: {}}\n"),
            file() + ":6:25: feature 'F'.type 'slot' is not one of: hole, point, edge");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: A\n    pose: {xyz: [0, 0]}\n"),
            file() + ":5:17: object 'A'.pose.xyz must be a list of 3 numbers");
  EXPECT_EQ(errorOf(std::string(kHeader) + "  - name: [A\n"),
            file() + ":5:1: YAML syntax: end of sequence flow not found");
  // A drilled hole must be a through-hole parallel to a box axis.
  const std::string box =
      std::string(kHeader) +
      "  - name: Arm\n"
      "    mesh: {primitive: box, size_m: [0.075, 1.8, 0.075], drill_holes: true}\n"
      "    features:\n";
  EXPECT_EQ(errorOf(box + "      - {name: H, type: hole, pose: {xyz: [-0.0375, 0, 0], rpy_deg: [0, "
                          "90, 0]}, diameter_m: 0.018, depth_m: 0.05}\n"),
            file() +
                ":7:9: hole 'H' cannot be drilled through box 'Arm': depth_m 0.05 must equal "
                "the box extent 0.075 m along x (a through-hole)");
  EXPECT_EQ(errorOf(box + "      - {name: H, type: hole, pose: {xyz: [-0.0375, 0, 0], rpy_deg: [0, "
                          "45, 0]}, diameter_m: 0.018, depth_m: 0.075}\n"),
            file() +
                ":7:9: hole 'H' cannot be drilled through box 'Arm': its axis (z of its pose) "
                "[0.7071, 0.0000, 0.7071] is more than 10 degrees from "
                "every box axis");
  EXPECT_EQ(errorOf(box + "      - {name: H, type: hole, pose: {xyz: [0, 0, 0], rpy_deg: [0, 90, "
                          "0]}, diameter_m: 0.018, depth_m: 0.075}\n"),
            file() +
                ":7:9: hole 'H' cannot be drilled through box 'Arm': its origin must be "
                "within 0.01 m of the entry face x = -0.0375 m, got x = 0 m");
  EXPECT_EQ(errorOf(box + "      - {name: H, type: hole, pose: {xyz: [-0.0375, 0.895, 0], rpy_deg: "
                          "[0, 90, 0]}, diameter_m: 0.018, depth_m: 0.075}\n"),
            file() +
                ":5:11: object 'Arm': cannot drill the holes: hole 'H' (diameter 0.018 m at "
                "0.895, 0) is too close to the face border: needs 0.0140625 m of material "
                "around its centre, has 0.005");
}

TEST(EnvironmentCode, FromObjectsValidatesToo) {
  lm::Object a;
  a.name = "A";
  a.parent = "B";
  try {
    lm::Environment::fromObjects({a});
    FAIL() << "expected ParseError";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "<input>: parent 'B' of object 'A' is not an object of this DB");
  }
  a.parent.clear();
  a.shape.kind = lm::ObjectShape::Kind::Box;
  a.shape.size_m = Eigen::Vector3d(1, 2, 3);
  const lm::Environment env = lm::Environment::fromObjects({a});
  EXPECT_NEAR(lm::signedVolume(env.mesh(env.objects()[0])), 6.0, 1e-12);
}

// ---------------------------------------------------------------------------
// describe().

TEST(EnvironmentDescribe, ListsObjectsAndFeaturesInMillimetres) {
  const lm::Environment env = lm::Environment::load(kScene);
  const std::string text = lm::describe(env);
  const std::vector<std::string> expected = {
      "Environment DB pole_crossarm (" + kScene + "): 6 objects, 12 features\n",
      "Robot base in world [0.0, 0.0, 0.0] mm, rpy [0.0, 0.0, 0.0] deg\n",
      "Pole (parent world): cone diameter 350.0 mm to 190.0 mm, length 12000.0 mm; tracker model "
      "pole.cao\n  world [1175.0, 840.0, -10900.0] mm, rpy [0.0, 0.0, 0.0] deg\n",
      "  CrossArm (parent Pole): box 75.0 x 1800.0 x 75.0 mm, 5 holes drilled; tracker model "
      "crossarm.cao\n    world [1037.5, 840.0, 600.0] mm, rpy [0.0, 0.0, 0.0] deg\n",
      "    hole Hole_RoadSide_CrossArm: world [1000.0, 0.0, 600.0] mm, axis [1.000, 0.000, 0.000], "
      "diameter 18.0 mm, depth 75.0 mm\n",
      "    hole Hole_Pin_Middle: world [1037.5, 1140.0, 637.5] mm, axis [0.000, 0.000, -1.000], "
      "diameter 18.0 mm, depth 75.0 mm\n",
      "    edge Edge_CrossArm_FrontTop: world [1000.0, -60.0, 637.5] mm to [1000.0, 1740.0, 637.5] "
      "mm, length 1800.0 mm\n",
      "    point Corner_CrossArm_RoadSide_FrontTop: world [1000.0, -60.0, 637.5] mm\n",
      "    Insulator_Pin_RoadSide (parent CrossArm): cylinder diameter 130.0 mm, length 180.0 mm; "
      "tracker model pin_insulator.cao\n",
      "      point Groove_Pin_RoadSide: world [1037.5, 90.0, 802.5] mm\n",
  };
  for (const auto& line : expected)
    EXPECT_NE(text.find(line), std::string::npos) << line << "\n" << text;
}

// ---------------------------------------------------------------------------
// The default scene's data.

TEST(DefaultScene, MeshesAreClosedAndTheCrossarmHasItsHoles) {
  const lm::Environment env = lm::Environment::load(kScene);
  for (const lm::Object& o : env.objects()) {
    const lm::Mesh m = env.mesh(o);
    EXPECT_TRUE(lm::isClosed(m)) << o.name;
    EXPECT_GT(lm::signedVolume(m), 0.0) << o.name;
  }
  const lm::Object* arm = env.findObject("CrossArm");
  ASSERT_NE(arm, nullptr);
  const auto holes = env.drilledHoles(*arm);
  ASSERT_EQ(holes.size(), 5u);
  EXPECT_EQ(holes[0].axis, 0);
  EXPECT_EQ(holes[0].centre_m, Eigen::Vector2d(-0.84, 0.0));
  EXPECT_EQ(holes[2].axis, 2);
  // Solid box minus five 32-gon prisms of 18 mm across the 75 mm section.
  const int n = 32;
  const double r = 0.009;
  const double prism = 0.5 * n * r * r * std::sin(2 * M_PI / n) * 0.075;
  EXPECT_NEAR(lm::signedVolume(env.mesh(*arm)), 0.075 * 1.8 * 0.075 - 5 * prism, 1e-15);
}

// The committed *.cao files are what generateTrackerModel makes of the primitives.
// LINEWORK_UPDATE_GOLDEN=1 rewrites them (creating missing ones first).
TEST(DefaultScene, TrackerModelsAreUpToDate) {
  const bool update = std::getenv("LINEWORK_UPDATE_GOLDEN") != nullptr;
  if (update) {
    const std::regex tracker("tracker_model: *([A-Za-z0-9_.-]+)");
    const std::string yaml = readText(kScene);
    for (std::sregex_iterator it(yaml.begin(), yaml.end(), tracker), end; it != end; ++it) {
      const fs::path p = fs::path(kScene).parent_path() / (*it)[1].str();
      if (!fs::exists(p)) writeText(p, "");
    }
  }
  const lm::Environment env = lm::Environment::load(kScene);
  std::set<std::string> written;
  for (const lm::Object& o : env.objects()) {
    if (o.tracker_model.empty()) continue;
    lm::CaoModel generated = env.generateTrackerModel(o);
    if (update) {
      if (written.insert(o.tracker_model).second) {
        generated.name = o.name +
                         " (generated from environment.yaml by "
                         "linework::models::Environment::generateTrackerModel)";
        lm::writeCao(o.tracker_model, generated);
      }
      continue;
    }
    const lm::CaoModel committed = lm::readCao(o.tracker_model);
    const std::string hint = o.tracker_model + " is stale for " + o.name +
                             ": run models_environment_test with LINEWORK_UPDATE_GOLDEN=1";
    EXPECT_EQ(committed.points_m, generated.points_m) << hint;
    ASSERT_EQ(committed.faces_from_points.size(), generated.faces_from_points.size()) << hint;
    for (size_t i = 0; i < generated.faces_from_points.size(); ++i) {
      EXPECT_EQ(committed.faces_from_points[i].indices, generated.faces_from_points[i].indices)
          << hint;
    }
    ASSERT_EQ(committed.cylinders.size(), generated.cylinders.size()) << hint;
    for (size_t i = 0; i < generated.cylinders.size(); ++i) {
      EXPECT_EQ(committed.cylinders[i].radius_m, generated.cylinders[i].radius_m) << hint;
      EXPECT_EQ(committed.cylinders[i].axis_a, generated.cylinders[i].axis_a) << hint;
      EXPECT_EQ(committed.cylinders[i].axis_b, generated.cylinders[i].axis_b) << hint;
    }
    ASSERT_EQ(committed.circles.size(), generated.circles.size()) << hint;
    for (size_t i = 0; i < generated.circles.size(); ++i) {
      EXPECT_EQ(committed.circles[i].radius_m, generated.circles[i].radius_m) << hint;
      EXPECT_EQ(committed.circles[i].centre, generated.circles[i].centre) << hint;
      EXPECT_EQ(committed.circles[i].name, generated.circles[i].name) << hint;
    }
    // trackerModel() reads the committed file.
    EXPECT_EQ(env.trackerModel(o).points_m, committed.points_m);
  }
  if (update) GTEST_SKIP() << "tracker models rewritten";
}
