// Alignment of an estimated trajectory to the truth before its absolute errors, as
// evo_ape --align / --correct_scale do: the least-squares similarity (Umeyama 1991,
// "Least-squares estimation of transformation parameters between two point patterns",
// computed by Eigen::umeyama) of the estimated positions t(P_k) onto the true t(Q_k)
// (trajectory_sample.hpp), then applied to the whole estimated poses:
//   S = (s, R, t):  P'_k = S P_k,  i.e.  R(P'_k) = R R(P_k),  t(P'_k) = s R t(P_k) + t
// which minimises sum_k |t(Q_k) - (s R t(P_k) + t)|^2 (s = 1 for se3). The scale multiplies
// positions only; rotations stay rotations, so P'_k is again a rigid pose.
//
// - none: the identity (the errors of the estimate as it is).
// - se3:  rotation and translation (a constant offset of the ref frame, e.g. a camera
//         mounting error, is removed).
// - sim3: also the scale (monocular estimates, whose scale is unknown).
//
// Degenerate input: se3 and sim3 need at least 3 samples, else std::invalid_argument
// "--align se3 needs at least 3 ok frames of 'CrossArm', got 2". sim3 of samples whose
// estimated positions all coincide throws "--align sim3: the estimated positions of
// 'CrossArm' are all the same point: no scale". Collinear positions leave the rotation
// about their line undetermined (Eigen's SVD picks one); the errors are still minimal.
//
// Conditioning: the positions fix the rotation only across their spread. A rotation d
// about the principal axis of the true positions moves them by d times their RMS spread
// across it (the second principal spread, spread_m(1)); where that is not well above the
// fit's residual the rotation is fitted to noise. poorlyConditioned() says so when
// spread_m(1) <= 10 residual_rms_m (a rule of thumb, not a test); the report warns. A short
// sweep of the camera along a line (as the bundled sample: ~3 cm, nearly straight) is such
// a case: se3 there can rotate the estimate by tens of degrees to gain a fraction of a mm.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include <linework/datasets/trajectory_sample.hpp>

namespace linework::datasets {

enum class AlignmentMethod { kNone, kSe3, kSim3 };

/// "none", "se3", "sim3".
std::string toString(AlignmentMethod method);
/// The inverse of toString; anything else throws std::invalid_argument
/// "--align must be none, se3 or sim3, got 'foo'".
AlignmentMethod parseAlignmentMethod(const std::string& text);

struct TrajectoryAlignment {
  AlignmentMethod method = AlignmentMethod::kNone;
  std::int64_t frames = 0;  ///< Samples it was estimated from (0 for none).
  double scale = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_m = Eigen::Vector3d::Zero();
  /// RMS spread of the true positions along their principal axes, largest first (m).
  Eigen::Vector3d spread_m = Eigen::Vector3d::Zero();
  /// sqrt(mean |t(Q_k) - t(S P_k)|^2) after the alignment (m).
  double residual_rms_m = 0;

  /// spread_m(1) <= 10 residual_rms_m (see above); false for none.
  bool poorlyConditioned() const;

  /// S P as defined above.
  Eigen::Isometry3d apply(const Eigen::Isometry3d& T_ref_obj) const;
};

/// The alignment of the samples' estimates onto their truth. `object` names the
/// trajectory in the error texts.
TrajectoryAlignment alignTrajectory(const std::vector<TrajectorySample>& samples,
                                    AlignmentMethod method, const std::string& object);

}  // namespace linework::datasets
