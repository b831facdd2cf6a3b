// The trajectory metrics of `linework eval`: the relative pose error (relative_pose_error.hpp,
// evo_rpe's), the Umeyama alignment (trajectory_alignment.hpp) and the chi-square band of a
// mean NEES (nees_band.hpp). Expected figures are computed here from the definitions, not
// through the implementation's code: planar motions whose errors follow from the law of
// cosines, offsets applied by hand, and the closed-form chi-square CDF of an even number of
// degrees of freedom.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <support/error_text.hpp>
#include <support/property.hpp>

#include <linework/datasets/nees_band.hpp>
#include <linework/datasets/relative_pose_error.hpp>
#include <linework/datasets/trajectory_alignment.hpp>
#include <linework/models/pose.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
using linework::testing::errorOf;

namespace {

constexpr double kDeg = M_PI / 180.0;

// A pose rotated by yaw_deg about z, at (x, y, 0).
Eigen::Isometry3d planar(double yaw_deg, double x, double y) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

ld::TrajectorySample sample(std::int64_t frame, const Eigen::Isometry3d& est,
                            const Eigen::Isometry3d& truth) {
  ld::TrajectorySample s;
  s.frame = frame;
  s.T_ref_obj_est = est;
  s.T_ref_obj_true = truth;
  return s;
}

// The square: truth turns 90 deg at each of 4 corners of a 1 m square, frames 0..3; the
// estimate turns 91, 90 + 1 = 91 ... degrees and overshoots each side by 1 or 2 mm.
//   truth Q:    (0 deg, 0, 0)  (90, 1, 0)      (90, 1, 1)          (180, 0, 1)
//   estimate P: (0 deg, 0, 0)  (91, 1.001, 0)  (92, 1.001, 1.002)  (180, -0.001, 1.002)
std::vector<ld::TrajectorySample> square() {
  return {sample(0, planar(0, 0, 0), planar(0, 0, 0)),
          sample(1, planar(91, 1.001, 0), planar(90, 1, 0)),
          sample(2, planar(92, 1.001, 1.002), planar(90, 1, 1)),
          sample(3, planar(180, -0.001, 1.002), planar(180, 0, 1))};
}

// For planar poses E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) has
//   rotation  (yaw_P_j - yaw_P_i) - (yaw_Q_j - yaw_Q_i)
//   |translation| = |Rz(-yaw_P_i) (p_j - p_i) - Rz(-yaw_Q_i) (q_j - q_i)|
// (E's translation is R(Q_ij)^T (t(P_ij) - t(Q_ij)) and a rotation keeps the norm); with
// the two motions' lengths a, b and the angle g between their directions, the law of
// cosines gives sqrt(a^2 + b^2 - 2 a b cos g).
double lawOfCosines(double a, double b, double g_deg) {
  return std::sqrt(a * a + b * b - 2 * a * b * std::cos(g_deg * kDeg));
}

}  // namespace

TEST(RelativePoseError, HandComputedSquareAtOneFrame) {
  const ld::RelativePoseError rpe = ld::relativePoseError(square());
  ASSERT_EQ(rpe.pairs.size(), 3u);
  // (0,1): both motions along the first frame's x: 1 m and 1.001 m -> 1 mm; 91 - 90 = 1 deg.
  // (1,2): seen from Q_1 (yaw 90) the true step (0, 1) is (1, 0);
  //        from P_1 (yaw 91) the step (0, 1.002) is 1.002 m at -1 deg: lengths 1, 1.002,
  //        angle 1 deg. Rotation 1 - 0 = 1 deg.
  // (2,3): truth step (-1, 0) from yaw 90 is (0, 1); estimate step (-1.002, 0) from yaw 92 is
  //        1.002 m at 2 deg from it: lengths 1, 1.002, angle 2 deg. Rotation 88 - 90 = -2 deg.
  const double t_mm[3] = {1.0, lawOfCosines(1.0, 1.002, 1.0) * 1e3,
                          lawOfCosines(1.0, 1.002, 2.0) * 1e3};
  const double r_deg[3] = {1.0, 1.0, 2.0};
  // Tolerance: the poses are ~1 m and ~1 rad, so rounding is ~1e-16 m / rad per operation;
  // 1e-9 mm and 1e-9 deg is ~1e4 times that.
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(rpe.pairs[k].first_frame, k);
    EXPECT_EQ(rpe.pairs[k].second_frame, k + 1);
    EXPECT_NEAR(rpe.pairs[k].translation_mm, t_mm[k], 1e-9) << k;
    EXPECT_NEAR(rpe.pairs[k].rotation_deg, r_deg[k], 1e-9) << k;
  }
  // t_mm: 1, ~17.45, ~34.9 (1 m seen 1 deg off is 17.45 mm), sorted as given.
  EXPECT_NEAR(rpe.translation_mm.mean, (t_mm[0] + t_mm[1] + t_mm[2]) / 3, 1e-9);
  EXPECT_NEAR(rpe.translation_mm.median, t_mm[1], 1e-9);
  EXPECT_NEAR(rpe.translation_mm.rmse,
              std::sqrt((t_mm[0] * t_mm[0] + t_mm[1] * t_mm[1] + t_mm[2] * t_mm[2]) / 3), 1e-9);
  EXPECT_NEAR(rpe.translation_mm.max, t_mm[2], 1e-9);
  EXPECT_NEAR(rpe.rotation_deg.mean, 4.0 / 3.0, 1e-9);
  EXPECT_NEAR(rpe.rotation_deg.median, 1.0, 1e-9);
  EXPECT_NEAR(rpe.rotation_deg.rmse, std::sqrt(6.0 / 3.0), 1e-9);
  EXPECT_NEAR(rpe.rotation_deg.max, 2.0, 1e-9);
}

TEST(RelativePoseError, FrameDeltaChainsAllPairsAndLostFrames) {
  // Delta 2 (evo's consecutive pairs): the chain 0, 2 -> one pair (0, 2). Seen from the
  // first frame the motions go to (1, 1) and (1.001, 1.002): |(0.001, 0.002)| = sqrt(5) mm;
  // rotation 92 - 90 = 2 deg.
  ld::RelativePoseOptions two;
  two.delta_frames = 2;
  ld::RelativePoseError rpe = ld::relativePoseError(square(), two);
  ASSERT_EQ(rpe.pairs.size(), 1u);
  EXPECT_EQ(rpe.pairs[0].second_frame, 2);
  EXPECT_NEAR(rpe.pairs[0].translation_mm, std::sqrt(5.0), 1e-9);
  EXPECT_NEAR(rpe.pairs[0].rotation_deg, 2.0, 1e-9);
  // All pairs at delta 2: (0, 2) and (1, 3). (1, 3): truth from yaw 90 the step (-1, 1) is
  // (1, 1); estimate from yaw 91 the step (-1.002, 1.002) is sqrt(2) 1.002 m, 1 deg off.
  two.all_pairs = true;
  rpe = ld::relativePoseError(square(), two);
  ASSERT_EQ(rpe.pairs.size(), 2u);
  EXPECT_EQ(rpe.pairs[1].first_frame, 1);
  EXPECT_EQ(rpe.pairs[1].second_frame, 3);
  EXPECT_NEAR(rpe.pairs[1].translation_mm,
              lawOfCosines(std::sqrt(2.0), std::sqrt(2.0) * 1.002, 1.0) * 1e3, 1e-9);
  // Rotation: estimate 180 - 91 = 89 deg, truth 180 - 90 = 90 deg.
  EXPECT_NEAR(rpe.pairs[1].rotation_deg, 1.0, 1e-9);
  // Frame 2 lost: at delta 1 only (0, 1) is left; no pair spans the gap.
  std::vector<ld::TrajectorySample> lost = square();
  lost.erase(lost.begin() + 2);
  rpe = ld::relativePoseError(lost);
  ASSERT_EQ(rpe.pairs.size(), 1u);
  EXPECT_EQ(rpe.pairs[0].second_frame, 1);
}

TEST(RelativePoseError, DistanceDeltaFollowsEvosPathWalk) {
  // The true path is 1 m per side. Delta 1 m: the walk reaches 1 m at frames 1, 2, 3
  // (frame 0, at 0 m, does not start the chain, as in evo) -> pairs (1, 2), (2, 3).
  ld::RelativePoseOptions metre;
  metre.delta_m = 1.0;
  ld::RelativePoseError rpe = ld::relativePoseError(square(), metre);
  ASSERT_EQ(rpe.pairs.size(), 2u);
  EXPECT_EQ(rpe.pairs[0].first_frame, 1);
  EXPECT_EQ(rpe.pairs[1].second_frame, 3);
  EXPECT_NEAR(rpe.pairs[1].translation_mm, lawOfCosines(1.0, 1.002, 2.0) * 1e3, 1e-9);
  // Delta 2 m: only frame 2 reaches it, then 1 m remain: no pair (count 0, not an error).
  metre.delta_m = 2.0;
  rpe = ld::relativePoseError(square(), metre);
  EXPECT_TRUE(rpe.pairs.empty());
  EXPECT_EQ(rpe.translation_mm.count, 0);
  EXPECT_EQ(rpe.translation_mm.max, 0.0);
  // All pairs at 2 m (within 10%): (0, 2) and (1, 3); from frame 2 only 1 m is left.
  metre.all_pairs = true;
  rpe = ld::relativePoseError(square(), metre);
  ASSERT_EQ(rpe.pairs.size(), 2u);
  EXPECT_EQ(rpe.pairs[0].second_frame, 2);
  EXPECT_EQ(rpe.pairs[1].first_frame, 1);
}

TEST(RelativePoseError, DegenerateAndBadInput) {
  std::vector<ld::TrajectorySample> one = square();
  one.resize(1);
  EXPECT_TRUE(ld::relativePoseError(one).pairs.empty());
  EXPECT_EQ(ld::relativePoseError({}).rotation_deg.count, 0);
  ld::RelativePoseOptions o;
  o.delta_frames = 0;
  EXPECT_EQ(errorOf([&] { ld::relativePoseError(square(), o); }),
            "--delta must be a whole number of frames >= 1, got 0");
  o.delta_frames = 1;
  o.delta_m = -1.0;
  EXPECT_EQ(errorOf([&] { o.validate(); }), "--delta-m must be a distance in metres > 0, got -1");
  o.delta_m = 0.0;
  EXPECT_EQ(errorOf([&] { o.validate(); }), "--delta-m must be a distance in metres > 0, got 0");
  std::vector<ld::TrajectorySample> backwards = square();
  std::swap(backwards[1], backwards[2]);
  EXPECT_EQ(errorOf([&] { ld::relativePoseError(backwards); }),
            "relative pose error: frame 1 after frame 2: the samples must be in increasing "
            "frame order");
  EXPECT_EQ(ld::RelativePoseOptions{}.describe(), "1 frame");
  o.delta_m = 0.5;
  EXPECT_EQ(o.describe(), "0.5 m");
}

TEST(TrajectoryAlignment, RecoversKnownSe3AndSim3Offsets) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  // Truth: 10 poses spread over ~1 m in all three directions.
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < 10; ++k) {
    truth.push_back(lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)}));
  }
  const Eigen::Matrix3d R = lm::fromRpy({0, 0, 0}, {0.3, -0.5, 1.2}).linear();
  const Eigen::Vector3d t(0.4, -1.5, 2.0);
  for (const auto method : {ld::AlignmentMethod::kSe3, ld::AlignmentMethod::kSim3}) {
    const double s = method == ld::AlignmentMethod::kSim3 ? 0.37 : 1.0;
    // The estimate is the truth moved by the inverse of S = (s, R, t): S P_k = Q_k, i.e.
    // R(P) = R^T R(Q), t(P) = R^T (t(Q) - t) / s.
    std::vector<ld::TrajectorySample> samples;
    for (int k = 0; k < 10; ++k) {
      Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
      P.linear() = R.transpose() * truth[k].linear();
      P.translation() = R.transpose() * (truth[k].translation() - t) / s;
      samples.push_back(sample(k, P, truth[k]));
    }
    const ld::TrajectoryAlignment a = ld::alignTrajectory(samples, method, "CrossArm");
    SCOPED_TRACE(ld::toString(method));
    // Noiseless and well spread: Umeyama's SVD is exact to rounding (~1e-15); 1e-9 is a
    // margin of 1e6.
    EXPECT_EQ(a.frames, 10);
    EXPECT_NEAR(a.scale, s, 1e-9);
    EXPECT_LE((a.R - R).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE((a.t_m - t).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(a.residual_rms_m, 1e-9);
    EXPECT_FALSE(a.poorlyConditioned());
    for (const auto& smp : samples) {
      const Eigen::Isometry3d aligned = a.apply(smp.T_ref_obj_est);
      EXPECT_LE((aligned.matrix() - smp.T_ref_obj_true.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

TEST(TrajectoryAlignment, ErrorsAndDegenerateInput) {
  EXPECT_EQ(ld::parseAlignmentMethod("sim3"), ld::AlignmentMethod::kSim3);
  EXPECT_EQ(errorOf([] { ld::parseAlignmentMethod("foo"); }),
            "--align must be none, se3 or sim3, got 'foo'");
  std::vector<ld::TrajectorySample> two = square();
  two.resize(2);
  EXPECT_EQ(errorOf([&] { ld::alignTrajectory(two, ld::AlignmentMethod::kSe3, "CrossArm"); }),
            "--align se3 needs at least 3 ok frames of 'CrossArm', got 2");
  // none needs nothing and is the identity.
  const ld::TrajectoryAlignment none = ld::alignTrajectory({}, ld::AlignmentMethod::kNone, "x");
  EXPECT_EQ(none.apply(planar(30, 1, 2)).matrix(), planar(30, 1, 2).matrix());
  std::vector<ld::TrajectorySample> still(3, sample(0, planar(0, 1, 1), planar(0, 1, 1)));
  for (int k = 0; k < 3; ++k) still[k].T_ref_obj_true.translation().x() = k;
  EXPECT_EQ(errorOf([&] { ld::alignTrajectory(still, ld::AlignmentMethod::kSim3, "CrossArm"); }),
            "--align sim3: the estimated positions of 'CrossArm' are all the same point: no scale");
  // Collinear truth (the square's first side and its extension): no spread across the line,
  // so the rotation about it is not determined: flagged.
  std::vector<ld::TrajectorySample> line;
  for (int k = 0; k < 4; ++k) line.push_back(sample(k, planar(0, k, 0), planar(0, k, 0)));
  EXPECT_TRUE(ld::alignTrajectory(line, ld::AlignmentMethod::kSe3, "x").poorlyConditioned());
}

namespace {

// P(chi2(2m) <= x) = 1 - exp(-x/2) sum_{i<m} (x/2)^i / i!  (an even number of degrees of
// freedom; the terms are formed with the exponential inside so none overflows).
double chiSquareCdfEvenDof(int dof, double x) {
  double term = std::exp(-x / 2), sum = 0;
  for (int i = 0; i < dof / 2; ++i) {
    sum += term;
    term *= (x / 2) / (i + 1);
  }
  return 1 - sum;
}

}  // namespace

TEST(NeesBand, QuantilesOfTheMeanAgainstTablesAndTheDefinition) {
  // Printed chi-square tables give the quantiles to 3 decimals: chi2(3): 0.216, 9.348;
  // chi2(30): 16.791, 46.979; chi2(120): 91.573, 152.211. The band of the mean over N is the
  // quantile / N; the tables' rounding (half a unit of the 3rd decimal) divided by N is the
  // tolerance.
  struct Row {
    int points;
    double lower, upper;
  };
  for (const Row& r : {Row{1, 0.216, 9.348}, Row{10, 16.791, 46.979}, Row{40, 91.573, 152.211}}) {
    const ld::NeesBand b = ld::neesBand(3.0, r.points);
    EXPECT_NEAR(b.lower, r.lower / r.points, 0.0005 / r.points) << r.points;
    EXPECT_NEAR(b.upper, r.upper / r.points, 0.0005 / r.points) << r.points;
    EXPECT_EQ(b.verdict, ld::NeesBand::Verdict::kInside);
  }
  // The definition of the quantile, independent of any table: F(N lower) = 0.025 and
  // F(N upper) = 0.975 with F the chi2(3N) CDF, closed form for even 3N. The series'
  // rounding is ~N * 1e-16; 1e-12 leaves a wide margin.
  for (int n : {2, 4, 10, 40, 200}) {
    const ld::NeesBand b = ld::neesBand(3.0, n);
    EXPECT_NEAR(chiSquareCdfEvenDof(3 * n, b.lower * n), 0.025, 1e-12) << n;
    EXPECT_NEAR(chiSquareCdfEvenDof(3 * n, b.upper * n), 0.975, 1e-12) << n;
  }
}

TEST(NeesBand, VerdictTextsAndBadInput) {
  EXPECT_EQ(ld::neesBand(15.2, 40).text(),
            "covariance too small: mean NEES 15.2 above the 95% band [2.29, 3.81] for 40 points");
  EXPECT_EQ(ld::neesBand(0.5, 40).text(),
            "covariance too large: mean NEES 0.5 below the 95% band [2.29, 3.81] for 40 points");
  EXPECT_EQ(ld::neesBand(3.1, 40).text(),
            "mean NEES 3.1 within the 95% band [2.29, 3.81] for 40 points");
  EXPECT_EQ(ld::neesBand(15.2, 40).verdictName(), "above");
  EXPECT_EQ(ld::neesBand(3, 1).text(), "mean NEES 3 within the 95% band [0.216, 9.35] for 1 point");
  EXPECT_EQ(errorOf([] { ld::neesBand(3, 0); }), "NEES band: needs at least 1 sample, got 0");
  EXPECT_EQ(errorOf([] { ld::neesBand(NAN, 5); }),
            "NEES band: the mean NEES must be finite and >= 0, got nan");
  EXPECT_EQ(errorOf([] { ld::neesBand(3, 5, 3, 1.0); }),
            "NEES band: confidence must be in (0, 1), got 1");
}

// Seeded properties over random trajectories (LINEWORK_TRIALS, LINEWORK_SEED).
TEST(TrajectoryMetricsProperty, OffsetsAreRecoveredAndCancelInTheRpe) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  const int trials = linework::testing::trials(50);
  for (int trial = 0; trial < trials; ++trial) {
    const int n = 3 + static_cast<int>(linework::testing::uniform(rng, 0, 20));
    const Eigen::Isometry3d X =
        lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)});  // constant ref offset
    const double s = std::exp(linework::testing::uniform(rng, -1, 1));
    std::vector<ld::TrajectorySample> moved, scaled;
    std::int64_t frame = 0;
    for (int k = 0; k < n; ++k) {
      frame += 1 + static_cast<int>(linework::testing::uniform(rng, 0, 3));  // gaps: lost frames
      const Eigen::Isometry3d Q = lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)});
      moved.push_back(sample(frame, X * Q, Q));
      Eigen::Isometry3d P = X * Q;
      P.translation() *= s;  // the estimate of a scale-s world: S = (1/s, R, t/s)
      scaled.push_back(sample(frame, P, Q));
    }
    SCOPED_TRACE("trial " + std::to_string(trial) + linework::testing::replay());
    // P = X Q: every relative motion is exact, at any delta, with or without all pairs.
    ld::RelativePoseOptions o;
    o.delta_frames = 1 + static_cast<int>(linework::testing::uniform(rng, 0, 3));
    o.all_pairs = trial % 2 == 0;
    const ld::RelativePoseError rpe = ld::relativePoseError(moved, o);
    // Poses of ~1 m composed four times: rounding ~1e-15 m, 1e-9 mm is far above it.
    EXPECT_LE(rpe.translation_mm.max, 1e-9);
    EXPECT_LE(rpe.rotation_deg.max, 1e-9);
    // se3 recovers X^-1; sim3 of the scaled estimate recovers scale 1/s.
    const ld::TrajectoryAlignment a = ld::alignTrajectory(moved, ld::AlignmentMethod::kSe3, "o");
    EXPECT_LE((a.R - X.linear().transpose()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(a.residual_rms_m, 1e-9);
    const ld::TrajectoryAlignment b = ld::alignTrajectory(scaled, ld::AlignmentMethod::kSim3, "o");
    EXPECT_NEAR(b.scale, 1 / s, 1e-9);
    for (const auto& smp : scaled) {
      EXPECT_LE(
          (b.apply(smp.T_ref_obj_est).matrix() - smp.T_ref_obj_true.matrix()).cwiseAbs().maxCoeff(),
          1e-9);
    }
  }
}
