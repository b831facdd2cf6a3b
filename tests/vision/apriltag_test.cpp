// AprilTag poses with covariance (vision/apriltag.hpp): synthetic corners with seeded
// noise (accuracy and covariance consistency), a rendered tag (detection + pose against
// the renderer's truth), object poses from placed tags, and input validation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>
#include <linework/vision/apriltag.hpp>

#include "support/property.hpp"

namespace lw = linework;
using ::testing::HasSubstr;

namespace {

const lw::models::PinholeCamera kCamera(640, 480, 554.26, 554.26, 319.5, 239.5,
                                        lw::models::Distortion{-0.05, 0.01, 0, 0, 0});

std::array<Eigen::Vector2d, 4> project(const Eigen::Isometry3d& T_cam_tag, double s) {
  const std::array<Eigen::Vector3d, 4> X = {
      Eigen::Vector3d(-s / 2, -s / 2, 0), Eigen::Vector3d(s / 2, -s / 2, 0),
      Eigen::Vector3d(s / 2, s / 2, 0), Eigen::Vector3d(-s / 2, s / 2, 0)};
  std::array<Eigen::Vector2d, 4> px;
  for (int k = 0; k < 4; ++k) px[k] = *kCamera.project(T_cam_tag * X[k]);
  return px;
}

Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& est,
                                      const Eigen::Isometry3d& truth) {
  // tracked.hpp's convention: dt = t_true - t_est, dr with R_true = exp(dr) R_est.
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = truth.translation() - est.translation();
  e.tail<3>() = lw::models::toRotationVector(truth.linear() * est.linear().transpose());
  return e;
}

}  // namespace

TEST(AprilTagPose, CovarianceMatchesTheErrorsOfNoisyCorners) {
  // A 0.1 m tag 0.6 m away, tilted 30 deg (unambiguous). Corners with sigma = 0.3 px of
  // Gaussian noise. If the first-order covariance C is right, e^T C^-1 e is chi-square
  // with 6 degrees of freedom: mean 6, standard deviation sqrt(12) / sqrt(n) for the mean
  // of n trials (0.24 for n = 200); accept 6 +- 1.2 (5 sigma) plus a 10% allowance for the
  // nonlinearity the first-order model ignores.
  auto rng = lw::testing::rng();
  const int n = lw::testing::trials(200);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Isometry3d truth = lw::models::fromRotationVector(
      Eigen::Vector3d(0.05, -0.03, 0.6), Eigen::Vector3d(M_PI + 0.5, 0.1, 0.2));
  lw::vision::AprilTagPoseOptions options;
  options.tag_size_m = 0.1;
  options.corner_sigma_px = 0.3;
  double nees = 0;
  int ok = 0;
  for (int t = 0; t < n; ++t) {
    auto corners = project(truth, 0.1);
    for (auto& c : corners) c += Eigen::Vector2d(noise(rng), noise(rng));
    const auto p = lw::vision::aprilTagPoseFromCorners(7, corners, kCamera, options);
    if (p.pose.status != lw::vision::TrackStatus::kOk) continue;
    ++ok;
    const auto e = poseError(p.pose.T_frame_obj, truth);
    nees += e.dot(p.pose.covariance.ldlt().solve(e));
  }
  ASSERT_GT(ok, n * 9 / 10) << lw::testing::replay();
  nees /= ok;
  EXPECT_NEAR(nees, 6.0, 1.8) << lw::testing::replay();
}

TEST(AprilTagPose, RenderedTagIsFoundAtItsPose) {
  lw::sim::AprilGridSpec spec;
  spec.tag_cols = 1;
  spec.tag_rows = 1;
  spec.tag_size_m = 0.08;
  spec.first_id = 5;
  const auto texture = lw::sim::aprilGridTexture(spec, 4000);
  lw::sim::TargetRenderer renderer(texture);
  // The grid's tag 0 spans (0, 0)-(S, S) of the target frame: the tag frame is at
  // (S/2, S/2, 0).
  Eigen::Isometry3d T_target_tag = Eigen::Isometry3d::Identity();
  T_target_tag.translation() = Eigen::Vector3d(0.04, 0.04, 0);
  const Eigen::Isometry3d T_cam_target = lw::models::fromRotationVector(
      Eigen::Vector3d(-0.05, 0.02, 0.5), Eigen::Vector3d(M_PI - 0.4, 0.0, 0.1));
  lw::models::Image gray;
  ASSERT_EQ(renderer.render(kCamera, T_cam_target, gray), lw::sim::RenderStatus::kOk)
      << renderer.lastError();
  lw::vision::AprilTagPoseOptions options;
  options.tag_size_m = 0.08;
  const auto tags = lw::vision::detectAprilTagPoses(gray, kCamera, options);
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].id, 5);
  EXPECT_EQ(tags[0].pose.status, lw::vision::TrackStatus::kOk);
  const Eigen::Isometry3d truth = T_cam_target * T_target_tag;
  // libapriltag's corners are biased ~0.1-0.2 px on sharp renders (targets.hpp); at 0.5 m
  // with f = 554 px and an 80 mm tag (~90 px) that is <= ~1 mm and ~0.5 deg.
  EXPECT_LT((tags[0].pose.T_frame_obj.translation() - truth.translation()).norm(), 0.003);
  EXPECT_LT(lw::models::rotationDistance(tags[0].pose.T_frame_obj.linear(), truth.linear()),
            1.0 * M_PI / 180);
  EXPECT_LT(tags[0].pose.residual_px, 0.5);

  // The object the tag is mounted on, 0.2 m to the tag's right.
  Eigen::Isometry3d T_obj_tag = Eigen::Isometry3d::Identity();
  T_obj_tag.translation() = Eigen::Vector3d(-0.2, 0, 0);
  const auto object = lw::vision::objectPoseFromTags(tags, {{5, T_obj_tag}});
  ASSERT_TRUE(object.has_value());
  const Eigen::Isometry3d T_cam_obj = truth * T_obj_tag.inverse();
  EXPECT_LT((object->T_frame_obj.translation() - T_cam_obj.translation()).norm(), 0.005);
  EXPECT_FALSE(lw::vision::objectPoseFromTags(tags, {{9, T_obj_tag}}).has_value());
}

TEST(AprilTagPose, RefusesBadInput) {
  std::array<Eigen::Vector2d, 4> corners;
  corners.fill(Eigen::Vector2d(NAN, 1));
  EXPECT_EQ(lw::vision::aprilTagPoseFromCorners(1, corners, kCamera).pose.status,
            lw::vision::TrackStatus::kInvalidInput);
  lw::vision::AprilTagPoseOptions options;
  options.tag_size_m = -1;
  lw::models::Image image{8, 8, 1, std::vector<std::uint8_t>(64, 0), 0.0};
  try {
    lw::vision::detectAprilTagPoses(image, kCamera, options);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("tag_size_m must be > 0"));
  }
}
