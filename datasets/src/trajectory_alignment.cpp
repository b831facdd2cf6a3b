#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

#include <linework/datasets/trajectory_alignment.hpp>

namespace linework::datasets {

std::string toString(AlignmentMethod method) {
  switch (method) {
    case AlignmentMethod::kSe3:
      return "se3";
    case AlignmentMethod::kSim3:
      return "sim3";
    case AlignmentMethod::kNone:
      break;
  }
  return "none";
}

AlignmentMethod parseAlignmentMethod(const std::string& text) {
  for (AlignmentMethod m :
       {AlignmentMethod::kNone, AlignmentMethod::kSe3, AlignmentMethod::kSim3}) {
    if (text == toString(m)) return m;
  }
  throw std::invalid_argument("--align must be none, se3 or sim3, got '" + text + "'");
}

Eigen::Isometry3d TrajectoryAlignment::apply(const Eigen::Isometry3d& T_ref_obj) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * T_ref_obj.linear();
  T.translation() = scale * (R * T_ref_obj.translation()) + t_m;
  return T;
}

bool TrajectoryAlignment::poorlyConditioned() const {
  return method != AlignmentMethod::kNone && spread_m(1) <= 10 * residual_rms_m;
}

TrajectoryAlignment alignTrajectory(const std::vector<TrajectorySample>& samples,
                                    AlignmentMethod method, const std::string& object) {
  TrajectoryAlignment a;
  a.method = method;
  if (method == AlignmentMethod::kNone) return a;
  const auto n = static_cast<Eigen::Index>(samples.size());
  if (n < 3) {
    throw std::invalid_argument("--align " + toString(method) + " needs at least 3 ok frames of '" +
                                object + "', got " + std::to_string(n));
  }
  Eigen::Matrix3Xd est(3, n), truth(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    est.col(k) = samples[k].T_ref_obj_est.translation();
    truth.col(k) = samples[k].T_ref_obj_true.translation();
  }
  if (method == AlignmentMethod::kSim3 &&
      (est.colwise() - est.rowwise().mean()).squaredNorm() == 0.0) {
    throw std::invalid_argument("--align sim3: the estimated positions of '" + object +
                                "' are all the same point: no scale");
  }
  const Eigen::Matrix4d S = Eigen::umeyama(est, truth, method == AlignmentMethod::kSim3);
  a.frames = n;
  // umeyama returns [s R, t; 0 1]: the scale is the norm of any column of s R.
  a.scale = method == AlignmentMethod::kSim3 ? S.block<3, 1>(0, 0).norm() : 1.0;
  a.R = S.block<3, 3>(0, 0) / a.scale;
  a.t_m = S.block<3, 1>(0, 3);
  const Eigen::Matrix3Xd centred = truth.colwise() - truth.rowwise().mean();
  a.spread_m = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues() /
               std::sqrt(static_cast<double>(n));
  double sq = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    sq += (truth.col(k) - (a.scale * a.R * est.col(k) + a.t_m)).squaredNorm();
  }
  a.residual_rms_m = std::sqrt(sq / static_cast<double>(n));
  return a;
}

}  // namespace linework::datasets
