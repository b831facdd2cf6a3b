// Cartesian MoveP trajectory (servo/cartesian_trajectory.hpp): straight line + slerp under one
// time law, limits, the paper's Table II mapping and the position table. Seeded random poses
// (LINEWORK_TRIALS, LINEWORK_SEED).
//
// Tolerances, derived:
//  - geometry: the pose is t0 + s delta and slerp(q0, q1, s) evaluated in double; the
//    distance from the line and the attitude error are ~10 eps of the magnitudes (<= ~2 m,
//    pi rad), so 1e-12.
//  - limits: |v| = |s'| L with |s'| <= min(v / L, ...) to ~1e-15 relative (trajectory.hpp), so
//    1e-9 relative as in trajectory_test.cpp.
//  - finite differences of step h: the central-difference error is <= h^2/6 max|x'''|, with
//    |x'''| <= jerk limit (translation) and a bound of jerk + 3 w a (rotation vector of a
//    fixed-axis rotation: no coupling), so with h = 1e-4 and limits <= 10: < 1e-7; rounding
//    eps |x| / h ~ 2e-12. 1e-6 is used.
//  - paper mapping: the average speed L / T equals v_avg to rounding (closed-form double-S),
//    1e-9 relative.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include <linework/servo/cartesian_trajectory.hpp>

#include "support/property.hpp"

namespace linework::servo {
namespace {

using linework::testing::replay;
using linework::testing::rng;
using linework::testing::trials;
using linework::testing::uniform;
using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d randomPose(std::mt19937_64& g) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond q(uniform(g, -1, 1), uniform(g, -1, 1), uniform(g, -1, 1), uniform(g, -1, 1));
  q.normalize();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(uniform(g, -1, 1), uniform(g, -1, 1), uniform(g, -1, 1));
  return T;
}

CartesianLimits randomLimits(std::mt19937_64& g) {
  return CartesianLimits{uniform(g, 0.02, 1.0), uniform(g, 0.05, 3.0), uniform(g, 0.5, 10.0),
                         uniform(g, 0.1, 2.0),  uniform(g, 0.2, 5.0),  uniform(g, 1.0, 10.0)};
}

double rotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

TEST(CartesianTrajectoryTest, StraightLineAndSlerpUnderOneTimeLaw) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 10);
  CartesianTrajectory traj;
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d T0 = randomPose(g), T1 = randomPose(g);
    const CartesianLimits lim = randomLimits(g);
    ASSERT_EQ(traj.plan(T0, T1, lim), TrajectoryStatus::kOk) << traj.lastError();
    const double L = traj.pathLength_m(), theta = traj.angle_rad();
    EXPECT_NEAR(L, (T1.translation() - T0.translation()).norm(), 1e-12);
    EXPECT_NEAR(theta, rotationAngle(T0.linear().transpose() * T1.linear()), 1e-9);
    const Eigen::Vector3d dir = (T1.translation() - T0.translation()) / L;
    const Eigen::AngleAxisd rel(T0.linear().transpose() * T1.linear());
    const double T = traj.duration();
    for (int m = 0; m < 20; ++m) {
      const double t = uniform(g, 0, T);
      const CartesianSample smp = traj.sample(t);
      const Eigen::Vector3d d = smp.T_base_tool.translation() - T0.translation();
      // On the line, at the fraction s of the path.
      EXPECT_LE((d - d.dot(dir) * dir).norm(), 1e-12) << "trial " << i << replay();
      EXPECT_NEAR(d.norm(), smp.s * L, 1e-12) << "trial " << i;
      // Attitude: rotation of s * theta about the fixed geodesic axis.
      const Eigen::Matrix3d expected =
          T0.linear() * Eigen::AngleAxisd(smp.s * rel.angle(), rel.axis()).toRotationMatrix();
      EXPECT_LE((smp.T_base_tool.linear() - expected).norm(), 1e-12) << "trial " << i << replay();
      // Velocities: along the line, and about the axis, with the same s'.
      EXPECT_LE((smp.linear_velocity_mps - smp.linear_velocity_mps.dot(dir) * dir).norm(), 1e-12);
      const Eigen::Vector3d axis_base = T0.linear() * rel.axis();
      EXPECT_LE((smp.angular_velocity_radps - smp.angular_velocity_radps.dot(axis_base) * axis_base)
                    .norm(),
                1e-12);
      const double sdot = smp.linear_velocity_mps.norm() / L;
      EXPECT_NEAR(smp.angular_velocity_radps.norm(), sdot * theta, 1e-12);
    }
  }
}

TEST(CartesianTrajectoryTest, LimitsHoldAndTheSlowerMotionSetsTheTime) {
  auto g = rng();
  const int n = trials(10000);
  CartesianTrajectory traj;
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d T0 = randomPose(g), T1 = randomPose(g);
    const CartesianLimits lim = randomLimits(g);
    ASSERT_EQ(traj.plan(T0, T1, lim), TrajectoryStatus::kOk);
    const double L = traj.pathLength_m(), theta = traj.angle_rad();
    const DofLimits trans{lim.velocity_mps, lim.acceleration_mps2, lim.jerk_mps3};
    const DofLimits rot{lim.angular_velocity_radps, lim.angular_acceleration_radps2,
                        lim.angular_jerk_radps3};
    // The time law, scaled by L and theta, respects both sets of limits (exact check on the
    // piecewise-cubic profile).
    const DofLimits s_trans{trans.max_velocity / L, trans.max_acceleration / L, trans.max_jerk / L};
    const DofLimits s_rot{rot.max_velocity / theta, rot.max_acceleration / theta,
                          rot.max_jerk / theta};
    for (const DofLimits& sl : {s_trans, s_rot}) {
      const ProfileCheck c = checkProfile(traj.timeLaw(), sl);
      EXPECT_LE(c.velocity_violation, 1e-9) << "trial " << i << replay();
      EXPECT_LE(c.acceleration_violation, 1e-9) << "trial " << i << replay();
      EXPECT_LE(c.jerk_violation, 1e-9) << "trial " << i << replay();
    }
    // Not faster than either motion alone; exactly the rest-to-rest optimum of s under the
    // tightest of the two limit sets (so one of them is always saturated).
    const double T = traj.duration();
    EXPECT_GE(T, restToRestDuration(L, trans) * (1 - 1e-9)) << "trial " << i;
    EXPECT_GE(T, restToRestDuration(theta, rot) * (1 - 1e-9)) << "trial " << i;
    const DofLimits tight{std::min(s_trans.max_velocity, s_rot.max_velocity),
                          std::min(s_trans.max_acceleration, s_rot.max_acceleration),
                          std::min(s_trans.max_jerk, s_rot.max_jerk)};
    EXPECT_NEAR(T, restToRestDuration(1.0, tight), 1e-9 * T) << "trial " << i;
    // End points exact.
    CartesianSample smp;
    EXPECT_EQ(traj.sample(0.0, smp),
              T > 0 ? TrajectoryStatus::kWorking : TrajectoryStatus::kFinished);
    EXPECT_LE((smp.T_base_tool.matrix() - T0.matrix()).norm(), 1e-12);
    EXPECT_EQ(traj.sample(T, smp), TrajectoryStatus::kFinished);
    EXPECT_TRUE(smp.T_base_tool.isApprox(T1, 0.0));
    EXPECT_EQ(smp.linear_velocity_mps.norm(), 0.0);
  }
}

TEST(CartesianTrajectoryTest, VelocitiesAreTheDerivativesOfThePose) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 50);
  CartesianTrajectory traj;
  const double h = 1e-4;
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(traj.plan(randomPose(g), randomPose(g), randomLimits(g)), TrajectoryStatus::kOk);
    for (int m = 0; m < 20; ++m) {
      const double t = uniform(g, h, traj.duration() - h);
      const CartesianSample a = traj.sample(t - h), b = traj.sample(t + h), c = traj.sample(t);
      const Eigen::Vector3d v_fd =
          (b.T_base_tool.translation() - a.T_base_tool.translation()) / (2 * h);
      EXPECT_LE((v_fd - c.linear_velocity_mps).norm(), 1e-6) << "trial " << i;
      const Eigen::AngleAxisd dR(b.T_base_tool.linear() * a.T_base_tool.linear().transpose());
      const Eigen::Vector3d w_fd = dR.angle() * dR.axis() / (2 * h);
      EXPECT_LE((w_fd - c.angular_velocity_radps).norm(), 1e-6) << "trial " << i;
      const Eigen::Vector3d a_fd = (b.linear_velocity_mps - a.linear_velocity_mps) / (2 * h);
      EXPECT_LE((a_fd - c.linear_acceleration_mps2).norm(), 10.0 * h + 1e-6) << "trial " << i;
    }
  }
}

TEST(CartesianTrajectoryTest, PaperTableTwoMapping) {
  // The paper's MoveP example: 5 cm/s, 10 deg/s, 100 ms; target translation (41.2, 0, 64.0) cm
  // from the origin with a rotation of pi about an axis close to x (the 4x4 of Table II).
  Eigen::Matrix4d M;
  M << 0.000000, -0.000001, 0.999999, 0.41198987, 0.000003, -1.000000, -0.000001, -0.00001019,
      1.000000, 0.000003, 0.000000, 0.63992144, 0, 0, 0, 1;
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() = M.block<3, 1>(0, 3);
  goal.linear() =
      Eigen::Quaterniond(Eigen::Matrix3d(M.block<3, 3>(0, 0))).normalized().toRotationMatrix();
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() =
      goal.linear() * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  start.translation() = Eigen::Vector3d(0.30, 0.05, 0.55);
  const PaperMotionParameters paper{5.0, 10.0, 100.0};
  CartesianTrajectory traj;
  ASSERT_EQ(traj.planFromPaper(start, goal, paper), TrajectoryStatus::kOk) << traj.lastError();
  const double L = traj.pathLength_m(), theta = traj.angle_rad();
  const double T = traj.duration();
  // Average speeds: the slower one exactly at the paper's value, the other at most.
  const double v_avg = L / T, w_avg = theta / T;
  const double w_paper = 10.0 * kPi / 180.0;
  EXPECT_NEAR(std::max(v_avg / 0.05, w_avg / w_paper), 1.0, 1e-9);
  EXPECT_LE(v_avg, 0.05 * (1 + 1e-9));
  EXPECT_LE(w_avg, w_paper * (1 + 1e-9));
  // Peak speed v_avg / (1 - accel_fraction) for the dominant motion, here translation
  // (L = 0.176 m at 5 cm/s: 3.5 s, versus 0.3 rad at 10 deg/s: 1.7 s).
  ASSERT_GT(L / 0.05, theta / w_paper);
  double vpeak = 0;
  for (double t = 0; t < T; t += T / 1000)
    vpeak = std::max(vpeak, traj.sample(t).linear_velocity_mps.norm());
  EXPECT_NEAR(vpeak, 0.05 / 0.75, 1e-6);  // sampled on a 1/1000 grid inside the cruise
  // Position table at the sampling time: 0, 0.1, ... and exactly T at the end.
  const std::vector<CartesianSample> table = traj.samplePositionTable();
  ASSERT_GE(table.size(), 2u);
  EXPECT_EQ(table.size(), static_cast<std::size_t>(std::ceil(T / 0.1 - 1e-9)) + 1);
  for (std::size_t k = 0; k + 1 < table.size(); ++k)
    EXPECT_NEAR(table[k].time_s, 0.1 * static_cast<double>(k), 1e-12);
  EXPECT_EQ(table.back().time_s, T);
  EXPECT_TRUE(table.back().T_base_tool.isApprox(goal, 0.0));
  EXPECT_LE((table.front().T_base_tool.matrix() - start.matrix()).norm(), 1e-12);
  // Control-rate sampling of the same law (1 kHz).
  EXPECT_EQ(traj.sampleTable(1e-3).size(),
            static_cast<std::size_t>(std::ceil(T / 1e-3 - 1e-9)) + 1);
}

TEST(CartesianTrajectoryTest, PaperMappingMeetsTheAverageForRandomMoves) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 10);
  CartesianTrajectory traj;
  for (int i = 0; i < n; ++i) {
    const PaperMotionParameters p{uniform(g, 1, 20), uniform(g, 2, 40), uniform(g, 10, 200)};
    const PaperProfileShape shape{uniform(g, 0.05, 0.5), uniform(g, 0.05, 0.5)};
    ASSERT_EQ(traj.planFromPaper(randomPose(g), randomPose(g), p, shape), TrajectoryStatus::kOk)
        << traj.lastError();
    const double T = traj.duration();
    const double ratio = std::max(traj.pathLength_m() / T / (p.velocity_cmps * 0.01),
                                  traj.angle_rad() / T / (p.angular_velocity_degps * kPi / 180));
    EXPECT_NEAR(ratio, 1.0, 1e-9) << "trial " << i << replay();
  }
}

TEST(CartesianTrajectoryTest, PureTranslationPureRotationAndNoMotion) {
  CartesianTrajectory traj;
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity(), B = A;
  B.translation() = Eigen::Vector3d(0.1, 0, 0);
  ASSERT_EQ(traj.plan(A, B, CartesianLimits{}), TrajectoryStatus::kOk);
  EXPECT_EQ(traj.angle_rad(), 0.0);
  EXPECT_NEAR(traj.duration(),
              restToRestDuration(
                  0.1, DofLimits{CartesianLimits{}.velocity_mps,
                                 CartesianLimits{}.acceleration_mps2, CartesianLimits{}.jerk_mps3}),
              1e-12);
  EXPECT_EQ(traj.sample(0.5).angular_velocity_radps.norm(), 0.0);
  B = A;
  B.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_EQ(traj.plan(A, B, CartesianLimits{}), TrajectoryStatus::kOk);
  EXPECT_EQ(traj.pathLength_m(), 0.0);
  EXPECT_NEAR(traj.angle_rad(), 1.0, 1e-12);
  EXPECT_EQ(traj.sample(0.5).linear_velocity_mps.norm(), 0.0);
  ASSERT_EQ(traj.plan(A, A, CartesianLimits{}), TrajectoryStatus::kOk);
  EXPECT_EQ(traj.duration(), 0.0);
  CartesianSample s;
  EXPECT_EQ(traj.sample(0.0, s), TrajectoryStatus::kFinished);
  EXPECT_EQ(traj.sampleTable(0.1).size(), 1u);
  ASSERT_EQ(traj.planFromPaper(A, A, PaperMotionParameters{}), TrajectoryStatus::kOk);
  EXPECT_EQ(traj.duration(), 0.0);
}

TEST(CartesianTrajectoryTest, InvalidInputIsRefusedWithAReason) {
  CartesianTrajectory traj;
  const Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d bad = A;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(traj.plan(A, bad, CartesianLimits{}), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(traj.lastError()), HasSubstr("T_base_goal is not finite"));
  CartesianLimits lim;
  lim.angular_jerk_radps3 = -1;
  EXPECT_EQ(traj.plan(A, A, lim), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(traj.lastError()),
              HasSubstr("CartesianLimits.angular_jerk_radps3 must be finite and > 0"));
  std::string why;
  EXPECT_FALSE(lim.isValid(&why));
  EXPECT_THAT(why, HasSubstr("angular_jerk_radps3"));
  EXPECT_EQ(traj.planFromPaper(A, A, PaperMotionParameters{5, 0, 100}),
            TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(traj.lastError()),
              HasSubstr("PaperMotionParameters.angular_velocity_degps must be finite and > 0"));
  EXPECT_EQ(traj.planFromPaper(A, A, PaperMotionParameters{}, PaperProfileShape{0.7, 0.2}),
            TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(traj.lastError()), HasSubstr("accel_fraction must be in (0, 0.5]"));
  try {
    limitsFromPaper(PaperMotionParameters{}, -1.0, 0.0);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("path_length_m must be finite and >= 0"));
  }
  ASSERT_EQ(traj.plan(A, A, CartesianLimits{}), TrajectoryStatus::kOk);
  EXPECT_TRUE(traj.lastError().empty());
  try {
    traj.sampleTable(0.0);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dt_s must be finite and > 0"));
  }
}

}  // namespace
}  // namespace linework::servo
