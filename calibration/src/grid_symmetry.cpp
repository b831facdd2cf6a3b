// Grid symmetries and the stereo relabelling test (see grid_symmetry.hpp).
#include "grid_symmetry.hpp"

#include <cmath>

#include <linework/models/pose.hpp>

namespace linework::calibration::detail {

std::vector<GridSymmetry> gridSymmetries(const std::vector<Eigen::Vector3d>& points_m,
                                         double tolerance_m) {
  std::vector<GridSymmetry> out;
  if (points_m.size() < 2) return out;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points_m) centroid += p;
  centroid /= static_cast<double>(points_m.size());
  for (int quarter = 1; quarter <= 3; ++quarter) {
    GridSymmetry g;
    g.angle_rad = quarter * M_PI / 2;
    g.S.linear() = Eigen::AngleAxisd(g.angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.S.translation() = centroid - g.S.linear() * centroid;
    bool maps = true;
    for (size_t i = 0; i < points_m.size() && maps; ++i) {
      const Eigen::Vector3d q = g.S * points_m[i];
      int match = -1;
      for (size_t j = 0; j < points_m.size(); ++j) {
        if ((points_m[j] - q).norm() <= tolerance_m) {
          match = static_cast<int>(j);
          break;
        }
      }
      maps = match >= 0;
      g.id_of.push_back(match);
    }
    if (maps) out.push_back(std::move(g));
  }
  return out;
}

namespace {

bool agrees(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, const RigAgreement& bound) {
  const double baseline = std::max(a.translation().norm(), 1e-9);
  return models::rotationDistance(a.linear(), b.linear()) <= bound.max_rotation_rad &&
         (a.translation() - b.translation()).norm() <= bound.max_translation_fraction * baseline;
}

}  // namespace

std::vector<int> rightRelabelling(
    const std::vector<std::optional<Eigen::Isometry3d>>& T_left_target,
    const std::vector<std::optional<Eigen::Isometry3d>>& T_right_target,
    const std::vector<GridSymmetry>& symmetries, const RigAgreement& agreement) {
  const size_t n = std::min(T_left_target.size(), T_right_target.size());
  std::vector<int> relabel(T_left_target.size(), -1);
  if (symmetries.empty()) return relabel;
  // The rig seen through each paired view as labelled: T_right_left = B A^-1.
  std::vector<size_t> pairs;
  std::vector<Eigen::Isometry3d> rig(n, Eigen::Isometry3d::Identity());
  for (size_t v = 0; v < n; ++v) {
    if (!T_left_target[v] || !T_right_target[v]) continue;
    pairs.push_back(v);
    rig[v] = *T_right_target[v] * models::inverse(*T_left_target[v]);
  }
  // The consensus: the view that most others agree with.
  size_t best = 0, best_votes = 0;
  for (size_t a : pairs) {
    size_t votes = 0;
    for (size_t b : pairs) votes += agrees(rig[a], rig[b], agreement) ? 1 : 0;
    if (votes > best_votes) {
      best_votes = votes;
      best = a;
    }
  }
  if (best_votes < 3 || 2 * best_votes < pairs.size()) return relabel;
  const Eigen::Isometry3d consensus = rig[best];
  for (size_t v : pairs) {
    if (agrees(consensus, rig[v], agreement)) continue;
    double closest = agreement.max_rotation_rad;
    for (size_t s = 0; s < symmetries.size(); ++s) {
      const Eigen::Isometry3d candidate = *T_right_target[v] * models::inverse(symmetries[s].S) *
                                          models::inverse(*T_left_target[v]);
      const double angle = models::rotationDistance(consensus.linear(), candidate.linear());
      if (agrees(consensus, candidate, agreement) && angle <= closest) {
        closest = angle;
        relabel[v] = static_cast<int>(s);
      }
    }
  }
  return relabel;
}

}  // namespace linework::calibration::detail
