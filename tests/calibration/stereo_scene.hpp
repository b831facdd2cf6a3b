// A simulated stereo calibration scene shared by the calibration tests and the
// calibration benchmark: a true rig (the lw6_boom pair, made slightly different from the
// nominal one), a sweep of board poses both cameras see, and the corners either
// projected exactly (plus seeded Gaussian noise) or detected in images rendered by the
// simulator.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <linework/calibration/stereo_calibration.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>

namespace linework::testing {

/// The truth: two different 1280 x 960 cameras with the lw6_boom pair's 60 degree field
/// of view and its lens model (radial k1, k2; no tangential terms, k3 = 0), focal lengths,
/// principal points and distortion differing from each other and from the nominal pair;
/// a 0.30 m baseline with a small rotation.
inline models::StereoRig trueRig() {
  models::PinholeCamera left(1280, 960, 1112.0, 1107.0, 642.6, 476.4,
                             models::Distortion{-0.05, 0.012, 0.0, 0.0, 0.0});
  models::PinholeCamera right(1280, 960, 1104.8, 1103.8, 635.8, 483.2,
                              models::Distortion{-0.047, 0.009, 0.0, 0.0, 0.0});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.010, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(-0.020, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.005, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.30, 0.002, -0.001);
  return {left, right, T};
}

/// The calibration model that matches the truth's lens (k1, k2 only).
inline calibration::CalibrationOptions sceneOptions() {
  calibration::CalibrationOptions o;
  o.fix_k3 = true;
  o.fix_tangential = true;
  return o;
}

inline sim::ChessboardSpec sceneBoard() {
  sim::ChessboardSpec s;  // 11 x 8 inner corners (colour-asymmetric), 30 mm squares
  s.inner_cols = 11;
  s.inner_rows = 8;
  s.square_m = 0.03;
  s.margin_m = 0.03;
  return s;
}

inline calibration::TargetSpec sceneTarget() {
  return calibration::parseTargetSpec("chessboard:11x8:0.03");
}

/// A symmetric circle grid of the chessboard's extent: 12 x 9 circles of 15 mm at 30 mm.
inline sim::CircleGridSpec sceneCircleBoard() {
  sim::CircleGridSpec s;
  s.cols = 12;
  s.rows = 9;
  s.spacing_m = 0.03;
  s.diameter_m = 0.015;
  s.margin_m = 0.03;
  return s;
}

inline calibration::TargetSpec sceneCircleTarget() {
  return calibration::parseTargetSpec("circles:12x9:0.03:0.015");
}

/// `count` board poses T_left_target with the whole board in view of both cameras,
/// spread over the left image (3 x 3 regions), tilted up to 40 degrees (OpenCV's classic
/// detector starts missing boards beyond ~45), 0.65-1.3 m away (the stereo overlap of a
/// 0.3 m baseline keeps the board this far).
inline std::vector<Eigen::Isometry3d> scenePoses(
    const models::StereoRig& rig, int count, std::uint64_t seed,
    const sim::TargetGeometry& g = sim::chessboardGeometry(sceneBoard())) {
  sim::SweepOptions o;
  o.count = 4 * count;
  o.max_tilt_deg = 40;
  o.max_roll_deg = 25;
  o.min_distance_m = 0.65;
  o.max_distance_m = 1.3;
  o.border_px = 16;
  o.seed = seed;
  const sim::SweepSummary sweep = sim::generateSweep(g, rig.left, o);
  std::vector<Eigen::Isometry3d> out;
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  for (const auto& p : sweep.poses) {
    if (static_cast<int>(out.size()) == count) break;
    if (sim::targetInView(g, rig.right, T_right_left * p.T_cam_target, 16.0))
      out.push_back(p.T_cam_target);
  }
  return out;
}

/// `count` close-up poses T_cam_target for one camera alone: the board spans 35-75% of
/// the image (SweepOptions' automatic distances), tilted up to 50 degrees.
inline std::vector<Eigen::Isometry3d> closeUpPoses(const models::PinholeCamera& camera, int count,
                                                   std::uint64_t seed) {
  sim::SweepOptions o;
  o.count = count;
  o.max_tilt_deg = 50;
  o.max_roll_deg = 25;
  o.border_px = 8;
  o.seed = seed;
  std::vector<Eigen::Isometry3d> out;
  for (const auto& p : sim::generateSweep(sim::chessboardGeometry(sceneBoard()), camera, o).poses)
    out.push_back(p.T_cam_target);
  return out;
}

/// Exact projections of every corner plus N(0, sigma^2) per coordinate.
inline calibration::TargetDetection projectCorners(const models::PinholeCamera& camera,
                                                   const Eigen::Isometry3d& T_cam_target,
                                                   double sigma_px, std::mt19937_64& rng) {
  const auto points = calibration::targetPoints(sceneTarget());
  std::normal_distribution<double> n(0.0, sigma_px);
  calibration::TargetDetection d;
  d.found = true;
  d.image_width = camera.width();
  d.image_height = camera.height();
  for (size_t i = 0; i < points.size(); ++i) {
    const auto px = camera.project(T_cam_target * points[i]);
    d.ids.push_back(static_cast<int>(i));
    d.pixels.push_back(*px + Eigen::Vector2d(n(rng), n(rng)));
  }
  return d;
}

inline std::vector<calibration::CalibrationView> syntheticViews(
    const models::StereoRig& rig, const std::vector<Eigen::Isometry3d>& poses, double sigma_px,
    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<calibration::CalibrationView> views;
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  for (size_t i = 0; i < poses.size(); ++i) {
    calibration::CalibrationView v;
    v.name = "pair " + std::to_string(i);
    v.left = projectCorners(rig.left, poses[i], sigma_px, rng);
    v.right = projectCorners(rig.right, T_right_left * poses[i], sigma_px, rng);
    views.push_back(v);
  }
  return views;
}

/// Single-camera views (the other detection not found): close-ups for camera 0 (left) or 1.
inline std::vector<calibration::CalibrationView> syntheticSingleViews(
    const models::PinholeCamera& camera, int which, const std::vector<Eigen::Isometry3d>& poses,
    double sigma_px, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<calibration::CalibrationView> views;
  for (size_t i = 0; i < poses.size(); ++i) {
    calibration::CalibrationView v;
    v.name = std::string(which == 0 ? "left" : "right") + " close-up " + std::to_string(i);
    (which == 0 ? v.left : v.right) = projectCorners(camera, poses[i], sigma_px, rng);
    views.push_back(v);
  }
  return views;
}

/// Renders the board for both cameras at each pose (TargetRenderer), detects it with the
/// calibration module's detector and adds N(0, sigma^2) to every detected coordinate.
/// Pairs where either detection fails are left out (and counted in *missed).
/// The same for any target: its texture and the calibration module's spec of it.
inline std::vector<calibration::CalibrationView> renderedViews(
    const models::StereoRig& rig, const std::vector<Eigen::Isometry3d>& poses, double sigma_px,
    std::uint64_t seed, int* missed, const sim::TargetTexture& texture,
    const calibration::TargetSpec& target);

inline std::vector<calibration::CalibrationView> renderedViews(
    const models::StereoRig& rig, const std::vector<Eigen::Isometry3d>& poses, double sigma_px,
    std::uint64_t seed, int* missed = nullptr) {
  return renderedViews(rig, poses, sigma_px, seed, missed,
                       sim::chessboardTexture(sceneBoard(), 4000.0), sceneTarget());
}

inline std::vector<calibration::CalibrationView> renderedViews(
    const models::StereoRig& rig, const std::vector<Eigen::Isometry3d>& poses, double sigma_px,
    std::uint64_t seed, int* missed, const sim::TargetTexture& texture,
    const calibration::TargetSpec& target) {
  sim::TargetRenderer renderer(texture);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sigma_px);
  std::vector<calibration::CalibrationView> views;
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  if (missed) *missed = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    models::Image left, right;
    if (renderer.render(rig.left, poses[i], left) != sim::RenderStatus::kOk ||
        renderer.render(rig.right, T_right_left * poses[i], right) != sim::RenderStatus::kOk) {
      throw std::runtime_error("render failed: " + renderer.lastError());
    }
    calibration::CalibrationView v;
    v.name = "pair " + std::to_string(i);
    v.left = calibration::detectTarget(left, target);
    v.right = calibration::detectTarget(right, target);
    if (!v.left.found || !v.right.found) {
      if (missed) ++*missed;
      continue;
    }
    for (auto* d : {&v.left, &v.right})
      for (auto& p : d->pixels) p += Eigen::Vector2d(n(rng), n(rng));
    views.push_back(v);
  }
  return views;
}

}  // namespace linework::testing
