// Pose refinement of a static object on one stereo frame (see pose_refinement.hpp).
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/vision/pose_refinement.hpp>

namespace linework::vision {

namespace {

constexpr double kDeg = M_PI / 180.0;

std::string fmt(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, value);
  return buf;
}

bool rigidPose(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() &&
         (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

// Translation and geodesic rotation (deg) between two poses.
std::pair<double, double> poseDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return {(a.translation() - b.translation()).norm(),
          models::rotationDistance(a.linear(), b.linear()) / kDeg};
}

// Steps 2-4 with one schedule of moving-edge ranges, from T (after step 1).
PoseRefinementResult attempt(const models::StereoRig& rig, const models::StereoFrame& frame,
                             const std::string& cao_file, const Eigen::Isometry3d& T_left_obj_prior,
                             Eigen::Isometry3d T, const std::vector<int>& stages,
                             const TrackerOptions& base, const PoseRefinementOptions& options,
                             PoseRefinementResult result) {
  PoseRefinementSummary& sum = result.summary;
  TrackedPose& pose = result.pose;
  const auto refuse = [&](TrackStatus status, const std::string& text) {
    sum.status = status;
    sum.message = text;
    pose.status = status;
    return result;
  };
  // Step 2: coarse to fine, then step 3 (the last stage again with the sub-pixel refinement).
  TrackDiagnostics diag;
  const int n_stages = static_cast<int>(stages.size());
  for (int stage = 0; stage <= n_stages; ++stage) {
    const bool final_stage = stage == n_stages;
    TrackerOptions o = base;
    o.me.range_px = stages[final_stage ? n_stages - 1 : stage];
    o.refine.enabled = final_stage && options.tracker.refine.enabled;
    ModelTracker tracker(rig, cao_file, o);
    pose.object = tracker.objectName();
    sum.converged = false;
    for (int round = 0; round < options.max_rounds_per_stage; ++round) {
      const TrackedPose p = tracker.initFromPose(frame, T);
      diag = tracker.diagnostics();
      ++sum.rounds;
      if (p.status == TrackStatus::kInvalidInput) return refuse(p.status, diag.message);
      if (p.status != TrackStatus::kOk) {
        pose.T_frame_obj = p.T_frame_obj;
        return refuse(TrackStatus::kLost, "stage " + std::to_string(stage + 1) + " (range " +
                                              std::to_string(o.me.range_px) +
                                              " px): " + diag.message);
      }
      const auto [dt, dr] = poseDistance(p.T_frame_obj, T);
      T = p.T_frame_obj;
      // Diverging (beyond the prior's error bound): stop this schedule now.
      if (const auto [ot, orr] = poseDistance(T, T_left_obj_prior);
          ot > options.max_prior_translation_m || orr > options.max_prior_rotation_deg) {
        pose.T_frame_obj = T;
        sum.prior_offset_m = ot;
        sum.prior_offset_deg = orr;
        return refuse(TrackStatus::kLost,
                      "stage " + std::to_string(stage + 1) + " (range " +
                          std::to_string(o.me.range_px) + " px) diverged: " + fmt(ot * 1e3, 1) +
                          " mm / " + fmt(orr, 2) + " deg from the prior (limits " +
                          fmt(options.max_prior_translation_m * 1e3, 1) + " mm / " +
                          fmt(options.max_prior_rotation_deg, 2) + " deg) with " +
                          std::to_string(diag.edge_features) + " moving edges");
      }
      pose.covariance = p.covariance;
      pose.residual_px = p.residual_px;
      sum.last_step_m = dt;
      sum.last_step_deg = dr;
      if (dt < options.converged_translation_m && dr < options.converged_rotation_deg) {
        sum.converged = true;
        break;
      }
    }
  }
  // Step 3b: the rotation from each camera alone (see the header: insensitive to the
  // focal-length errors that tilt the stereo depth), averaged; the translation stays.
  if (options.rotation_from_mono && sum.converged) {
    TrackerOptions o = base;
    o.me.range_px = stages.back();
    std::vector<Eigen::Quaterniond> q;
    const Eigen::Isometry3d T_right_left = rig.T_left_right.inverse();
    for (int c = 0; c < 2; ++c) {
      const models::PinholeCamera& cam = c == 0 ? rig.left : rig.right;
      const models::Image& image = c == 0 ? frame.left : frame.right;
      const Eigen::Isometry3d T_c_left = c == 0 ? Eigen::Isometry3d::Identity() : T_right_left;
      ModelTracker mono(cam, cao_file, o);
      Eigen::Isometry3d Tc = T_c_left * T;
      bool converged = false;
      for (int round = 0; round < options.max_rounds_per_stage; ++round) {
        const TrackedPose p = mono.initFromPose(image, Tc);
        ++sum.rounds;
        if (p.status != TrackStatus::kOk) break;
        const auto [dt, dr] = poseDistance(p.T_frame_obj, Tc);
        Tc = p.T_frame_obj;
        if (dt < options.converged_translation_m && dr < options.converged_rotation_deg) {
          converged = true;
          break;
        }
      }
      if (!converged) {
        sum.converged = false;
        sum.message_detail = std::string("the ") + (c == 0 ? "left" : "right") +
                             " camera's rotation did not converge";
        break;
      }
      q.emplace_back(T_c_left.linear().transpose() * Tc.linear());
    }
    if (q.size() == 2) {
      if (q[0].dot(q[1]) < 0) q[1].coeffs() *= -1;
      Eigen::Quaterniond mean(q[0].coeffs() + q[1].coeffs());
      mean.normalize();
      sum.mono_rotation_change_deg =
          models::rotationDistance(mean.toRotationMatrix(), T.linear()) / kDeg;
      sum.mono_rotation_spread_deg =
          models::rotationDistance(q[0].toRotationMatrix(), q[1].toRotationMatrix()) / kDeg;
      T.linear() = mean.toRotationMatrix();
    }
  }
  pose.T_frame_obj = T;
  sum.edge_features = diag.edge_features;
  sum.refine_samples = diag.refine_samples;
  sum.edge_support = diag.refine_candidates > 0
                         ? double(diag.refine_samples) / diag.refine_candidates
                         : std::numeric_limits<double>::quiet_NaN();
  sum.residual_px = pose.residual_px;
  const auto [off_t, off_r] = poseDistance(T, T_left_obj_prior);
  sum.prior_offset_m = off_t;
  sum.prior_offset_deg = off_r;

  // Step 3c: what the edges cannot see.
  if (pose.covariance.allFinite()) {
    const Eigen::Vector3d t = T.translation();
    const double z = t.norm();
    const double f = rig.left.fx();
    const double b = rig.T_left_right.translation().norm();
    if (options.calibration_disparity_sigma_px > 0 && b > 0 && z > 0) {
      const double sigma_m = z * z / (f * b) * options.calibration_disparity_sigma_px;
      const Eigen::Vector3d u = t / z;
      pose.covariance.topLeftCorner<3, 3>() += sigma_m * sigma_m * u * u.transpose();
    }
    const double sr = options.extra_rotation_sigma_deg * kDeg;
    pose.covariance.bottomRightCorner<3, 3>() += sr * sr * Eigen::Matrix3d::Identity();
  }

  // Step 4: acceptance.
  if (!sum.converged && !sum.message_detail.empty())
    return refuse(TrackStatus::kLost, "did not converge: " + sum.message_detail);
  if (!sum.converged)
    return refuse(TrackStatus::kLost, "did not converge: the last round moved the pose by " +
                                          fmt(sum.last_step_m * 1e3, 2) + " mm / " +
                                          fmt(sum.last_step_deg, 3) + " deg after " +
                                          std::to_string(options.max_rounds_per_stage) + " rounds");
  if (!(sum.residual_px <= options.max_residual_px))
    return refuse(TrackStatus::kLost, "residual " + fmt(sum.residual_px, 3) + " px > " +
                                          fmt(options.max_residual_px, 3) + " px");
  if (!(sum.edge_support >= options.min_edge_support))
    return refuse(TrackStatus::kLost, "edge support " + fmt(sum.edge_support, 3) + " < " +
                                          fmt(options.min_edge_support, 3) + " (" +
                                          std::to_string(diag.refine_samples) + " of " +
                                          std::to_string(diag.refine_candidates) +
                                          " model samples on an image edge)");
  if (sum.mono_rotation_spread_deg > options.max_mono_spread_deg)
    return refuse(TrackStatus::kLost, "the left and right cameras disagree on the rotation by " +
                                          fmt(sum.mono_rotation_spread_deg, 3) + " deg > " +
                                          fmt(options.max_mono_spread_deg, 3) + " deg");
  if (off_t > options.max_prior_translation_m || off_r > options.max_prior_rotation_deg)
    return refuse(TrackStatus::kLost, "the refined pose is " + fmt(off_t * 1e3, 1) + " mm / " +
                                          fmt(off_r, 2) + " deg from the prior (limits " +
                                          fmt(options.max_prior_translation_m * 1e3, 1) + " mm / " +
                                          fmt(options.max_prior_rotation_deg, 2) + " deg)");
  if (!pose.covariance.allFinite() ||
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(pose.covariance)
              .eigenvalues()
              .minCoeff() <= 0)
    return refuse(TrackStatus::kLost, "the covariance is not finite and positive");
  sum.status = TrackStatus::kOk;
  sum.message = "ok";
  pose.status = TrackStatus::kOk;
  return result;
}

}  // namespace

bool PoseRefinementOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = "PoseRefinementOptions: " + text;
    return false;
  };
  TrackerOptions t = tracker;
  t.features = kEdgeFeature;
  std::string tracker_why;
  if (!t.isValid(&tracker_why)) return fail("tracker: " + tracker_why);
  if (coarse_search_px < 0 || coarse_search_px > 200)
    return fail("coarse_search_px must be in [0, 200]");
  if (!(coarse_step_px >= 1)) return fail("coarse_step_px must be >= 1");
  if (schedules.empty()) return fail("schedules must hold at least one schedule");
  for (std::size_t k = 0; k < schedules.size(); ++k) {
    if (schedules[k].empty())
      return fail("schedules[" + std::to_string(k) + "] must hold at least one moving-edge range");
    for (std::size_t j = 0; j < schedules[k].size(); ++j) {
      if (schedules[k][j] < 1 || schedules[k][j] > 100)
        return fail("schedules[" + std::to_string(k) + "][" + std::to_string(j) +
                    "] must be in [1, 100] px");
    }
  }
  if (max_rounds_per_stage < 1) return fail("max_rounds_per_stage must be >= 1");
  if (!(converged_translation_m > 0) || !(converged_rotation_deg > 0))
    return fail("converged_translation_m and converged_rotation_deg must be > 0");
  if (!(max_residual_px > 0)) return fail("max_residual_px must be > 0");
  if (!(calibration_disparity_sigma_px >= 0) || !(extra_rotation_sigma_deg >= 0))
    return fail("calibration_disparity_sigma_px and extra_rotation_sigma_deg must be >= 0");
  if (!(max_mono_spread_deg > 0)) return fail("max_mono_spread_deg must be > 0");
  if (!(min_edge_support >= 0 && min_edge_support <= 1))
    return fail("min_edge_support must be in [0, 1]");
  if (!(max_prior_translation_m > 0) || !(max_prior_rotation_deg > 0))
    return fail("max_prior_translation_m and max_prior_rotation_deg must be > 0");
  return true;
}

std::string PoseRefinementSummary::report() const {
  std::ostringstream s;
  s << toString(status) << ": " << message << "; " << rounds << " rounds"
    << (converged ? " (converged)" : " (not converged)") << ", coarse shift ("
    << fmt(coarse_shift_px.x(), 0) << ", " << fmt(coarse_shift_px.y(), 0) << ") px, residual "
    << fmt(residual_px, 3) << " px, edge support " << fmt(edge_support, 2) << " (" << refine_samples
    << " samples), " << fmt(prior_offset_m * 1e3, 1) << " mm / " << fmt(prior_offset_deg, 2)
    << " deg from the prior";
  if (std::isfinite(mono_rotation_spread_deg))
    s << ", mono rotations " << fmt(mono_rotation_spread_deg, 3) << " deg apart (moved "
      << fmt(mono_rotation_change_deg, 3) << " deg)";
  return s.str();
}

PoseRefinementResult refineObjectPose(const models::StereoRig& rig,
                                      const models::StereoFrame& frame, const std::string& cao_file,
                                      const Eigen::Isometry3d& T_left_obj_prior,
                                      const PoseRefinementOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  PoseRefinementResult result;
  PoseRefinementSummary& sum = result.summary;
  TrackedPose& pose = result.pose;
  pose.frame = "left_camera";
  pose.T_frame_obj = T_left_obj_prior;
  pose.stamp_s = frame.stamp_s;
  const auto refuse = [&](TrackStatus status, const std::string& text) {
    sum.status = status;
    sum.message = text;
    pose.status = status;
    return result;
  };
  if (!rigidPose(T_left_obj_prior))
    return refuse(TrackStatus::kInvalidInput, "the prior pose is not a rigid transform");
  if (!(T_left_obj_prior.translation().z() > 0))
    return refuse(TrackStatus::kInvalidInput,
                  "the prior puts the object's origin behind the left camera (z = " +
                      fmt(T_left_obj_prior.translation().z(), 3) + " m)");

  // The trackers of the stages: edges only, loss checks off (step 4 decides).
  TrackerOptions base = options.tracker;
  base.features = kEdgeFeature;
  base.init_refine_iterations = 1;
  base.reinitialise_on_loss = false;
  base.loss.max_residual_px = 1e6;
  base.loss.max_projection_error_deg = 89.0;
  base.loss.max_translation_jump_m = 1e6;
  base.loss.max_rotation_jump_deg = 360.0;
  base.loss.min_edge_features = 0;

  Eigen::Isometry3d T = T_left_obj_prior;
  // Step 1: coarse image-plane shift.
  if (options.coarse_search_px > 0) {
    TrackerOptions o = base;
    o.refine.enabled = false;
    ModelTracker tracker(rig, cao_file, o);
    pose.object = tracker.objectName();
    const ImageShiftSearch s =
        tracker.searchImageShift(frame, T, options.coarse_search_px, options.coarse_step_px);
    if (!s.ok) {
      const bool bad_input = s.message.find("image is") != std::string::npos ||
                             s.message.find("right image") != std::string::npos;
      return refuse(bad_input ? TrackStatus::kInvalidInput : TrackStatus::kLost,
                    "coarse search: " + s.message);
    }
    sum.coarse_shift_px = s.shift_px;
    sum.coarse_score = s.score;
    T = s.T_cam_obj;
  }

  // Steps 2-4, with the fall-back schedules when one is refused; then the same from the
  // prior itself when step 1 moved it (a wrong coarse shift).
  PoseRefinementResult best;
  const bool shifted = !sum.coarse_shift_px.isZero();
  const std::size_t n = options.schedules.size();
  for (std::size_t k = 0; k < (shifted ? 2 * n : n); ++k) {
    const bool from_prior = k >= n;
    PoseRefinementResult start = result;
    if (from_prior) start.summary.coarse_shift_px.setZero();
    PoseRefinementResult r =
        attempt(rig, frame, cao_file, T_left_obj_prior, from_prior ? T_left_obj_prior : T,
                options.schedules[k % n], base, options, start);
    r.summary.schedule = static_cast<int>(k);
    if (r.ok()) return r;
    if (k == 0) best = r;
    if (r.summary.status == TrackStatus::kInvalidInput) return r;
  }
  if (n > 1 || shifted)
    best.summary.message += " (and with each of the " + std::to_string(n - 1) +
                            " fall-back schedules" +
                            (shifted ? ", also from the prior unshifted)" : ")");
  return best;
}

WorldPoseRefinementResult refineObjectPoseInWorld(const models::StereoRig& rig,
                                                  const models::StereoFrame& frame,
                                                  const std::string& cao_file,
                                                  const Eigen::Isometry3d& T_world_left,
                                                  const Eigen::Isometry3d& T_world_obj_prior,
                                                  const PoseRefinementOptions& options) {
  WorldPoseRefinementResult out;
  static_cast<PoseRefinementResult&>(out) =
      refineObjectPose(rig, frame, cao_file, T_world_left.inverse() * T_world_obj_prior, options);
  out.world_pose = out.pose;
  out.world_pose.frame = "world";
  out.world_pose.T_frame_obj = T_world_left * out.pose.T_frame_obj;
  // [dt; dr] in the left frame rotate into world (T_world_left exact).
  Eigen::Matrix<double, 6, 6> Rb = Eigen::Matrix<double, 6, 6>::Zero();
  Rb.topLeftCorner<3, 3>() = T_world_left.linear();
  Rb.bottomRightCorner<3, 3>() = T_world_left.linear();
  out.world_pose.covariance = Rb * out.pose.covariance * Rb.transpose();
  return out;
}

}  // namespace linework::vision
