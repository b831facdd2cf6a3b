// Property tests for the pose utilities (models/pose.hpp).
// Tolerances: the operations are a handful of double-precision products on
// unit-magnitude numbers, so round trips hold to ~1e-15 per element; 1e-12 leaves
// three orders of margin and still fails on any real bug (a wrong sign or order
// shows up at 1e-1).
#include <gtest/gtest.h>

#include <cstdio>
#include <support/property.hpp>

#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace lm = linework::models;
using linework::testing::trials;

namespace {

constexpr double kTol = 1e-12;

Eigen::Isometry3d randomPose(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return lm::fromQuaternion(Eigen::Vector3d(n(rng), n(rng), n(rng)), q);
}

double maxDiff(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

}  // namespace

TEST(Pose, InverseAndComposeRoundTrip) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto T_a_b = randomPose(rng);
    const auto T_b_c = randomPose(rng);
    const auto T_a_c = lm::compose(T_a_b, T_b_c);
    ASSERT_LT(maxDiff(lm::compose(lm::inverse(T_a_b), T_a_c), T_b_c), kTol) << "trial " << i;
    ASSERT_LT(maxDiff(lm::compose(T_a_b, lm::inverse(T_a_b)), Eigen::Isometry3d::Identity()), kTol);
    // Composition maps points through both frames.
    const Eigen::Vector3d p_c(0.1 * i, -0.2, 0.3);
    ASSERT_LT((T_a_c * p_c - T_a_b * (T_b_c * p_c)).norm(), kTol * (1 + p_c.norm()) * 10);
  }
}

TEST(Pose, QuaternionRotationVectorAndRpyRoundTrip) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto T = randomPose(rng);
    const auto rv = lm::toRotationVector(T.linear());
    ASSERT_LE(rv.norm(), M_PI + 1e-15);
    ASSERT_LT(maxDiff(lm::fromRotationVector(T.translation(), rv), T), kTol) << "trial " << i;
    const auto rpy = lm::toRpy(T.linear());
    ASSERT_LT(maxDiff(lm::fromRpy(T.translation(), rpy), T), 1e-10) << "trial " << i;
    ASSERT_LT(lm::rotationDistance(T.linear(), T.linear()), 1e-7);
  }
}

TEST(Pose, RpyConventionIsFixedAxesXyz) {
  // Yaw of +90 deg alone turns x into y.
  const auto T = lm::fromRpy(Eigen::Vector3d::Zero(), {0, 0, M_PI / 2});
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), kTol);
  // R = Rz(y) Ry(p) Rx(r): roll is applied first.
  const Eigen::Vector3d rpy(0.3, -0.4, 1.1);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_LT((lm::fromRpy(Eigen::Vector3d::Zero(), rpy).linear() - expected).norm(), kTol);
}

TEST(Pose, RpyAtGimbalLockStillReproducesTheRotation) {
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    const auto T = lm::fromRpy(Eigen::Vector3d::Zero(), {0.7, pitch, -0.2});
    const auto rpy = lm::toRpy(T.linear());
    EXPECT_EQ(rpy.x(), 0.0);
    EXPECT_LT(maxDiff(lm::fromRpy(Eigen::Vector3d::Zero(), rpy), T), 1e-9);
  }
}

TEST(Pose, RotationVectorNearPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  const auto T = lm::fromRotationVector(Eigen::Vector3d::Zero(), axis * M_PI);
  const auto rv = lm::toRotationVector(T.linear());
  EXPECT_NEAR(rv.norm(), M_PI, 1e-12);
  EXPECT_LT(maxDiff(lm::fromRotationVector(Eigen::Vector3d::Zero(), rv), T), kTol);
  EXPECT_EQ(lm::toRotationVector(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
}

TEST(Pose, InterpolateEndsAndMidpoint) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(2000); i < n; ++i) {
    const auto T0 = randomPose(rng);
    const auto T1 = randomPose(rng);
    ASSERT_LT(maxDiff(lm::interpolate(T0, T1, 0.0), T0), 1e-12);
    ASSERT_LT(maxDiff(lm::interpolate(T0, T1, 1.0), T1), 1e-12);
    const auto Tm = lm::interpolate(T0, T1, 0.5);
    // The midpoint is equally far (geodesically) from both ends.
    const double d0 = lm::rotationDistance(T0.linear(), Tm.linear());
    const double d1 = lm::rotationDistance(Tm.linear(), T1.linear());
    ASSERT_NEAR(d0, d1, 1e-9);
    ASSERT_NEAR(d0 + d1, lm::rotationDistance(T0.linear(), T1.linear()), 1e-9);
    ASSERT_LT((Tm.translation() - 0.5 * (T0.translation() + T1.translation())).norm(), kTol);
  }
}

TEST(Pose, ZeroQuaternionIsRejected) {
  EXPECT_THROW(lm::fromQuaternion(Eigen::Vector3d::Zero(), Eigen::Quaterniond(0, 0, 0, 0)),
               std::invalid_argument);
}

TEST(Pose, MatrixTextRoundTripsExactly) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(2000); i < n; ++i) {
    const auto T = randomPose(rng);
    // 17 significant digits reproduce each double; re-orthonormalisation moves
    // an exact rotation by at most a few ulp.
    ASSERT_LT(maxDiff(lm::parseMatrixText(lm::toMatrixText(T)), T), 1e-15 * 8) << "trial " << i;
  }
}

TEST(Pose, MatrixTextErrorsNameTheLine) {
  try {
    lm::parseMatrixText("1 0 0 0\n0 1 0 0\n0 0 1 x\n0 0 0 1\n", "pose.txt");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(), "pose.txt:3: 'x' is not a number");
  }
  try {
    lm::parseMatrixText("1 0 0 0\n0 1 0 0\n0 0 1 0\n", "pose.txt");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(), "pose.txt:3: expected 16 numbers for a 4x4 matrix, found 12");
  }
  try {
    lm::parseMatrixText("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n", "pose.txt");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(), "pose.txt:4: the last row must be 0 0 0 1");
  }
  try {
    lm::parseMatrixText("2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", "pose.txt");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(e.where().line, 1);
    EXPECT_NE(e.message().find("is not a rotation"), std::string::npos) << e.what();
  }
}

// ViSP's .0.pos pose vector (tx ty tz tux tuy tuz, one per line as vpMbTracker::savePose
// writes it) is fromRotationVector exactly: the same arithmetic on the same numbers.
TEST(Pose, PoseTextReadsMatricesAndViSPPoseVectors) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(500); i < n; ++i) {
    const auto T = randomPose(rng);
    const Eigen::AngleAxisd aa(T.linear());
    const Eigen::Vector3d tu = aa.angle() * aa.axis();
    char text[256];
    std::snprintf(text, sizeof text, "%.17g\n%.17g\n%.17g\n%.17g\n%.17g\n%.17g\n",
                  T.translation().x(), T.translation().y(), T.translation().z(), tu.x(), tu.y(),
                  tu.z());
    ASSERT_EQ(
        maxDiff(lm::parsePoseText(text, "x.0.pos"), lm::fromRotationVector(T.translation(), tu)),
        0.0)
        << i;
    ASSERT_LT(maxDiff(lm::parsePoseText(lm::toMatrixText(T)), T), 1e-15 * 8) << i;
  }
  try {
    lm::parsePoseText("0.1 0.2 0.3\n0 0\n", "init.0.pos");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(),
                 "init.0.pos:2: expected 16 numbers (a 4x4 matrix) or 6 (a ViSP pose "
                 "vector tx ty tz tux tuy tuz, as in .0.pos files), found 5");
  }
  try {
    lm::readPoseFile("/nonexistent/init.0.pos");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/init.0.pos: cannot open the pose file");
  }
}

TEST(Pose, PaperSixteenNumberForm) {
  // The MoveP target of the paper's Table II, exactly as printed (translation in cm).
  const std::array<double, 16> paper = {
      0.000000, -0.000001, 0.999999, 41.198987, 0.000003, -1.000000, -0.000001, -0.001019,
      1.000000, 0.000003,  0.000000, 63.992144, 0,        0,         0,         1};
  const auto T = lm::fromPaper16(paper);
  EXPECT_TRUE(lm::isRotation(T.linear(), 1e-12));
  EXPECT_NEAR(T.translation().x(), 0.41198987, 1e-12);
  EXPECT_NEAR(T.translation().y(), -0.00001019, 1e-12);
  EXPECT_NEAR(T.translation().z(), 0.63992144, 1e-12);
  // The tool z axis points along base x (third column), within the paper's 1e-6 print.
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 3e-6);
  // Back to 16 numbers: within the 6-decimal rounding of the paper.
  const auto back = lm::toPaper16(T);
  for (int k = 0; k < 16; ++k) EXPECT_NEAR(back[k], paper[k], 2e-6) << "value " << k + 1;
}

TEST(Pose, PaperFormRoundTripAndRejection) {
  auto rng = linework::testing::rng();
  for (int i = 0, n = trials(2000); i < n; ++i) {
    const auto T = randomPose(rng);
    ASSERT_LT(maxDiff(lm::fromPaper16(lm::toPaper16(T)), T), 1e-13) << "trial " << i;
  }
  std::array<double, 16> bad = lm::toPaper16(Eigen::Isometry3d::Identity());
  bad[0] = 1.1;
  try {
    lm::fromPaper16(bad);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is not a rotation"), std::string::npos) << e.what();
  }
  bad = lm::toPaper16(Eigen::Isometry3d::Identity());
  bad[15] = 0.0;
  EXPECT_THROW(lm::fromPaper16(bad), std::invalid_argument);
}
