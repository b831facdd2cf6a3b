// Inverse kinematics (servo/ik.hpp) on the lw6_boom arm (ABB IRB 2400 class).
//
// Ground truth is synthetic and seeded: q drawn uniformly within the Robot DB's limits,
// T = Kinematics::fk(q) (KDL, independent of the IK's own chain), then IK, then FK of the
// answer through KDL again. Tolerances:
//  - numerical: the solver stops when its own error is within the options' tolerances
//    (1e-5 m, 1e-4 rad); its chain agrees with KDL to ~1e-15 (same transforms composed
//    in another order), so the KDL check uses the tolerances plus 1e-9.
//  - analytic: the closed form is exact up to rounding: a few hundred flops on numbers
//    of order 1 m give ~1e-15 m; 1e-9 m / 1e-9 rad leaves six orders of margin and is
//    what the solver itself checks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/ik.hpp>

#include "support/property.hpp"

namespace linework::servo {
namespace {

using ::testing::HasSubstr;
using Vector6d = AnalyticIk::Vector6d;

const char* const kRobot = "models/robots/lw6_boom/robot.yaml";

const models::Kinematics& lw6() {
  static const models::Kinematics kin(models::loadRobot(kRobot));
  return kin;
}

Eigen::VectorXd randomQ(const models::Kinematics& kin, std::mt19937_64& rng) {
  Eigen::VectorXd q(kin.armDof());
  for (int i = 0; i < q.size(); ++i) {
    const models::JointSpec* j = kin.model().findJoint(kin.armJointNames()[static_cast<size_t>(i)]);
    q[i] = testing::uniform(rng, j->position_lower, j->position_upper);
  }
  return q;
}

void expectWithinLimits(const models::Kinematics& kin, const Eigen::VectorXd& q,
                        const std::string& what) {
  for (int i = 0; i < q.size(); ++i) {
    const models::JointSpec* j = kin.model().findJoint(kin.armJointNames()[static_cast<size_t>(i)]);
    EXPECT_GE(q[i], j->position_lower) << what << " joint " << i;
    EXPECT_LE(q[i], j->position_upper) << what << " joint " << i;
  }
}

double positionError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}
double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

/// Largest |a_i - b_i| with revolute angles compared modulo 2 pi.
double angleDistance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double d = 0.0;
  for (int i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(std::remainder(a[i] - b[i], 2 * M_PI)));
  return d;
}

TEST(IkChain, OwnForwardKinematicsMatchesKdl) {
  const auto& kin = lw6();
  auto rng = testing::rng();
  for (const std::string frame : {"tool", "flange", "bolt_tip", "link_6", "ft_frame"}) {
    const IkSolver solver(kin, frame);
    for (int t = 0; t < 20; ++t) {
      const Eigen::VectorXd q = randomQ(kin, rng);
      // Same transforms, another order of products: rounding only (~1e-15).
      EXPECT_LT((solver.fk(q).matrix() - kin.fk(q, frame).matrix()).cwiseAbs().maxCoeff(), 1e-12)
          << frame << testing::replay();
    }
  }
}

TEST(IkSolver, FkOfIkMatchesRandomTargets) {
  const auto& kin = lw6();
  auto rng = testing::rng();
  const int n = testing::trials(300);
  // No test fails on wall time: a budget of 10 s (never reached) and the restart count
  // (1000, far more than needed: ~2 on average) bound the work instead.
  IkOptions o;
  o.time_budget_s = 10.0;
  o.max_restarts = 1000;
  for (const std::string frame : {"tool", "bolt_tip"}) {
    const IkSolver solver(kin, frame, o);
    EXPECT_EQ(solver.frame(), frame);
    int solved = 0;
    for (int t = 0; t < n; ++t) {
      const Eigen::VectorXd q = randomQ(kin, rng), seed = randomQ(kin, rng);
      const Eigen::Isometry3d T = kin.fk(q, frame);
      Eigen::VectorXd q_ik;
      const IkSummary s = solver.solve(T, seed, q_ik);
      // Every target is reachable by construction.
      if (!s.solved()) {
        ADD_FAILURE() << "trial " << t << ": " << s.report() << testing::replay();
        continue;
      }
      ++solved;
      const Eigen::Isometry3d T_ik = kin.fk(q_ik, frame);
      EXPECT_LE(positionError(T, T_ik), 1e-5 + 1e-9) << s.report();
      EXPECT_LE(rotationError(T, T_ik), 1e-4 + 1e-9) << s.report();
      EXPECT_NEAR(s.position_error_m, positionError(T, T_ik), 1e-9);
      expectWithinLimits(kin, q_ik, "trial " + std::to_string(t));
    }
    EXPECT_EQ(solved, n) << frame;
  }
}

TEST(IkSolver, SeededAtTheAnswerConvergesAtOnce) {
  const auto& kin = lw6();
  const IkSolver solver(kin);
  auto rng = testing::rng();
  const Eigen::VectorXd q = randomQ(kin, rng);
  Eigen::VectorXd q_ik;
  const IkSummary s = solver.solve(kin.fk(q, "tool"), q, q_ik);
  ASSERT_TRUE(s.solved()) << s.report();
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.restarts, 0);
  EXPECT_LT((q_ik - q).norm(), 1e-12);
  EXPECT_THAT(s.report(), HasSubstr("solved: 0 iterations, 0 restarts"));
}

TEST(IkSolver, DeterministicForTheSameInput) {
  const auto& kin = lw6();
  IkOptions o;
  o.time_budget_s = 10.0;  // the restart count, not the clock, ends a solve
  const IkSolver solver(kin, "tool", o);
  auto rng = testing::rng();
  for (int t = 0; t < 10; ++t) {
    const Eigen::Isometry3d T = kin.fk(randomQ(kin, rng), "tool");
    const Eigen::VectorXd seed = randomQ(kin, rng);
    Eigen::VectorXd a, b;
    const IkSummary sa = solver.solve(T, seed, a), sb = solver.solve(T, seed, b);
    EXPECT_EQ(sa.iterations, sb.iterations);
    EXPECT_EQ(sa.restarts, sb.restarts);
    EXPECT_EQ(a, b);
  }
}

TEST(IkSolver, FarTargetIsUnreachable) {
  const auto& kin = lw6();
  const IkSolver solver(kin);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 10.0, 0.0, 1.0;  // the arm reaches ~1.9 m
  Eigen::VectorXd q_out;
  const IkSummary s = solver.solve(T, Eigen::VectorXd::Zero(6), q_out);
  EXPECT_EQ(s.status, IkStatus::kUnreachable);
  EXPECT_THAT(s.report(), HasSubstr("unreachable (target beyond the arm's reach)"));
  EXPECT_GT(s.position_error_m, 8.0);
  EXPECT_EQ(q_out.size(), 6);
}

TEST(IkSolver, WithinReachBoundButOutsideWorkspaceFailsWithinBudget) {
  const auto& kin = lw6();
  IkOptions o;
  o.time_budget_s = 0.002;
  const IkSolver solver(kin, "tool", o);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 0.0, 0.0, -1.2;  // below the base, inside the crude reach bound
  Eigen::VectorXd q_out;
  const IkSummary s = solver.solve(T, Eigen::VectorXd::Zero(6), q_out);
  EXPECT_EQ(s.status, IkStatus::kTimeout) << s.report();
  EXPECT_THAT(s.report(), HasSubstr("timeout (no solution within the time budget)"));
  expectWithinLimits(kin, q_out, "best attempt");

  o.max_restarts = 3;
  o.time_budget_s = 10.0;
  const IkSolver few(kin, "tool", o);
  const IkSummary s3 = few.solve(T, Eigen::VectorXd::Zero(6), q_out);
  EXPECT_EQ(s3.status, IkStatus::kUnreachable) << s3.report();
  EXPECT_EQ(s3.restarts, 3);
  EXPECT_THAT(s3.report(), HasSubstr("no solution within the joint limits in any attempt"));
}

TEST(IkSolver, InvalidInputIsReported) {
  const auto& kin = lw6();
  const IkSolver solver(kin);
  Eigen::VectorXd q_out;
  const IkSummary s = solver.solve(Eigen::Isometry3d::Identity(), Eigen::VectorXd::Zero(5), q_out);
  EXPECT_EQ(s.status, IkStatus::kInvalidInput);
  EXPECT_THAT(s.report(), HasSubstr("q_seed of the wrong size or not finite"));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = std::nan("");
  EXPECT_EQ(solver.solve(T, Eigen::VectorXd::Zero(6), q_out).status, IkStatus::kInvalidInput);
}

TEST(IkOptions, InvalidValuesAreNamed) {
  std::string why;
  EXPECT_TRUE(IkOptions{}.isValid(&why));
  EXPECT_EQ(why, "");
  IkOptions o;
  o.position_tolerance_m = 0.0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("IkOptions: position_tolerance_m must be > 0"));
  o = {};
  o.rotation_tolerance_rad = -1.0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("rotation_tolerance_rad must be > 0"));
  o = {};
  o.time_budget_s = 0.0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("time_budget_s must be > 0"));
  o = {};
  o.max_restarts = -1;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("max_restarts must be >= 0, got -1"));
  o = {};
  o.max_iterations_per_attempt = 0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("max_iterations_per_attempt must be >= 1"));
  try {
    IkSolver(lw6(), "tool", o);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("IkSolver: IkOptions: max_iterations_per_attempt"));
  }
}

TEST(IkSolver, BadFramesAreRefused) {
  const auto& kin = lw6();
  try {
    IkSolver(kin, "nope");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("IkSolver: unknown frame 'nope' (known: "));
  }
  try {
    IkSolver(kin, "stereo_left");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("frame 'stereo_left' is not moved by the last arm joint "
                                    "'joint_6'"));
  }
  try {
    AnalyticIk::create(kin, "link_3");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("AnalyticIk: frame 'link_3' is not moved"));
  }
}

// --- analytic -------------------------------------------------------------------------

AnalyticIk lw6Analytic(const std::string& frame = "tool") {
  std::string why;
  auto ik = AnalyticIk::create(lw6(), frame, &why);
  if (!ik) throw std::runtime_error(why);
  return *ik;
}

TEST(AnalyticIk, AcceptsTheIrb2400Structure) {
  std::string why = "x";
  const auto ik = AnalyticIk::create(lw6(), "", &why);
  ASSERT_TRUE(ik.has_value()) << why;
  EXPECT_EQ(why, "");
  EXPECT_EQ(ik->frame(), "tool");
  // Robot DB: shoulder 0.1 m ahead, 0.615 m up; upper arm 0.705 m; forearm
  // hypot(0.755, 0.135) = 0.76697 m; no lateral offset.
  EXPECT_THAT(ik->describe(),
              HasSubstr("lateral offset b 0.0000 m, shoulder (r 0.1000, z 0.6150)"));
  EXPECT_THAT(ik->describe(),
              HasSubstr("upper arm 0.7050 m, forearm (elbow -> wrist centre) 0.7670 m"));
}

TEST(AnalyticIk, EverySolutionIsWithinLimitsAndFkValid) {
  const auto& kin = lw6();
  auto rng = testing::rng();
  const int n = testing::trials(500);
  for (const std::string frame : {"tool", "flange"}) {
    const AnalyticIk ik = lw6Analytic(frame);
    int total = 0;
    for (int t = 0; t < n; ++t) {
      const Eigen::VectorXd q = randomQ(kin, rng);
      const Eigen::Isometry3d T = kin.fk(q, frame);
      std::array<Vector6d, 8> sol;
      const int k = ik.solveAll(T, sol);
      ASSERT_GE(k, 1) << "trial " << t << testing::replay();
      ASSERT_LE(k, 8);
      total += k;
      bool has_original = false;
      for (int i = 0; i < k; ++i) {
        const Eigen::VectorXd qi = sol[static_cast<size_t>(i)];
        expectWithinLimits(kin, qi, "solution " + std::to_string(i));
        const Eigen::Isometry3d Ti = kin.fk(qi, frame);
        EXPECT_LT(positionError(T, Ti), 1e-9) << "trial " << t << " solution " << i;
        EXPECT_LT(rotationError(T, Ti), 1e-9) << "trial " << t << " solution " << i;
        has_original = has_original || angleDistance(qi, q) < 1e-7;
        for (int j = 0; j < i; ++j) {
          EXPECT_GT(
              (sol[static_cast<size_t>(j)] - sol[static_cast<size_t>(i)]).cwiseAbs().maxCoeff(),
              1e-9)
              << "duplicate";
        }
      }
      // The closed form finds every solution, so the one we started from is among them
      // (up to 2 pi copies of joints 4 and 6).
      EXPECT_TRUE(has_original) << "trial " << t << testing::replay();
    }
    // The IRB 2400's limits keep only part of the 8 branches; at least the original.
    EXPECT_GE(total, n);
  }
}

TEST(AnalyticIk, NearestReturnsTheOriginalWhenSeededNearIt) {
  const auto& kin = lw6();
  const AnalyticIk ik = lw6Analytic();
  auto rng = testing::rng();
  const int n = testing::trials(500);
  for (int t = 0; t < n; ++t) {
    const Eigen::VectorXd q = randomQ(kin, rng);
    if (std::abs(std::sin(q[4])) < 1e-2) continue;  // wrist singular: q4, q6 not unique
    Eigen::VectorXd q_present = q;
    for (int i = 0; i < 6; ++i) q_present[i] += testing::uniform(rng, -1e-3, 1e-3);
    Eigen::VectorXd q_ik;
    const IkSummary s = ik.solveNearest(kin.fk(q, "tool"), q_present, q_ik);
    ASSERT_TRUE(s.solved()) << s.report();
    // Exact copies of the original: the other branches are at least ~0.1 rad away.
    EXPECT_LT((q_ik - q).cwiseAbs().maxCoeff(), 1e-8)
        << "trial " << t << " " << s.report() << testing::replay();
    EXPECT_LT(s.position_error_m, 1e-9);
    EXPECT_GE(s.solutions, 1);
  }
}

TEST(AnalyticIk, NearestPicksThe2PiCopyOfTheWristNearThePresent) {
  const auto& kin = lw6();
  const AnalyticIk ik = lw6Analytic();
  Eigen::VectorXd q(6);
  q << 0.2, 0.3, 0.4, 0.5, -0.8, 0.3;
  const Eigen::Isometry3d T = kin.fk(q, "tool");
  for (const double shift : {-2 * M_PI, 2 * M_PI}) {
    Eigen::VectorXd q_present = q, q_ik;
    q_present[5] += shift;  // joint_6 has +-400 deg: both copies are within limits
    ASSERT_TRUE(ik.solveNearest(T, q_present, q_ik).solved());
    EXPECT_NEAR(q_ik[5], q[5] + shift, 1e-9);
    EXPECT_LT((q_ik.head<5>() - q.head<5>()).norm(), 1e-9);
  }
}

TEST(AnalyticIk, WristSingularityKeepsThePresentJoint4) {
  const auto& kin = lw6();
  const AnalyticIk ik = lw6Analytic();
  Eigen::VectorXd q(6);
  q << 0.1, 0.2, 0.3, 0.7, 0.0, -0.4;  // q5 = 0: axes 4 and 6 aligned, only q4 + q6 matters
  const Eigen::Isometry3d T = kin.fk(q, "tool");
  std::array<Vector6d, 8> sol;
  const int k = ik.solveAll(T, sol);
  ASSERT_GE(k, 1);
  bool found = false;
  for (int i = 0; i < k; ++i) {
    EXPECT_LT(positionError(T, kin.fk(Eigen::VectorXd(sol[static_cast<size_t>(i)]), "tool")), 1e-9);
    if (std::abs(sol[static_cast<size_t>(i)][4]) < 1e-9) {
      found = true;
      EXPECT_NEAR(sol[static_cast<size_t>(i)][3], 0.0, 1e-12);  // solveAll: q4 at 0
      EXPECT_NEAR(sol[static_cast<size_t>(i)][5], 0.3, 1e-9);   // q6 = q4 + q6 of q
    }
  }
  EXPECT_TRUE(found);
  Eigen::VectorXd q_present = q, q_ik;
  q_present[3] = 0.5;
  const IkSummary s = ik.solveNearest(T, q_present, q_ik);
  ASSERT_TRUE(s.solved()) << s.report();
  EXPECT_NEAR(q_ik[3], 0.5, 1e-12);
  EXPECT_NEAR(q_ik[5], 0.7 - 0.4 - 0.5, 1e-9);
  EXPECT_LT(positionError(T, kin.fk(q_ik, "tool")), 1e-9);
}

TEST(AnalyticIk, NearTheWristSingularityTheSolutionsStayExact) {
  // sin q5 tiny: q4 alone is ill-conditioned (error ~ 1e-16 / sin q5), but q6 is fitted to
  // the rest of the rotation, so FK of every solution still matches to rounding.
  const auto& kin = lw6();
  const AnalyticIk ik = lw6Analytic();
  for (const double q5 : {1e-11, 1e-9, 1e-7, 1e-5, -1e-8}) {
    Eigen::VectorXd q(6);
    q << -0.3, 0.4, 0.2, 1.1, q5, 0.6;
    const Eigen::Isometry3d T = kin.fk(q, "tool");
    std::array<Vector6d, 8> sol;
    const int k = ik.solveAll(T, sol);
    ASSERT_GE(k, 1) << "q5 " << q5;
    for (int i = 0; i < k; ++i) {
      const Eigen::Isometry3d Ti = kin.fk(Eigen::VectorXd(sol[static_cast<size_t>(i)]), "tool");
      EXPECT_LT(positionError(T, Ti), 1e-9) << "q5 " << q5;
      EXPECT_LT(rotationError(T, Ti), 1e-9) << "q5 " << q5;
    }
    Eigen::VectorXd q_ik;
    const IkSummary s = ik.solveNearest(T, q, q_ik);
    ASSERT_TRUE(s.solved()) << s.report();
    // Near the singularity only q4 + q6 is well determined; it and q1..q3 match.
    EXPECT_LT((q_ik.head<3>() - q.head<3>()).norm(), 1e-9) << "q5 " << q5;
    EXPECT_NEAR(q_ik[3] + q_ik[5], q[3] + q[5], 1e-9) << "q5 " << q5;
  }
}

TEST(AnalyticIk, FarTargetIsUnreachable) {
  const AnalyticIk ik = lw6Analytic();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 10.0, 0.0, 1.0;
  Eigen::VectorXd q_out;
  const IkSummary s = ik.solveNearest(T, Eigen::VectorXd::Zero(6), q_out);
  EXPECT_EQ(s.status, IkStatus::kUnreachable);
  EXPECT_EQ(s.solutions, 0);
  EXPECT_THAT(s.report(),
              HasSubstr("unreachable (wrist centre out of reach of the shoulder and elbow)"));
  EXPECT_EQ(q_out, Eigen::VectorXd::Zero(6));
  std::array<Vector6d, 8> sol;
  EXPECT_EQ(ik.solveAll(T, sol), 0);
}

TEST(AnalyticIk, SolutionsOnlyOutsideTheLimits) {
  models::RobotModel m = lw6().model();
  for (models::JointSpec& j : m.arm.joints) {
    j.position_lower = -0.1;
    j.position_upper = 0.1;
  }
  m.state = {};
  const models::Kinematics kin(m);
  const auto ik = AnalyticIk::create(kin);
  ASSERT_TRUE(ik.has_value());
  Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.5), q_out;
  const IkSummary s = ik->solveNearest(kin.fk(q, "tool"), Eigen::VectorXd::Zero(6), q_out);
  EXPECT_EQ(s.status, IkStatus::kOutsideLimits);
  EXPECT_THAT(s.report(),
              HasSubstr("outside joint limits (every solution is outside the joint limits)"));
  EXPECT_EQ(q_out, Eigen::VectorXd::Zero(6));
}

TEST(AnalyticIk, RefusesAnArmWithoutASphericalWrist) {
  models::RobotModel m = lw6().model();
  m.arm.joints[5].T_parent_joint.translation().y() = 0.05;  // axis 6 off the wrist centre
  const models::Kinematics kin(m);
  std::string why;
  EXPECT_FALSE(AnalyticIk::create(kin, "tool", &why).has_value());
  EXPECT_THAT(why, HasSubstr("AnalyticIk: robot 'lw6_boom': axis 6 misses the wrist centre by "
                             "0.05 m: no spherical wrist"));

  // The combined entry point falls back to the numerical solver.
  IkOptions o;
  o.time_budget_s = 10.0;
  const ArmIk arm(kin, "tool", o);
  EXPECT_FALSE(arm.hasAnalytic());
  EXPECT_THAT(arm.whyNotAnalytic(), HasSubstr("no spherical wrist"));
  auto rng = testing::rng();
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd q = randomQ(kin, rng);
    const Eigen::Isometry3d T = kin.fk(q, "tool");
    Eigen::VectorXd q_ik;
    const IkSummary s = arm.solve(T, Eigen::VectorXd::Zero(6), q_ik);
    ASSERT_TRUE(s.solved()) << s.report();
    EXPECT_LE(positionError(T, kin.fk(q_ik, "tool")), 1e-5 + 1e-9);
  }

  models::RobotModel m2 = lw6().model();
  m2.arm.joints[2].axis = Eigen::Vector3d::UnitX();  // joint 3 not parallel to joint 2
  EXPECT_FALSE(AnalyticIk::create(models::Kinematics(m2), "tool", &why).has_value());
  EXPECT_THAT(why, HasSubstr("axis 3 not parallel to axis 2"));
}

TEST(ArmIk, UsesTheAnalyticSolverForTheLw6) {
  const auto& kin = lw6();
  const ArmIk arm(kin);
  ASSERT_TRUE(arm.hasAnalytic()) << arm.whyNotAnalytic();
  auto rng = testing::rng();
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd q = randomQ(kin, rng);
    const Eigen::Isometry3d T = kin.fk(q, "tool");
    Eigen::VectorXd q_ik;
    const IkSummary s = arm.solve(T, randomQ(kin, rng), q_ik);
    ASSERT_TRUE(s.solved()) << s.report();
    EXPECT_EQ(s.iterations, 0);
    EXPECT_LT(positionError(T, kin.fk(q_ik, "tool")), 1e-9);
  }
}

}  // namespace
}  // namespace linework::servo
