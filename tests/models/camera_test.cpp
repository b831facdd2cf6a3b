// Property tests for the pinhole camera model (models/camera.hpp).
//
// Trials: LINEWORK_TRIALS (default 10000 per property), seed LINEWORK_SEED; both are
// printed on failure so a run can be replayed. Tolerances are derived next to each test.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <support/property.hpp>

#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>

namespace lm = linework::models;
using linework::testing::trials;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

using linework::testing::replay;
using linework::testing::uniform;

/// A realistic 640x480 camera. Even trials: a 50-65 deg lens with mild distortion
/// (|k1| <= 0.1); odd trials: a 70-80 deg wide-angle lens with strong barrel
/// distortion (k1 ~ -0.3, k2 ~ 0.1), as OpenCV calibrations of M12 lenses give.
/// Both families are one-to-one well beyond the image: the radial slope
/// 1 + 3 k1 u + 5 k2 u^2 + 7 k3 u^3 (u = r^2) stays > 0.18 (narrow, u <= 1.85) and
/// > 0.35 (wide, k2 >= 0.45 k1^2 + margin, u <= 6), so every in-image pixel unprojects.
/// ProjectThenUnprojectRecoversTheRay checks that precondition on every sample.
lm::PinholeCamera randomCamera(std::mt19937_64& rng, int trial) {
  const bool wide = trial % 2 == 1;
  const double fx = wide ? uniform(rng, 380, 450) : uniform(rng, 500, 700);
  const double fy = fx * uniform(rng, 0.99, 1.01);
  lm::Distortion d;
  d.k1 = wide ? uniform(rng, -0.3, -0.2) : uniform(rng, -0.1, 0.05);
  d.k2 = wide ? uniform(rng, 0.07, 0.12) : uniform(rng, -0.01, 0.03);
  d.p1 = uniform(rng, -1e-3, 1e-3);
  d.p2 = uniform(rng, -1e-3, 1e-3);
  d.k3 = wide ? uniform(rng, -0.001, 0.001) : uniform(rng, -0.002, 0.002);
  return lm::PinholeCamera(640, 480, fx, fy, 319.5 + uniform(rng, -15, 15),
                           239.5 + uniform(rng, -15, 15), d);
}

// A point 0.2-30 m in front of the camera within a +-45 x +-39 deg cone.
Eigen::Vector3d randomPointInFront(std::mt19937_64& rng) {
  const Eigen::Vector2d normalized(uniform(rng, -1.0, 1.0), uniform(rng, -0.8, 0.8));
  return uniform(rng, 0.2, 30.0) * normalized.homogeneous();
}

Eigen::Vector2d randomPixelInImage(std::mt19937_64& rng, const lm::PinholeCamera& cam) {
  return {uniform(rng, -0.5, cam.width() - 0.5), uniform(rng, -0.5, cam.height() - 0.5)};
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Runs `f` and returns the std::invalid_argument message ("" if nothing was thrown).
std::string invalidArgumentMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

lm::PinholeCamera nominalCamera(lm::Distortion d = {}) {
  return lm::PinholeCamera(640, 480, 554.2562584220407, 554.2562584220407, 319.5, 239.5, d);
}

}  // namespace

// Pixel -> ray -> pixel over the whole image. undistort() stops only when the forward
// residual |K distort(x) - pixel| <= tolerance_px (1e-9 px), so re-projecting the ray
// must land within that, plus the rounding of re-projection: the ray is scaled by
// 1/|(x,y,1)| and divided back by z, a few relative eps on pixel values < 1000,
// i.e. ~1e-13 px. Bound: tolerance_px + 1e-11 px.
TEST(PinholeCamera, UnprojectThenProjectRoundTripOverTheImage) {
  auto rng = linework::testing::rng();
  const lm::UndistortOptions options;
  const double tol_px = options.tolerance_px + 1e-11;
  int max_iterations_seen = 0;
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto cam = randomCamera(rng, i);
    const Eigen::Vector2d pixel = randomPixelInImage(rng, cam);
    const auto ray = cam.unproject(pixel, options);
    ASSERT_TRUE(ray.converged()) << "trial " << i << " pixel " << pixel.transpose() << ": "
                                 << ray.summary.message() << replay();
    ASSERT_NEAR(ray.ray_cam.norm(), 1.0, 4 * kEps);
    ASSERT_GT(ray.ray_cam.z(), 0.0);
    ASSERT_LE(ray.summary.residual_px, options.tolerance_px);
    max_iterations_seen = std::max(max_iterations_seen, ray.summary.iterations);
    // Any point along the ray projects to the pixel (depth does not matter).
    const auto back = cam.project(uniform(rng, 0.2, 50.0) * ray.ray_cam);
    ASSERT_TRUE(back.has_value());
    ASSERT_LE((*back - pixel).norm(), tol_px) << "trial " << i << replay();
  }
  // Newton converges quadratically: realistic lenses need a handful of iterations.
  EXPECT_LE(max_iterations_seen, 10);
}

// Point -> pixel -> ray. The ray error comes from the pixel residual r <= tolerance_px
// mapped back through the model: delta_normalized <= |J_d^-1| r / min(fx, fy), and the
// angle between rays is at most delta_normalized. Plus rounding (~1e-15 rad).
TEST(PinholeCamera, ProjectThenUnprojectRecoversTheRay) {
  auto rng = linework::testing::rng(7);
  const lm::UndistortOptions options;
  int tested = 0;
  for (int i = 0, n = trials(10000); tested < n; ++i) {
    const auto cam = randomCamera(rng, i);
    // Up to 1.8x the ideal half-image: barrel lenses see beyond the undistorted frame.
    const Eigen::Vector2d normalized(uniform(rng, -1.8, 1.8) * 320 / cam.fx(),
                                     uniform(rng, -1.8, 1.8) * 240 / cam.fy());
    const Eigen::Vector3d p_cam = uniform(rng, 0.2, 50.0) * normalized.homogeneous();
    const auto pixel = cam.project(p_cam);
    ASSERT_TRUE(pixel.has_value());
    if (!cam.inImage(*pixel)) continue;
    ++tested;
    // Precondition of the camera families: whatever lands in the image is on the
    // principal (invertible) branch of the distortion.
    ASSERT_TRUE(cam.isDistortionInvertibleAt(normalized)) << "trial " << i << replay();
    const auto ray = cam.unproject(*pixel, options);
    ASSERT_TRUE(ray.converged()) << "trial " << i << ": " << ray.summary.message() << replay();
    const double inverse_gain = cam.distortJacobian(normalized).inverse().norm();
    const double bound = inverse_gain * options.tolerance_px / std::min(cam.fx(), cam.fy()) + 1e-14;
    ASSERT_LE(angleBetween(ray.ray_cam, p_cam), bound) << "trial " << i << replay();
    ASSERT_LE((ray.normalized - normalized).norm(), bound * 3) << "trial " << i << replay();
  }
}

TEST(PinholeCamera, NoDistortionUndistortsExactlyInZeroIterations) {
  const auto cam = nominalCamera();
  const Eigen::Vector2d pixel(100.25, 400.75);
  const auto u = cam.undistort(pixel);
  EXPECT_TRUE(u.summary.converged());
  EXPECT_EQ(u.summary.iterations, 0);
  EXPECT_EQ(u.summary.residual_px, 0.0);
  EXPECT_LT((u.pixel - pixel).norm(), 1e-12);
  EXPECT_LT(
      (u.normalized - Eigen::Vector2d((100.25 - 319.5) / cam.fx(), (400.75 - 239.5) / cam.fy()))
          .norm(),
      1e-15);
}

TEST(PinholeCamera, FrameAndPixelConventions) {
  const auto cam = nominalCamera({-0.05, 0.01, 0, 0, 0});
  // The optical axis hits the principal point; x right -> u grows, y down -> v grows.
  EXPECT_LT((*cam.project({0, 0, 2}) - Eigen::Vector2d(319.5, 239.5)).norm(), 1e-12);
  EXPECT_GT(cam.project({0.1, 0, 1})->x(), 319.5);
  EXPECT_GT(cam.project({0, 0.1, 1})->y(), 239.5);
  const auto axis = cam.unproject({319.5, 239.5});
  EXPECT_TRUE(axis.converged());
  EXPECT_LT((axis.ray_cam - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  // Pixel (0, 0) is the centre of the top-left pixel: the image spans [-0.5, w - 0.5).
  EXPECT_TRUE(cam.inImage({-0.5, -0.5}));
  EXPECT_TRUE(cam.inImage({639.49, 479.49}));
  EXPECT_FALSE(cam.inImage({639.5, 0}));
  EXPECT_FALSE(cam.inImage({0, 479.5}));
  EXPECT_FALSE(cam.inImage({-0.51, 0}));
  EXPECT_FALSE(cam.inImage({std::nan(""), 0}));
  // 60 deg horizontal field of view: a ray at 30 deg hits the image edge without distortion.
  const auto edge = nominalCamera().project({std::tan(M_PI / 6), 0, 1});
  EXPECT_NEAR(edge->x(), 639.5, 1e-9);
}

TEST(PinholeCamera, IntrinsicVectorRoundTrip) {
  const auto cam = nominalCamera({-0.05, 0.01, 1e-4, -2e-4, 1e-3});
  const auto v = cam.intrinsics();
  EXPECT_EQ(v[0], cam.fx());
  EXPECT_EQ(v[4], -0.05);
  EXPECT_EQ(v[6], 1e-4);
  EXPECT_EQ(v[8], 1e-3);
  EXPECT_EQ(lm::PinholeCamera::fromIntrinsics(640, 480, v).intrinsics(), v);
  Eigen::Matrix3d K;
  K << cam.fx(), 0, 319.5, 0, cam.fy(), 239.5, 0, 0, 1;
  EXPECT_EQ(cam.cameraMatrix(), K);
}

// d pixel / d point against central differences. Step h = 1e-5 |p|. Truncation error
// of a central difference is h^2 f'''/6; for u ~ fx X/Z, f''' / f' ~ 6/Z^2 (and the
// distortion polynomial's derivatives are O(1) on this range), so the relative error
// is ~ (h/Z)^2 ~ 1e-10 (times |p|/Z <= 1.6). Rounding error is ~ eps |u| / h
// ~ 2e-16 * 1000 / (1e-5 * 0.2) ~ 1e-7 / |p| px/m against entries of ~fx/Z >= 10 px/m.
// Tolerance 1e-6 * (1 + max|J|) covers both by >= 10x; a wrong or missing term
// (even a tangential one, p ~ 1e-3) is off by >= 1e-3 |J|.
TEST(PinholeCamera, PointJacobianMatchesCentralDifferences) {
  auto rng = linework::testing::rng(11);
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto cam = randomCamera(rng, i);
    const Eigen::Vector3d p_cam = randomPointInFront(rng);
    const auto jac = cam.projectWithJacobians(p_cam);
    ASSERT_TRUE(jac.has_value());
    ASSERT_EQ(jac->pixel, *cam.project(p_cam));
    const double h = 1e-5 * p_cam.norm();
    Eigen::Matrix<double, 2, 3> numeric;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[j] = h;
      numeric.col(j) = (*cam.project(p_cam + step) - *cam.project(p_cam - step)) / (2 * h);
    }
    const double tol = 1e-6 * (1.0 + jac->d_pixel_d_point.cwiseAbs().maxCoeff());
    ASSERT_LE((numeric - jac->d_pixel_d_point).cwiseAbs().maxCoeff(), tol)
        << "trial " << i << "\nanalytic\n"
        << jac->d_pixel_d_point << "\nnumeric\n"
        << numeric << replay();
  }
}

// d pixel / d [fx fy cx cy k1 k2 p1 p2 k3] against central differences. The pixel is
// affine in each intrinsic taken alone (u = fx x_d + cx, x_d affine in every k and p),
// so a central difference has no truncation error at all; only rounding remains,
// ~ 4 eps |u| / h <= 4 * 2.2e-16 * 1000 / 1e-3 ~ 1e-9 px with h = 1e-3 max(1, |theta|).
// Tolerance 1e-7: 100x margin; a wrong term is off by >= ~1e-3.
TEST(PinholeCamera, IntrinsicJacobianMatchesCentralDifferences) {
  auto rng = linework::testing::rng(13);
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto cam = randomCamera(rng, i);
    const Eigen::Vector3d p_cam = randomPointInFront(rng);
    const auto jac = cam.projectWithJacobians(p_cam);
    ASSERT_TRUE(jac.has_value());
    const auto theta = cam.intrinsics();
    Eigen::Matrix<double, 2, 9> numeric;
    for (int j = 0; j < 9; ++j) {
      const double h = 1e-3 * std::max(1.0, std::abs(theta[j]));
      auto plus = theta, minus = theta;
      plus[j] += h;
      minus[j] -= h;
      const auto cam_plus = lm::PinholeCamera::fromIntrinsics(640, 480, plus);
      const auto cam_minus = lm::PinholeCamera::fromIntrinsics(640, 480, minus);
      numeric.col(j) = (*cam_plus.project(p_cam) - *cam_minus.project(p_cam)) / (2 * h);
    }
    ASSERT_LE((numeric - jac->d_pixel_d_intrinsics).cwiseAbs().maxCoeff(), 1e-7)
        << "trial " << i << "\nanalytic\n"
        << jac->d_pixel_d_intrinsics << "\nnumeric\n"
        << numeric << replay();
  }
}

// distortJacobian against central differences, h = 1e-6: distort() is a polynomial of
// degree 7 with O(1) coefficients on |x| <= 1.3, so truncation ~h^2 * O(10) ~ 1e-11 and
// rounding ~eps / h ~ 2e-10. Tolerance 1e-8.
TEST(PinholeCamera, DistortJacobianMatchesCentralDifferences) {
  auto rng = linework::testing::rng(17);
  const double h = 1e-6;
  for (int i = 0, n = trials(10000); i < n; ++i) {
    const auto cam = randomCamera(rng, i);
    const Eigen::Vector2d x(uniform(rng, -1.0, 1.0), uniform(rng, -0.8, 0.8));
    Eigen::Matrix2d numeric;
    numeric.col(0) =
        (cam.distort(x + Eigen::Vector2d(h, 0)) - cam.distort(x - Eigen::Vector2d(h, 0))) / (2 * h);
    numeric.col(1) =
        (cam.distort(x + Eigen::Vector2d(0, h)) - cam.distort(x - Eigen::Vector2d(0, h))) / (2 * h);
    ASSERT_LE((numeric - cam.distortJacobian(x)).cwiseAbs().maxCoeff(), 1e-8)
        << "trial " << i << replay();
  }
}

TEST(PinholeCamera, PointsBehindOrOnTheCameraPlaneDoNotProject) {
  const auto cam = nominalCamera({-0.05, 0.01, 0, 0, 0});
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, 0.2, 0), Eigen::Vector3d(0.1, 0.2, -1),
        Eigen::Vector3d(0, 0, -1e-300), Eigen::Vector3d(0, 0, std::nan("")),
        Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 1),
        Eigen::Vector3d(1, 0, 1e-300)}) {
    EXPECT_FALSE(cam.project(p).has_value()) << p.transpose();
    EXPECT_FALSE(cam.projectWithJacobians(p).has_value()) << p.transpose();
  }
  // Just in front still projects (far outside the image).
  const auto near = cam.project({0.001, 0, 1e-6});
  ASSERT_TRUE(near.has_value());
  EXPECT_FALSE(cam.inImage(*near));
}

// Barrel distortion k1 = -0.5: r -> r (1 - 0.5 r^2) peaks at r = sqrt(2/3) ~ 0.816 with
// value ~0.544. The image corner of a fx = 500 camera is at distorted radius ~0.8, which
// no undistorted point reaches: undistortion must say so, not return a point.
TEST(PinholeCamera, UndistortionWithoutPreimageIsReportedAsNotConverged) {
  const lm::PinholeCamera cam(640, 480, 500, 500, 319.5, 239.5, {-0.5, 0, 0, 0, 0});
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(639, 479)}) {
    const auto u = cam.undistort(corner);
    EXPECT_FALSE(u.summary.converged()) << corner.transpose();
    if (u.summary.termination == lm::UndistortTermination::kNotInvertible) {
      // Newton may find the far preimage (r ~ 1.74 on the opposite side, where the
      // radial factor 1 - 0.5 r^2 is negative): an exact solution, but on the fold.
      EXPECT_FALSE(cam.isDistortionInvertibleAt(u.normalized));
      EXPECT_GT(u.normalized.norm(), std::sqrt(2.0));
      const Eigen::Vector2d towards_corner = corner - Eigen::Vector2d(319.5, 239.5);
      EXPECT_LT(u.normalized.dot(towards_corner), 0.0);
    } else {
      EXPECT_TRUE(u.summary.termination == lm::UndistortTermination::kNoProgress ||
                  u.summary.termination == lm::UndistortTermination::kMaxIterations)
          << u.summary.message();
      EXPECT_GT(u.summary.residual_px, 1.0);
    }
    EXPECT_FALSE(cam.unproject(corner).converged());
  }
  EXPECT_TRUE(cam.isDistortionInvertibleAt({0.5, 0.0}));
  EXPECT_TRUE(cam.isDistortionInvertibleAt({0.57, 0.57}));  // r = 0.806 < 0.816
  EXPECT_FALSE(cam.isDistortionInvertibleAt({0.0, 0.83}));  // just past the fold
  EXPECT_FALSE(cam.isDistortionInvertibleAt({0.9, 0.1}));
  // The centre of the same camera is fine.
  EXPECT_TRUE(cam.unproject({319.5, 239.5}).converged());
}

// k1 = 1, k2 = -1: r -> r + r^3 - r^5 rises to ~1.04 at r ~ 0.916 and falls back, so
// the distorted radius 1 has two preimages, r ~ 0.82 and r = 1. Newton starts at
// x = x_d = 1, which is already an exact (residual 0) solution on the folded branch:
// that must be reported as not invertible, not as converged.
TEST(PinholeCamera, SolutionOnTheFoldedBranchIsReportedAsNotInvertible) {
  const lm::PinholeCamera cam(640, 480, 300, 300, 319.5, 239.5, {1.0, -1.0, 0, 0, 0});
  const auto u = cam.undistort({319.5 + 300.0, 239.5});
  EXPECT_EQ(u.summary.termination, lm::UndistortTermination::kNotInvertible) << u.summary.message();
  EXPECT_FALSE(u.summary.converged());
  EXPECT_NEAR(u.summary.residual_px, 0.0, 1e-9);
  EXPECT_FALSE(cam.isDistortionInvertibleAt({1.0, 0.0}));
  EXPECT_TRUE(cam.isDistortionInvertibleAt({0.82, 0.0}));
}

TEST(PinholeCamera, IterationLimitIsReported) {
  const auto cam = nominalCamera({-0.3, 0.1, 0, 0, 0});
  lm::UndistortOptions options;
  options.max_iterations = 1;
  const auto u = cam.undistort({10, 10}, options);
  EXPECT_EQ(u.summary.termination, lm::UndistortTermination::kMaxIterations);
  EXPECT_EQ(u.summary.iterations, 1);
  EXPECT_GT(u.summary.residual_px, options.tolerance_px);
  // With the defaults the same pixel converges.
  EXPECT_TRUE(cam.undistort({10, 10}).summary.converged());
}

TEST(PinholeCamera, NonFinitePixelIsInvalidInput) {
  const auto cam = nominalCamera({-0.05, 0.01, 0, 0, 0});
  const auto u = cam.unproject({std::nan(""), 3});
  EXPECT_EQ(u.summary.termination, lm::UndistortTermination::kInvalidInput);
  EXPECT_FALSE(u.converged());
}

TEST(PinholeCamera, InvalidOptionsThrow) {
  const auto cam = nominalCamera();
  lm::UndistortOptions options;
  options.tolerance_px = 0;
  std::string why;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_EQ(why, "tolerance_px must be finite and > 0, got 0");
  EXPECT_EQ(invalidArgumentMessage([&] {
              cam.undistort({1, 1}, options);
            }),
            "UndistortOptions: tolerance_px must be finite and > 0, got 0");
  options = {};
  options.max_iterations = 0;
  EXPECT_EQ(invalidArgumentMessage([&] {
              cam.unproject({1, 1}, options);
            }),
            "UndistortOptions: max_iterations must be >= 1, got 0");
  EXPECT_TRUE(lm::UndistortOptions{}.isValid());
}

TEST(PinholeCamera, ValidationNamesTheParameterAndValue) {
  const auto make = [](int w, int h, double fx, double fy, double cx, double cy,
                       lm::Distortion d = {}) {
    return [=] { lm::PinholeCamera(w, h, fx, fy, cx, cy, d); };
  };
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 500, 319.5, 239.5)), "");
  EXPECT_EQ(invalidArgumentMessage(make(0, 480, 500, 500, 319.5, 239.5)),
            "PinholeCamera: width_px must be > 0, got 0");
  EXPECT_EQ(invalidArgumentMessage(make(640, -4, 500, 500, 319.5, 239.5)),
            "PinholeCamera: height_px must be > 0, got -4");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, -1, 500, 319.5, 239.5)),
            "PinholeCamera: fx_px must be finite and > 0, got -1");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 0, 319.5, 239.5)),
            "PinholeCamera: fy_px must be finite and > 0, got 0");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, std::nan(""), 500, 319.5, 239.5)),
            "PinholeCamera: fx_px must be finite and > 0, got nan");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 500, 5000, 239.5)),
            "PinholeCamera: cx_px must be finite and in [-640, 1280], got 5000");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 500, 319.5, -480.5)),
            "PinholeCamera: cy_px must be finite and in [-480, 960], got -480.5");
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 500, 319.5, 239.5,
                                        {0, std::numeric_limits<double>::infinity(), 0, 0, 0})),
            "PinholeCamera: distortion k2 must be finite, got inf");
  EXPECT_EQ(
      invalidArgumentMessage(make(640, 480, 500, 500, 319.5, 239.5, {0, 0, 0, std::nan(""), 0})),
      "PinholeCamera: distortion p2 must be finite, got nan");
  // A generous principal-point bound: anywhere on the image extended by its size.
  EXPECT_EQ(invalidArgumentMessage(make(640, 480, 500, 500, -640, 960)), "");
}

TEST(StereoRig, BaselineAndInverse) {
  lm::StereoRig rig{nominalCamera(), nominalCamera(), Eigen::Isometry3d::Identity()};
  rig.T_left_right = lm::fromRpy({0.3, 0.0, 0.0}, {0.0, 0.01, 0.0});
  EXPECT_NEAR(rig.baselineMetres(), 0.3, 1e-15);
  // The right camera centre, in the left frame, is the translation of T_left_right.
  EXPECT_LT((rig.T_left_right * Eigen::Vector3d::Zero() - Eigen::Vector3d(0.3, 0, 0)).norm(),
            1e-15);
  EXPECT_TRUE((rig.T_right_left() * rig.T_left_right).matrix().isIdentity(1e-15));
}
