// Tests of hand-eye calibration (calibration/hand_eye.hpp) on synthetic stations of the
// lw6_boom arm: robot poses from its forward kinematics, the target seen by the camera
// (sim::targetInView), corners projected, noised (seeded) and turned into T_cam_target
// by PnP, robot poses noised too.
//
// Tolerances. A 9x6 board of 40 mm squares at 0.6-1.1 m, f = 554 px, 54 corners with
// sigma = 0.2 px: the board's tilt (rotation about its in-plane axes) is seen only through
// foreshortening, a corner at L/2 ~ 0.18 m from the centre moving by f (L/2)^2 d / z^2
// ~ 36 d px for a tilt d (rad) at 0.7 m, so PnP's tilt error is ~0.2 / (36 sqrt(54 / 4))
// ~ 1.5e-3 rad ~ 0.1 deg (measured: 0.05-0.6 deg, 0.1-1 mm). With robot noise of
// 0.1 mm and 0.005 deg, 15 stations and +-8..15 deg of joint motion, X comes out to a
// few tenths of a degree and a few mm. The tests assert (a) exact recovery without noise
// (closed forms to 1e-6, refinement to 1e-9), (b) each component's error within 4 of the
// solver's own standard deviations, (c) a loose absolute bound (2 deg, 20 mm: 10x the typical
// error), and (d) over LINEWORK_TRIALS (default 12) seeds, the RMS of error / reported standard
// deviation between 0.5 and 2 (a Monte-Carlo check that the reported uncertainty is honest; with 12
// x 6 samples the ratio's spread is ~10%, so this band only fails for a wrong covariance).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <support/property.hpp>

#include <linework/calibration/hand_eye.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/targets.hpp>

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace ls = linework::sim;
using linework::testing::replay;
using linework::testing::uniform;
using ::testing::HasSubstr;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Noise {
  double pixel_sigma_px = 0.0;
  double robot_translation_sigma_m = 0.0;
  double robot_rotation_sigma_rad = 0.0;
};

struct Scenario {
  lc::HandEyeMode mode;
  Eigen::Isometry3d X_true, Y_true;
  std::vector<lc::HandEyeStation> stations;
};

const lm::Kinematics& kinematics() {
  static const lm::Kinematics kin(lm::loadRobot("models/robots/lw6_boom/robot.yaml"));
  return kin;
}

const lm::PinholeCamera& camera() {
  static const lm::PinholeCamera cam(640, 480, 554.256, 554.256, 319.5, 239.5,
                                     {-0.05, 0.01, 0, 0, 0});
  return cam;
}

const ls::TargetGeometry& board() {
  static const ls::TargetGeometry g = ls::chessboardGeometry({9, 6, 0.04, 0.04});
  return g;
}

/// The board facing the camera, its centre `depth_m` along the optical axis.
Eigen::Isometry3d facingTarget(double depth_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d centre(4 * 0.04, 2.5 * 0.04, 0);
  T.translation() = Eigen::Vector3d(0, 0, depth_m) - T.linear() * centre;
  return T;
}

Eigen::Isometry3d noisyPose(const Eigen::Isometry3d& T, double sr, double st,
                            std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d w(sr * n(rng), sr * n(rng), sr * n(rng));
  const Eigen::Vector3d t(st * n(rng), st * n(rng), st * n(rng));
  return lm::fromRotationVector(t, w) * T;
}

/// Fills T_cam_target (PnP of noisy corners, or exact without pixel noise) and the
/// detections of a station whose true target pose is B.
bool observe(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, const Noise& noise,
             std::mt19937_64& rng, lc::HandEyeStation& s) {
  if (!ls::targetInView(board(), camera(), B, 10.0)) return false;
  std::normal_distribution<double> n(0.0, noise.pixel_sigma_px);
  for (const ls::TargetPoint& p : board().points) {
    const Eigen::Vector2d m = *camera().project(B * p.p_target_m);
    s.points_target_m.push_back(p.p_target_m);
    s.pixels.push_back(noise.pixel_sigma_px > 0 ? Eigen::Vector2d(m.x() + n(rng), m.y() + n(rng))
                                                : m);
  }
  if (noise.pixel_sigma_px > 0) {
    const lc::TargetPoseEstimate e = lc::estimateTargetPose(camera(), s.points_target_m, s.pixels);
    if (!e.ok) return false;
    s.T_cam_target = e.T_cam_target;
  } else {
    s.T_cam_target = B;
  }
  s.T_base_flange =
      noisyPose(A, noise.robot_rotation_sigma_rad, noise.robot_translation_sigma_m, rng);
  return true;
}

/// Joint positions around q0: +-15 deg on the wrist, +-8 deg on the others.
Eigen::VectorXd around(const Eigen::VectorXd& q0, std::mt19937_64& rng) {
  Eigen::VectorXd q = q0;
  for (int j = 0; j < q.size(); ++j) {
    const double range = (j >= 3 ? 15.0 : 8.0) * kDeg;
    q[j] += uniform(rng, -range, range);
  }
  return q;
}

/// Camera on the flange (looking along the flange's z), board fixed in front of it.
Scenario eyeInHand(int count, const Noise& noise, std::mt19937_64& rng) {
  Scenario s{lc::HandEyeMode::kEyeInHand, {}, {}, {}};
  s.X_true = lm::fromRpy(Eigen::Vector3d(0.06, -0.04, 0.09),
                         Eigen::Vector3d(4 * kDeg, -3 * kDeg, 92 * kDeg));
  Eigen::VectorXd q0(6);
  q0 << 0, 20 * kDeg, 10 * kDeg, 0, 50 * kDeg, 0;
  const Eigen::Isometry3d A0 = kinematics().fk(q0, "flange");
  s.Y_true = A0 * s.X_true * facingTarget(0.7);
  for (int attempts = 0; int(s.stations.size()) < count && attempts < 10000; ++attempts) {
    const Eigen::Isometry3d A = kinematics().fk(around(q0, rng), "flange");
    const Eigen::Isometry3d B = lm::inverse(A * s.X_true) * s.Y_true;
    lc::HandEyeStation st;
    if (observe(A, B, noise, rng, st)) s.stations.push_back(st);
  }
  return s;
}

/// The platform's stereo camera (stereo_left, fixed to the base) watching a board held
/// by the flange on a bracket.
Scenario eyeToHand(int count, const Noise& noise, std::mt19937_64& rng) {
  Scenario s{lc::HandEyeMode::kEyeToHand, {}, {}, {}};
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  s.X_true = kinematics().fk(zero, "stereo_left");
  // Arm pose whose flange is nearest to 1.1 m in front of the camera (coarse search).
  const Eigen::Vector3d goal = s.X_true * Eigen::Vector3d(0, 0, 1.1);
  Eigen::VectorXd q0 = zero;
  double best = 1e9;
  std::mt19937_64 search(7);
  for (int k = 0; k < 20000; ++k) {
    Eigen::VectorXd q(6);
    q << uniform(search, -1, 1), uniform(search, -0.5, 1.5), uniform(search, -1, 1.1),
        uniform(search, -1, 1), uniform(search, -1.5, 1.5), uniform(search, -1, 1);
    const double d = (kinematics().fk(q, "flange").translation() - goal).norm();
    if (d < best) {
      best = d;
      q0 = q;
    }
  }
  const Eigen::Isometry3d A0 = kinematics().fk(q0, "flange");
  s.Y_true = lm::inverse(A0) * s.X_true * facingTarget(1.1);  // T_flange_target
  for (int attempts = 0; int(s.stations.size()) < count && attempts < 10000; ++attempts) {
    const Eigen::Isometry3d A = kinematics().fk(around(q0, rng), "flange");
    const Eigen::Isometry3d B = lm::inverse(s.X_true) * A * s.Y_true;
    lc::HandEyeStation st;
    if (observe(A, B, noise, rng, st)) s.stations.push_back(st);
  }
  return s;
}

/// [rotation vector; translation] of T_est T_true^-1 (a perturbation on the left, the
/// convention of the reported standard deviations).
Eigen::Matrix<double, 6, 1> error(const Eigen::Isometry3d& est, const Eigen::Isometry3d& truth) {
  const Eigen::Matrix3d dR = est.linear() * truth.linear().transpose();
  Eigen::Matrix<double, 6, 1> e;
  e << lm::toRotationVector(dR), est.translation() - truth.translation();
  return e;
}

const Noise kNoise{0.2, 1e-4, 0.005 * kDeg};

}  // namespace

TEST(HandEye, NoiseFreeStationsGiveTheTruthWithEveryInitialisation) {
  auto rng = linework::testing::rng();
  for (auto make : {&eyeInHand, &eyeToHand}) {
    const Scenario s = make(12, Noise{}, rng);
    ASSERT_EQ(s.stations.size(), 12u);
    for (lc::HandEyeInit init :
         {lc::HandEyeInit::kTsai, lc::HandEyeInit::kPark, lc::HandEyeInit::kHoraud,
          lc::HandEyeInit::kAndreff, lc::HandEyeInit::kDaniilidis, lc::HandEyeInit::kVisp}) {
      lc::HandEyeOptions o;
      o.mode = s.mode;
      o.init = init;
      const lc::HandEyeSummary r = lc::calibrateHandEye(s.stations, o);
      SCOPED_TRACE(std::string(lc::toString(s.mode)) + " " + std::string(lc::toString(init)));
      ASSERT_TRUE(r.ok()) << r.report();
      // The closed forms are exact on exact data up to their numerics (SVDs of a few
      // 3x3 / 4x4 systems): 1e-6 is loose.
      EXPECT_LE(error(r.X_init, s.X_true).norm(), 1e-6);
      EXPECT_LE(error(r.X, s.X_true).norm(), 1e-9);
      EXPECT_LE(error(r.Y, s.Y_true).norm(), 1e-9);
      EXPECT_LE(r.rms_translation_mm, 1e-6);
    }
  }
}

TEST(HandEye, NoisyStationsWithinReportedUncertaintyBothModes) {
  const int trials = linework::testing::trials(12);
  for (auto make : {&eyeInHand, &eyeToHand}) {
    auto rng = linework::testing::rng();
    double sum_sq_normalised = 0.0;
    int samples = 0;
    for (int t = 0; t < trials; ++t) {
      const Scenario s = make(15, kNoise, rng);
      ASSERT_EQ(s.stations.size(), 15u);
      lc::HandEyeOptions o;
      o.mode = s.mode;
      const lc::HandEyeSummary r = lc::calibrateHandEye(s.stations, o, &camera());
      SCOPED_TRACE(std::string(lc::toString(s.mode)) + " trial " + std::to_string(t) + replay());
      ASSERT_EQ(r.termination, lc::HandEyeTermination::kConverged) << r.report();
      ASSERT_TRUE(r.std_dev_X.has_value());
      const Eigen::Matrix<double, 6, 1> e = error(r.X, s.X_true);
      for (int k = 0; k < 6; ++k) {
        EXPECT_LE(std::abs(e[k]), 4.0 * (*r.std_dev_X)[k]) << "component " << k;
        sum_sq_normalised += std::pow(e[k] / (*r.std_dev_X)[k], 2);
        ++samples;
      }
      EXPECT_LE(e.head<3>().norm(), 2.0 * kDeg);
      EXPECT_LE(e.tail<3>().norm(), 20e-3);
      ASSERT_EQ(r.residuals.size(), 15u);
      EXPECT_GT(r.rms_translation_mm, 0.0);
      ASSERT_TRUE(r.rms_reprojection_px.has_value());
      // The corners' residual norms have RMS sqrt(2) sigma at the truth; the pose-cost
      // solution is not the reprojection optimum and measured 1.2-2.2x that: 4x is a
      // sanity bound.
      EXPECT_LE(*r.rms_reprojection_px, 4 * std::sqrt(2.0) * kNoise.pixel_sigma_px);
    }
    const double ratio = std::sqrt(sum_sq_normalised / samples);
    EXPECT_GT(ratio, 0.5) << lc::toString(make == &eyeInHand ? lc::HandEyeMode::kEyeInHand
                                                             : lc::HandEyeMode::kEyeToHand);
    EXPECT_LT(ratio, 2.0);
  }
}

// With exact robot poses and only pixel noise, the reprojection cost is the maximum
// likelihood estimate: its RMS equals the pixel sigma up to the degrees of freedom used
// (12 + the board's 0 of 15 x 54 x 2 residuals; the estimate of sigma has relative
// spread 1/sqrt(2 x 1620) ~ 2%, so +-15% is safe).
TEST(HandEye, ReprojectionCostRecoversPixelNoise) {
  auto rng = linework::testing::rng();
  const Noise pixels_only{0.2, 0.0, 0.0};
  const Scenario s = eyeInHand(15, pixels_only, rng);
  lc::HandEyeOptions o;
  o.cost = lc::HandEyeCost::kReprojection;
  const lc::HandEyeSummary r = lc::calibrateHandEye(s.stations, o, &camera());
  ASSERT_EQ(r.termination, lc::HandEyeTermination::kConverged) << r.report();
  ASSERT_TRUE(r.rms_reprojection_px.has_value());
  // The RMS is of the corners' 2D residual norms, so its expectation is sqrt(2) sigma.
  const double expected = std::sqrt(2.0) * pixels_only.pixel_sigma_px;
  EXPECT_NEAR(*r.rms_reprojection_px, expected, 0.15 * expected);
  const Eigen::Matrix<double, 6, 1> e = error(r.X, s.X_true);
  for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(e[k]), 4.0 * (*r.std_dev_X)[k]) << k;
  EXPECT_THAT(r.report(), HasSubstr("(eye-in-hand, park init, reprojection cost): converged"));
  // Without a camera the reprojection cost is refused.
  EXPECT_EQ(lc::calibrateHandEye(s.stations, o).termination, lc::HandEyeTermination::kInvalidInput);
}

TEST(HandEye, DegenerateAndInvalidInputSayWhy) {
  auto rng = linework::testing::rng();
  const Scenario s = eyeInHand(6, Noise{}, rng);
  const std::vector<lc::HandEyeStation> two(s.stations.begin(), s.stations.begin() + 2);
  lc::HandEyeSummary r = lc::calibrateHandEye(two);
  EXPECT_EQ(r.termination, lc::HandEyeTermination::kDegenerate);
  EXPECT_EQ(r.message, "hand-eye needs at least 3 stations, got 2");
  EXPECT_FALSE(r.ok());

  // Only joint 6 moves: every relative rotation is about the flange axis.
  std::vector<lc::HandEyeStation> spin;
  Eigen::VectorXd q0(6);
  q0 << 0, 20 * kDeg, 10 * kDeg, 0, 50 * kDeg, 0;
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd q = q0;
    q[5] += (k - 3) * 10 * kDeg;
    const Eigen::Isometry3d A = lm::inverse(kinematics().fk(q, "flange"));
    lc::HandEyeStation st;
    st.T_base_flange = lm::inverse(A);
    st.T_cam_target = lm::inverse(s.X_true) * A * s.Y_true;
    spin.push_back(st);
  }
  r = lc::calibrateHandEye(spin);
  EXPECT_EQ(r.termination, lc::HandEyeTermination::kDegenerate);
  EXPECT_THAT(r.message, HasSubstr("all robot rotations between stations are about parallel axes"));
  EXPECT_THAT(r.report(), HasSubstr("degenerate input"));

  // Pure translations: nothing rotates.
  std::vector<lc::HandEyeStation> slide = spin;
  for (std::size_t k = 0; k < slide.size(); ++k) {
    slide[k].T_base_flange.linear() = spin[0].T_base_flange.linear();
  }
  EXPECT_THAT(lc::calibrateHandEye(slide).message, HasSubstr("fewer than two robot motions"));

  lc::HandEyeOptions bad;
  bad.sigma_translation_m = 0;
  r = lc::calibrateHandEye(s.stations, bad);
  EXPECT_EQ(r.termination, lc::HandEyeTermination::kInvalidInput);
  EXPECT_EQ(r.message, "HandEyeOptions: sigma_translation_m must be finite and > 0, got 0");
  std::vector<lc::HandEyeStation> skewed = s.stations;
  skewed[2].T_cam_target.linear()(0, 0) = 2.0;
  EXPECT_EQ(lc::calibrateHandEye(skewed).message,
            "station 3: T_cam_target is not a rigid transform");
}

TEST(HandEye, TargetPoseFromCorners) {
  auto rng = linework::testing::rng();
  lc::HandEyeStation st;
  const Eigen::Isometry3d B = facingTarget(0.8);
  ASSERT_TRUE(observe(Eigen::Isometry3d::Identity(), B, Noise{}, rng, st));
  const lc::TargetPoseEstimate e = lc::estimateTargetPose(camera(), st.points_target_m, st.pixels);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_LE(error(e.T_cam_target, B).norm(), 1e-8);
  EXPECT_LE(e.rms_px, 1e-6);
  const lc::TargetPoseEstimate few =
      lc::estimateTargetPose(camera(), {st.points_target_m.begin(), st.points_target_m.begin() + 3},
                             {st.pixels.begin(), st.pixels.begin() + 3});
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.message, "a target pose needs at least 4 points, got 3");
}

// End to end on rendered images: the platform camera (eye-to-hand) watches the board on
// the flange; each station is rendered (sim TargetRenderer), detected by the calibration
// module's detector, turned into T_cam_target by PnP and then solved. The rendered
// corners are good to ~0.05 px (sim targets_test), so the stations are ~4x better than
// in the 0.2 px test above; the assertion is the solver's own uncertainty (4 sigma), with
// the detector's error as the only noise.
TEST(HandEye, RenderedEyeToHandStations) {
  auto rng = linework::testing::rng();
  const Scenario s = eyeToHand(10, Noise{}, rng);
  ASSERT_EQ(s.stations.size(), 10u);
  ls::ChessboardSpec spec{9, 6, 0.04, 0.04};
  const auto renderer = std::make_unique<ls::TargetRenderer>(ls::chessboardTexture(spec, 3000.0));
  lc::TargetSpec target;
  target.kind = lc::TargetKind::kChessboard;
  target.cols = 9;
  target.rows = 6;
  target.size_m = 0.04;
  const std::vector<Eigen::Vector3d> points = lc::targetPoints(target);
  std::vector<lc::HandEyeStation> stations;
  for (const lc::HandEyeStation& truth : s.stations) {
    lm::Image image;
    ASSERT_EQ(renderer->render(camera(), truth.T_cam_target, image), ls::RenderStatus::kOk)
        << renderer->lastError();
    const lc::TargetDetection d = lc::detectTarget(image, target);
    ASSERT_TRUE(d.found) << d.message;
    lc::HandEyeStation st{truth.T_base_flange, {}, {}, d.pixels};
    for (int id : d.ids) st.points_target_m.push_back(points[std::size_t(id)]);
    const lc::TargetPoseEstimate pose =
        lc::estimateTargetPose(camera(), st.points_target_m, st.pixels);
    ASSERT_TRUE(pose.ok) << pose.message;
    EXPECT_LT(pose.rms_px, 0.2);
    st.T_cam_target = pose.T_cam_target;
    stations.push_back(st);
  }
  for (lc::HandEyeCost cost : {lc::HandEyeCost::kPose, lc::HandEyeCost::kReprojection}) {
    lc::HandEyeOptions o;
    o.mode = lc::HandEyeMode::kEyeToHand;
    o.cost = cost;
    const lc::HandEyeSummary r = lc::calibrateHandEye(stations, o, &camera());
    ASSERT_EQ(r.termination, lc::HandEyeTermination::kConverged) << r.report();
    std::printf("rendered: %s\n", r.report().c_str());
    const Eigen::Matrix<double, 6, 1> e = error(r.X, s.X_true);
    std::printf("  error of X: %.4f deg, %.3f mm\n", e.head<3>().norm() / kDeg,
                e.tail<3>().norm() * 1e3);
    for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(e[k]), 4.0 * (*r.std_dev_X)[k]) << k;
  }
}
