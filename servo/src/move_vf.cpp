// MoveVF: stereo eye-to-hand visual servoing of the bolt tip and tail point onto the hole
// axis (see move_vf.hpp for the math). ViSP supplies the point features and their
// interaction matrices (vpFeaturePoint), the gain (vpAdaptiveGain) and the SVD
// pseudo-inverse (vpMatrix::pseudoInverse). Compiled as C++17 (ViSP 3.5 headers).
#include <visp3/core/vpColVector.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpAdaptiveGain.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <linework/servo/move_vf.hpp>

#include "move_vf_geometry.hpp"

namespace linework::servo {

std::string_view toString(MoveVFStatus status) {
  switch (status) {
    case MoveVFStatus::kAligned:
      return "aligned";
    case MoveVFStatus::kTimeout:
      return "timeout";
    case MoveVFStatus::kFeaturesLost:
      return "features lost";
    case MoveVFStatus::kArmRefused:
      return "arm refused";
    case MoveVFStatus::kDeviceFault:
      return "device fault";
    case MoveVFStatus::kInvalidRequest:
      return "invalid request";
    case MoveVFStatus::kStopped:
      return "stopped";
  }
  return "?";
}

std::string MoveVFSummary::report() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, " (%d iterations, %.3f s, final error %.3f px, %d lost frames)",
                iterations, duration_s, final_error_px, lost_frames);
  return std::string(toString(status)) + ": " + message + buf;
}

namespace {

std::string num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

bool isRigid(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() &&
         (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

/// "" when the request can be run, else "<field> must be ..., got ...".
std::string checkRequest(const MoveVFRequest& r, double tail_offset_m) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!isRigid(r.T_left_hole)) return "T_left_hole is not a finite rigid transform";
  if (!isRigid(r.T_base_left)) return "T_base_left is not a finite rigid transform";
  const VfGain& g = r.gain;
  if (!positive(g.lambda_0)) return "gain.lambda_0 must be finite and > 0, got " + num(g.lambda_0);
  if (g.law == GainLaw::kAdaptive) {
    if (!positive(g.lambda_inf))
      return "gain.lambda_inf must be finite and > 0, got " + num(g.lambda_inf);
    if (!(g.lambda_inf < g.lambda_0))
      return "gain.lambda_inf must be below gain.lambda_0 (" + num(g.lambda_0) + "), got " +
             num(g.lambda_inf);
    if (!positive(g.lambda_slope_0))
      return "gain.lambda_slope_0 must be finite and > 0, got " + num(g.lambda_slope_0);
  }
  if (!(std::isfinite(r.filter_time_constant_s) && r.filter_time_constant_s >= 0.0))
    return "filter_time_constant_s must be finite and >= 0, got " + num(r.filter_time_constant_s);
  if (!positive(r.tolerance_px))
    return "tolerance_px must be finite and > 0, got " + num(r.tolerance_px);
  if (r.hold_frames < 1) return "hold_frames must be >= 1, got " + std::to_string(r.hold_frames);
  if (!(std::isfinite(r.approach_m) && r.approach_m >= 0.0))
    return "approach_m must be finite and >= 0, got " + num(r.approach_m);
  if (!positive(r.timeout_s)) return "timeout_s must be finite and > 0, got " + num(r.timeout_s);
  if (!positive(r.max_velocity_mps))
    return "max_velocity_mps must be finite and > 0, got " + num(r.max_velocity_mps);
  if (!positive(r.max_angular_velocity_radps))
    return "max_angular_velocity_radps must be finite and > 0, got " +
           num(r.max_angular_velocity_radps);
  if (r.max_lost_frames < 1)
    return "max_lost_frames must be >= 1, got " + std::to_string(r.max_lost_frames);
  if (!(std::isfinite(r.settle_error_px) && r.settle_error_px >= 0.0))
    return "settle_error_px must be finite and >= 0, got " + num(r.settle_error_px);
  if (!(std::isfinite(r.settle_start_px) && r.settle_start_px >= 0.0))
    return "settle_start_px must be finite and >= 0, got " + num(r.settle_start_px);
  if (r.settle_batch_frames < 2)
    return "settle_batch_frames must be >= 2, got " + std::to_string(r.settle_batch_frames);
  if (r.settle_wait_frames < 0)
    return "settle_wait_frames must be >= 0, got " + std::to_string(r.settle_wait_frames);
  if (!positive(tail_offset_m))
    return "the feature source's tailOffset_m() must be finite and > 0, got " + num(tail_offset_m);
  return "";
}

/// The rows of d(x, y)/d[v_o; w] for one point P of the tip body seen by a camera, the
/// twist (tip origin O velocity, angular velocity) expressed in that camera's frame.
/// ViSP's L is for a moving camera and a still point: s_dot = L [v_c; w_c]. A still camera
/// and a moving point is the opposite relative motion about the camera origin, and the
/// body's velocity at the camera origin is v_o + [O]x w (v_a = v_o - w x O):
///   s_dot = -L [I [O]x; 0 I] [v_o; w].
void pointRows(vpFeaturePoint& f, const Eigen::Vector3d& O_cam, Eigen::Matrix<double, 2, 6>& rows) {
  const vpMatrix L = f.interaction();
  Eigen::Matrix<double, 2, 6> Le;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 6; ++j) Le(i, j) = L[i][j];
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix3d Ox;
  Ox << 0, -O_cam.z(), O_cam.y(), O_cam.z(), 0, -O_cam.x(), -O_cam.y(), O_cam.x(), 0;
  W.topRightCorner<3, 3>() = Ox;
  rows = -Le * W;
}

/// Settle phase: a correction is commanded when the averaged controllable error exceeds
/// this many standard errors.
constexpr double kSignificance = 2.0;
/// The settle phase's standard error goal against the feature source's bias (file comment).
constexpr double kSettleBiasFraction = 0.1;
/// Settle phase: relative error of the predicted feature change of a commanded
/// displacement (mount rotation ~1 deg: 1.7 %, calibration ~1.4 %, joint zeros ~1 %; 10 %
/// leaves margin).
constexpr double kMotionModelError = 0.1;

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;
using Jac = Eigen::Matrix<double, 8, 6>;

/// The stacked interaction matrix (file comment) of the tip T and tail B (believed left
/// frame) w.r.t. the tip twist in the left frame; x, y of the points themselves, so J is
/// the exact Jacobian of a rigid two-point body seen by the believed rig (rank 5).
Jac interactionMatrix(const Eigen::Vector3d& tip, const Eigen::Vector3d& tail,
                      const Eigen::Isometry3d& T_right_left, vpFeaturePoint& fp) {
  Jac J;
  const Eigen::Vector3d P_left[2] = {tip, tail};
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d O_cam = c == 0 ? tip : Eigen::Vector3d(T_right_left * tip);
    Eigen::Matrix<double, 6, 6> Rot = Eigen::Matrix<double, 6, 6>::Identity();
    if (c == 1) {
      Rot.topLeftCorner<3, 3>() = T_right_left.linear();
      Rot.bottomRightCorner<3, 3>() = T_right_left.linear();
    }
    for (int p = 0; p < 2; ++p) {
      const Eigen::Vector3d P = c == 0 ? P_left[p] : Eigen::Vector3d(T_right_left * P_left[p]);
      // x, y of the TRIANGULATED point, not the measured ones: with the measured x, y the
      // left and right rows disagree by the epipolar error and J gains a spurious sixth
      // singular value that J+ amplifies into a large useless rotation.
      const double Z = std::max(P.z(), 1e-3);
      fp.buildFrom(P.x() / Z, P.y() / Z, Z);
      Eigen::Matrix<double, 2, 6> rows;
      pointRows(fp, O_cam, rows);
      J.middleRows<2>(4 * c + 2 * p) = rows * Rot;
    }
  }
  return J;
}

/// vpMatrix::pseudoInverse of J, singular values below 1e-6 of the largest dropped (rank 5:
/// the roll about the bolt axis is not seen).
Eigen::Matrix<double, 6, 8> pseudoInverse(const Jac& J) {
  vpMatrix Jv(8, 6), Jp;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 6; ++j) Jv[i][j] = J(i, j);
  (void)Jv.pseudoInverse(Jp, 1e-6);
  Eigen::Matrix<double, 6, 8> out;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 8; ++j) out(i, j) = Jp[i][j];
  return out;
}

/// Normalised coordinates -> pixels, per coordinate (x fx, y fy of each camera).
Vec8 pixelScale(const models::PinholeCamera* const cams[2]) {
  Vec8 d;
  for (int c = 0; c < 2; ++c)
    for (int p = 0; p < 2; ++p) {
      d(4 * c + 2 * p) = cams[c]->fx();
      d(4 * c + 2 * p + 1) = cams[c]->fy();
    }
  return d;
}

/// RMS over the 8 coordinates, in pixels.
double rmsPx(const Vec8& e_normalised, const Vec8& scale) {
  return std::sqrt(e_normalised.cwiseProduct(scale).squaredNorm() / 8.0);
}

/// Goals of the tail in both cameras at the length length_m behind the tip goal.
void setTailGoal(const MoveVFRequest& r, double length_m, const Eigen::Isometry3d& T_right_left,
                 Vec8& s_star) {
  const Eigen::Vector3d tail_goal = r.T_left_hole * Eigen::Vector3d(0, 0, -r.approach_m - length_m);
  const Eigen::Vector3d tail_goal_r = T_right_left * tail_goal;
  s_star.segment<2>(2) = tail_goal.head<2>() / tail_goal.z();
  s_star.segment<2>(6) = tail_goal_r.head<2>() / tail_goal_r.z();
}

/// The settle phase's motion-compensated mean of the features (file comment, "Settle"):
/// weighted sums of the 8 features, their outer products and the two triangulated points.
struct SettleMean {
  double n = 0.0;  ///< Effective number of frames (weight).
  int frames = 0;  ///< Frames added.
  Vec8 s1 = Vec8::Zero();
  Mat8 s2 = Mat8::Zero();
  Eigen::Vector3d tip = Eigen::Vector3d::Zero(), tail = Eigen::Vector3d::Zero();

  void add(const Vec8& s, const Eigen::Vector3d& t, const Eigen::Vector3d& b) {
    n += 1.0;
    ++frames;
    s1 += s;
    s2 += s * s.transpose();
    tip += t;
    tail += b;
  }
  Vec8 mean() const { return s1 / n; }
  /// Per-frame covariance of the features (normalised units).
  Mat8 covariance() const {
    const Vec8 m = mean();
    return s2 / n - m * m.transpose();
  }
  /// The arm was moved by the rigid displacement d = [dv; dw] of the tip (left frame),
  /// whose predicted feature change is a = J d: every frame averaged so far is shifted by
  /// it, and the weight shrinks by the motion model's error (relative error rel of a,
  /// per coordinate variance var_px2 of one frame; px_scale: normalised -> px).
  void shift(const Eigen::Matrix<double, 6, 1>& d, const Vec8& a, double rel, double var_px2,
             const Vec8& px_scale) {
    const Eigen::Vector3d dv = d.head<3>(), dw = d.tail<3>();
    const Eigen::Vector3d tip_m = tip / n, tail_m = tail / n;
    s2 += s1 * a.transpose() + a * s1.transpose() + n * a * a.transpose();
    s1 += n * a;
    tip += n * dv;
    tail += n * (dv + dw.cross(tail_m - tip_m));
    // Kalman time update of the weight: k = var / (var + n q); noise-free frames (var = 0)
    // and a real move: the old frames are dropped (k = 0).
    const double q = std::pow(rel * rmsPx(a, px_scale), 2);  // px^2 per coordinate
    if (n * q > 0.0) {
      const double k = std::max(0.0, var_px2) / (std::max(0.0, var_px2) + n * q);
      n *= k;
      s1 *= k;
      s2 *= k;
      tip *= k;
      tail *= k;
    }
  }
};

/// MoveVF stops: hold the arm, fill the summary.
MoveVFSummary& finish(MoveVFSummary& s, PoseStreamer& streamer, MoveVFStatus status,
                      std::string message, bool hold = true) {
  if (hold) {
    const StreamStatus h = streamer.hold();
    if (!commanded(h) && status != MoveVFStatus::kDeviceFault) {
      message += "; holding the arm failed: " + streamer.lastError();
    }
  }
  s.status = status;
  s.message = std::move(message);
  return s;
}

}  // namespace

MoveVF::MoveVF(const models::StereoRig& rig) : rig_(rig) {}

MoveVFSummary MoveVF::run(const MoveVFRequest& request, PoseStreamer& streamer,
                          vision::ServoFeatureSource& features,
                          const std::function<bool()>& wait_next_period) const {
  MoveVFSummary s;
  const double tail_m = features.tailOffset_m();
  if (const std::string why = checkRequest(request, tail_m); !why.empty()) {
    s.status = MoveVFStatus::kInvalidRequest;
    s.message = "MoveVF: invalid request: " + why;
    return s;
  }
  const double period_s = streamer.options().period_s;
  const Eigen::Isometry3d T_right_left = rig_.T_right_left();
  const models::PinholeCamera* const cams[2] = {&rig_.left, &rig_.right};
  const Vec8 px_scale = pixelScale(cams);

  // Desired points (hole frame -> believed left camera -> each camera), normalised.
  const Eigen::Vector3d Pd_left[2] = {
      request.T_left_hole * Eigen::Vector3d(0, 0, -request.approach_m),
      request.T_left_hole * Eigen::Vector3d(0, 0, -request.approach_m - tail_m)};
  Vec8 s_star;  // [tipL, tailL, tipR, tailR] x (x, y)
  for (int c = 0; c < 2; ++c)
    for (int p = 0; p < 2; ++p) {
      const Eigen::Vector3d P = c == 0 ? Pd_left[p] : Eigen::Vector3d(T_right_left * Pd_left[p]);
      const auto px = cams[c]->project(P);
      if (!px || !cams[c]->inImage(*px)) {
        s.status = MoveVFStatus::kInvalidRequest;
        s.message = std::string("MoveVF: invalid request: the desired ") +
                    (p == 0 ? "tip" : "tail") + " point (T_left_hole, approach_m) is not in the " +
                    (c == 0 ? "left" : "right") + " image";
        return s;
      }
      s_star.segment<2>(4 * c + 2 * p) = P.head<2>() / P.z();
    }
  const Eigen::Matrix3d R_base_left = request.T_base_left.linear();

  vpAdaptiveGain gain;
  if (request.gain.law == GainLaw::kConstant)
    gain.initFromConstant(request.gain.lambda_0);
  else
    gain.initStandard(request.gain.lambda_0, request.gain.lambda_inf, request.gain.lambda_slope_0);
  const double alpha = request.filter_time_constant_s > 0.0
                           ? 1.0 - std::exp(-period_s / request.filter_time_constant_s)
                           : 1.0;
  const bool settle_enabled = request.settle_error_px > 0.0;
  // The settle phase's goals against the source's bias (file comment, "Settle"): averaging
  // below a tenth of it changes the end error's RMS by under 0.5 %, and a tolerance under
  // the standard error cannot be decided.
  const double bias_px = std::max(0.0, features.systematicError_px());
  const double settle_se_px = std::max(request.settle_error_px, kSettleBiasFraction * bias_px);
  const double settle_tolerance_px = std::max(request.tolerance_px, settle_se_px);
  const Vec8 bias_norm = (bias_px / px_scale.array()).square().matrix();  // normalised^2

  Vec8 s_f = Vec8::Zero();
  Eigen::Vector3d tip_f = Eigen::Vector3d::Zero(), tail_f = Eigen::Vector3d::Zero();
  bool have_filter = false;
  int lost = 0, under = 0, length_count = 0;
  double length_sum = 0.0;
  vpFeaturePoint fp;
  const double max_iter = std::ceil(request.timeout_s / period_s - 1e-9);

  // Settle phase state (file comment, "Settle").
  bool settling = false, final_move = false;
  int move_left = 0, wait_left = 0, batch = 0;
  Twist move_twist = Twist::Zero();
  SettleMean mean;

  const auto toBase = [&](const Eigen::Matrix<double, 6, 1>& u_left) {
    Twist t;
    t.head<3>() = R_base_left * u_left.head<3>();
    t.tail<3>() = R_base_left * u_left.tail<3>();
    return t;
  };
  // One frame of the settle phase's command: the current correction move, else zero.
  const auto settleCommand = [&]() -> Twist {
    if (move_left > 0) {
      if (--move_left == 0) wait_left = request.settle_wait_frames;
      return move_twist;
    }
    return Twist::Zero();
  };

  for (int k = 0;; ++k) {
    s.iterations = k;
    s.duration_s = k * period_s;
    if (k >= max_iter) {
      return finish(s, streamer, MoveVFStatus::kTimeout,
                    "MoveVF: not aligned within " + num(request.timeout_s) + " s (error " +
                        num(s.final_controllable_error_px) + " px, tolerance " +
                        num(request.tolerance_px) + " px)");
    }
    if (settling && final_move && move_left == 0 && wait_left == 0) {
      return finish(s, streamer, MoveVFStatus::kAligned,
                    "MoveVF: aligned, averaged image error " + num(s.final_controllable_error_px) +
                        " px under " + num(request.tolerance_px) + " px, standard error " +
                        num(s.final_standard_error_px) + " px over " +
                        std::to_string(s.settle_frames) + " frames");
    }
    vision::BoltImagePoints pts;
    const models::DeviceStatus ds = features.measure(pts);
    bool seen = ds == models::DeviceStatus::kOk;
    if (ds == models::DeviceStatus::kFault || ds == models::DeviceStatus::kEndOfStream ||
        ds == models::DeviceStatus::kInvalidInput) {
      return finish(s, streamer, MoveVFStatus::kDeviceFault,
                    "MoveVF: feature source failed: " + features.lastError());
    }
    Vec8 s_now;
    Eigen::Vector3d tip_now, tail_now;
    if (seen) {
      // Features: the pixel pairs triangulated with the believed rig (maximum likelihood,
      // vision/triangulation.hpp) and reprojected, i.e. the measurements moved onto the
      // believed rig's epipolar geometry, as the goal points are. Raw undistorted points
      // would keep an epipolar residual (with calibration error ~0.4 px) that no motion
      // removes and whose leak into the disparity, through the mismatch between believed
      // and true geometry, moves the end point by millimetres (depth: 15 mm per px of
      // disparity at 1.56 m with the 0.3 m baseline).
      seen = detail::triangulateLeft(rig_, pts.tip_px[0], pts.tip_px[1], tip_now) &&
             detail::triangulateLeft(rig_, pts.tail_px[0], pts.tail_px[1], tail_now);
      if (seen) {
        const Eigen::Vector3d P[2] = {tip_now, tail_now};
        for (int c = 0; c < 2; ++c)
          for (int p = 0; p < 2; ++p) {
            const Eigen::Vector3d Pc = c == 0 ? P[p] : Eigen::Vector3d(T_right_left * P[p]);
            if (!(Pc.z() > 0)) seen = false;
            s_now.segment<2>(4 * c + 2 * p) = Pc.head<2>() / Pc.z();
          }
      }
    }
    Twist command = Twist::Zero();
    if (!seen) {
      ++s.lost_frames;
      if (++lost >= request.max_lost_frames) {
        return finish(s, streamer, MoveVFStatus::kFeaturesLost,
                      "MoveVF: features lost for " + std::to_string(lost) +
                          " consecutive frames (" + features.lastError() + "); arm stopped");
      }
      // Servo phase: a zero twist until the features are back. Settle phase: a correction
      // under way is completed (it is a displacement, measured afterwards), waits elapse.
      if (settling) {
        if (move_left == 0 && wait_left > 0) --wait_left;
        command = settleCommand();
      }
    } else if (!settling) {
      lost = 0;
      if (!have_filter) {
        s_f = s_now;
        tip_f = tip_now;
        tail_f = tail_now;
        have_filter = true;
      } else {
        s_f += alpha * (s_now - s_f);
        tip_f += alpha * (tip_now - tip_f);
        tail_f += alpha * (tail_now - tail_f);
      }
      // The tail goal at the bolt's own length as the believed rig measures it (|B - T| of
      // the triangulated points), not at tailOffset: the believed stereo space is the true
      // one slightly distorted (a principal-point error of 1.5 px scales depths by ~1.4 %),
      // so a goal pair tailOffset apart is not reachable by the rigid bolt, and the image
      // least-squares fit resolves that length mismatch by tilting the bolt in depth, where
      // pixels are cheap (measured: 1 deg). Both goals stay on the measured hole axis.
      // The length is a constant of the bolt but each frame's is noisy (depth noise, ~2 mm
      // per frame for 0.1 px): its running mean over every frame seen is used.
      const double length_now = (tail_now - tip_now).norm();
      if (std::isfinite(length_now) && length_now > 0.5 * tail_m && length_now < 2.0 * tail_m) {
        ++length_count;
        length_sum += length_now;
      }
      setTailGoal(request, length_count ? length_sum / length_count : tail_m, T_right_left, s_star);
      const Vec8 e = s_f - s_star;
      s.final_error_px = rmsPx(e, px_scale);
      const Jac J = interactionMatrix(tip_f, tail_f, T_right_left, fp);
      const Eigen::Matrix<double, 6, 8> Jp = pseudoInverse(J);
      vpColVector ev(8);
      for (int i = 0; i < 8; ++i) ev[i] = e(i);
      const double lambda = gain(ev);  // vpAdaptiveGain: of the infinity norm of e
      // The part of the error the tip can still remove: its projection on the range of J
      // (J J+ e). The rest (3 of the 8 dimensions) is the disagreement of the measurements
      // with any rigid placement of the two points (noise, calibration error) and does not
      // shrink; the stop test uses the controllable part.
      const Eigen::Matrix<double, 6, 1> Jpe = Jp * e;
      s.final_controllable_error_px = rmsPx(J * Jpe, px_scale);
      s.history.push_back(
          {s.duration_s, s.final_error_px, s.final_controllable_error_px, lambda, 0.0, false});
      const double stop_px = settle_enabled
                                 ? std::max(request.tolerance_px, request.settle_start_px)
                                 : request.tolerance_px;
      const bool stop = s.final_controllable_error_px < stop_px && ++under >= request.hold_frames;
      if (s.final_controllable_error_px >= stop_px) under = 0;
      if (stop && !settle_enabled) {
        return finish(s, streamer, MoveVFStatus::kAligned,
                      "MoveVF: aligned, image error " + num(s.final_controllable_error_px) +
                          " px under " + num(request.tolerance_px) + " px for " +
                          std::to_string(under) + " frames");
      }
      if (stop) {
        // Settle: hold (zero twist), let the arm and the latency settle, then average.
        settling = true;
        s.settle_start_s = s.duration_s;
        wait_left = request.settle_wait_frames;
      } else {
        Eigen::Matrix<double, 6, 1> u_left = -lambda * Jpe;
        const double v = u_left.head<3>().norm(), w = u_left.tail<3>().norm();
        double scale = 1.0;
        if (v > request.max_velocity_mps) scale = std::min(scale, request.max_velocity_mps / v);
        if (w > request.max_angular_velocity_radps)
          scale = std::min(scale, request.max_angular_velocity_radps / w);
        command = toBase(u_left * scale);
      }
    } else {
      lost = 0;
      if (move_left > 0) {
        command = settleCommand();  // a correction under way: this frame is not averaged
      } else if (wait_left > 0) {
        --wait_left;
      } else {
        mean.add(s_now, tip_now, tail_now);
        s.settle_frames = mean.frames;
        if (++batch >= request.settle_batch_frames) {
          batch = 0;
          // The averaged features, at the bolt length of the averaged points (the mean of
          // |B - T| over frames is biased up by the depth noise; this is not).
          const Vec8 m = mean.mean();
          const Eigen::Vector3d tip_m = mean.tip / mean.n, tail_m = mean.tail / mean.n;
          setTailGoal(request, (tail_m - tip_m).norm(), T_right_left, s_star);
          const Vec8 e = m - s_star;
          const Jac J = interactionMatrix(tip_m, tail_m, T_right_left, fp);
          const Eigen::Matrix<double, 6, 8> Jp = pseudoInverse(J);
          const Mat8 P = J * Jp;  // projection on the controllable image errors
          const Mat8 C = mean.covariance();
          const Mat8 Dpx = px_scale.asDiagonal();
          const double var_frame_px2 = (Dpx * C * Dpx).trace() / 8.0;
          const double se_px =
              std::sqrt(std::max(0.0, (Dpx * P * C * P.transpose() * Dpx).trace() / 8.0) / mean.n);
          s.final_error_px = rmsPx(e, px_scale);
          s.final_controllable_error_px = rmsPx(P * e, px_scale);
          s.final_standard_error_px = se_px;
          s.final_tip_covariance_left_m2 =
              (Jp * (C / mean.n + Mat8(bias_norm.asDiagonal())) * Jp.transpose())
                  .topLeftCorner<3, 3>();
          s.history.push_back(
              {s.duration_s, s.final_error_px, s.final_controllable_error_px, 0.0, se_px, true});
          const bool precise = se_px <= settle_se_px;
          final_move = precise && s.final_controllable_error_px < settle_tolerance_px;
          // Correct when done (the last, small step onto the estimate), when the error is
          // significant against its standard error, or when precise but out of tolerance.
          if (final_move || precise || s.final_controllable_error_px > kSignificance * se_px) {
            const Eigen::Matrix<double, 6, 1> d = -(Jp * e);  // displacement, m and rad
            const double frames_v = d.head<3>().norm() / (request.max_velocity_mps * period_s);
            const double frames_w =
                d.tail<3>().norm() / (request.max_angular_velocity_radps * period_s);
            const int frames = std::max(1, int(std::ceil(std::max(frames_v, frames_w) - 1e-9)));
            move_twist = toBase(d / (frames * period_s));
            move_left = frames;
            mean.shift(d, J * d, kMotionModelError, var_frame_px2, px_scale);
            ++s.settle_corrections;
            command = settleCommand();
          }
        }
      }
    }
    const StreamStatus st = streamer.commandTwist(command);
    if (!commanded(st)) {
      return finish(
          s, streamer,
          st == StreamStatus::kDeviceFault ? MoveVFStatus::kDeviceFault : MoveVFStatus::kArmRefused,
          "MoveVF: the streamer refused a step (" + std::string(toString(st)) +
              "): " + streamer.lastError());
    }
    if (!wait_next_period()) return finish(s, streamer, MoveVFStatus::kStopped, "MoveVF: stopped");
  }
}

}  // namespace linework::servo
