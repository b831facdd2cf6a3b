// servo/move_vf_error.hpp: MoveVF's predicted end error across the hole axis, against a
// Monte Carlo of the errors it propagates (seeded; LINEWORK_TRIALS configurations).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include <linework/servo/move_vf_error.hpp>

#include "support/property.hpp"

namespace lt = linework::testing;

namespace {

Eigen::Matrix3d exp3(const Eigen::Vector3d& w) {
  const double t = w.norm();
  if (t == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

/// A random covariance with standard deviations about `scale` (SPD, correlated).
template <int N>
Eigen::Matrix<double, N, N> randomCovariance(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, N, N> A;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) A(i, j) = n(rng);
  return scale * scale * (A * A.transpose() / N + 0.1 * Eigen::Matrix<double, N, N>::Identity());
}

}  // namespace

// Each configuration: a random hole pose, a hole covariance of ~1 mm and ~1.1 deg with
// correlated blocks (the rotation large enough that its approach-arm term, ~1 mm at
// 50 mm, and its correlation with the centre show), a tip covariance of ~0.2 mm,
// approach 20..50 mm. The true end error
// is computed exactly (the true hole from the sampled errors, the tip at the measured
// goal plus its error, its x, y in the TRUE hole frame, as the truth observer does) for
// M samples. Bound: the whitened sample covariance S^-1/2 C S^-1/2 has eigenvalues within
// 1 +- (5 sqrt(2 / M) + 0.01): 5 standard errors of a sample variance, plus the first-order
// model's relative error (second-order terms |dr|^2 approach / 2 against |e| ~ 1 mm, with
// |dr| ~ 0.02 rad: ~1 %).
TEST(MoveVFError, PredictionMatchesTheMonteCarloOfItsInputs) {
  auto rng = lt::rng();
  std::normal_distribution<double> n(0.0, 1.0);
  const int configurations = lt::trials(5);
  const int M = 20000;
  const double bound = 5 * std::sqrt(2.0 / M) + 0.01;
  for (int k = 0; k < configurations; ++k) {
    Eigen::Isometry3d T_est = Eigen::Isometry3d::Identity();
    T_est.linear() = exp3(Eigen::Vector3d(n(rng), n(rng), n(rng)));
    T_est.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
    Eigen::Matrix<double, 6, 6> hole = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Matrix<double, 6, 6> full = randomCovariance<6>(rng, 1.0);
    const Eigen::Matrix<double, 6, 1> scale =
        (Eigen::Matrix<double, 6, 1>() << 1e-3, 1e-3, 1e-3, 0.02, 0.02, 0.02).finished();
    hole = scale.asDiagonal() * full * scale.asDiagonal();
    const Eigen::Matrix3d tip = randomCovariance<3>(rng, 2e-4);
    const double approach = lt::uniform(rng, 0.02, 0.05);
    const auto S = linework::servo::predictedAxisCovariance(T_est, hole, approach, tip);
    ASSERT_TRUE(S.has_value());
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> Lh(hole);
    const Eigen::LLT<Eigen::Matrix3d> Lt(tip);
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    const Eigen::Vector3d a_est = T_est.linear().col(2);
    const Eigen::Vector3d goal = T_est.translation() - approach * a_est;
    for (int m = 0; m < M; ++m) {
      Eigen::Matrix<double, 6, 1> z6;
      for (int i = 0; i < 6; ++i) z6(i) = n(rng);
      const Eigen::Matrix<double, 6, 1> x = Lh.matrixL() * z6;  // [c^ - c; dr]
      const Eigen::Vector3d z3(n(rng), n(rng), n(rng));
      const Eigen::Vector3d d = Lt.matrixL() * z3;
      const Eigen::Vector3d c_true = T_est.translation() - x.head<3>();
      const Eigen::Matrix3d R_true = exp3(x.tail<3>()) * T_est.linear();
      const Eigen::Vector3d e = R_true.transpose() * (goal + d - c_true);
      C += e.head<2>() * e.head<2>().transpose() / M;
    }
    const Eigen::LLT<Eigen::Matrix2d> Ls(*S);
    const Eigen::Matrix2d Linv = Ls.matrixL().solve(Eigen::Matrix2d::Identity());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(Linv * C * Linv.transpose());
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(eig.eigenvalues()(i), 1.0, bound) << "configuration " << k << lt::replay();
  }
}

// Unknown cross blocks count as 0; an unknown translation or rotation block, an unknown
// tip covariance or a negative approach give no prediction.
TEST(MoveVFError, UnknownBlocksAndBadInput) {
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> hole = Eigen::Matrix<double, 6, 6>::Zero();
  hole.diagonal() << 1e-6, 4e-6, 9e-6, 1e-4, 1e-4, 1e-4;
  const Eigen::Matrix3d tip = 1e-8 * Eigen::Matrix3d::Identity();
  const auto with_zero = linework::servo::predictedAxisCovariance(T, hole, 0.04, tip);
  ASSERT_TRUE(with_zero.has_value());
  // Axis z: x picks sigma_x^2 + approach^2 sigma_ry^2 + tip, y the same with sigma_rx.
  EXPECT_NEAR((*with_zero)(0, 0), 1e-6 + 0.04 * 0.04 * 1e-4 + 1e-8, 1e-15);
  EXPECT_NEAR((*with_zero)(1, 1), 4e-6 + 0.04 * 0.04 * 1e-4 + 1e-8, 1e-15);
  EXPECT_NEAR((*with_zero)(0, 1), 0.0, 1e-18);
  Eigen::Matrix<double, 6, 6> unknown_cross = hole;
  unknown_cross.topRightCorner<3, 3>().setConstant(NAN);
  unknown_cross.bottomLeftCorner<3, 3>().setConstant(NAN);
  const auto with_nan = linework::servo::predictedAxisCovariance(T, unknown_cross, 0.04, tip);
  ASSERT_TRUE(with_nan.has_value());
  EXPECT_EQ(*with_nan, *with_zero);
  Eigen::Matrix<double, 6, 6> no_rotation = hole;
  no_rotation(4, 4) = NAN;
  EXPECT_FALSE(linework::servo::predictedAxisCovariance(T, no_rotation, 0.04, tip));
  EXPECT_FALSE(
      linework::servo::predictedAxisCovariance(T, hole, 0.04, Eigen::Matrix3d::Constant(NAN)));
  EXPECT_FALSE(linework::servo::predictedAxisCovariance(T, hole, -0.01, tip));
}
