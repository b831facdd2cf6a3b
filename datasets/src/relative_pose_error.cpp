#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/relative_pose_error.hpp>
#include <linework/models/pose.hpp>

namespace linework::datasets {

void RelativePoseOptions::validate() const {
  if (delta_frames < 1) {
    throw std::invalid_argument("--delta must be a whole number of frames >= 1, got " +
                                std::to_string(delta_frames));
  }
  if (delta_m && !(*delta_m > 0 && std::isfinite(*delta_m))) {
    std::ostringstream s;
    s << "--delta-m must be a distance in metres > 0, got " << *delta_m;
    throw std::invalid_argument(s.str());
  }
}

std::string RelativePoseOptions::describe() const {
  std::ostringstream s;
  if (delta_m) {
    s << *delta_m << " m";
  } else {
    s << delta_frames << (delta_frames == 1 ? " frame" : " frames");
  }
  return s.str();
}

Eigen::Isometry3d relativePoseErrorOf(const TrajectorySample& i, const TrajectorySample& j) {
  const Eigen::Isometry3d Q_ij = i.T_ref_obj_true.inverse() * j.T_ref_obj_true;
  const Eigen::Isometry3d P_ij = i.T_ref_obj_est.inverse() * j.T_ref_obj_est;
  return Q_ij.inverse() * P_ij;
}

namespace {

using IndexPairs = std::vector<std::pair<std::size_t, std::size_t>>;

IndexPairs pairsByFrames(const std::vector<TrajectorySample>& s, const RelativePoseOptions& o) {
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t k = 0; k < s.size(); ++k) index[s[k].frame] = k;
  IndexPairs pairs;
  const std::int64_t first = s.front().frame, last = s.back().frame;
  for (std::int64_t f = first; f + o.delta_frames <= last;) {
    const auto a = index.find(f), b = index.find(f + o.delta_frames);
    if (a != index.end() && b != index.end()) pairs.emplace_back(a->second, b->second);
    if (o.all_pairs) {
      // The next sample's frame: only samples start a pair.
      const auto next = index.upper_bound(f);
      if (next == index.end()) break;
      f = next->first;
    } else {
      f += o.delta_frames;
    }
  }
  return pairs;
}

IndexPairs pairsByPath(const std::vector<TrajectorySample>& s, const RelativePoseOptions& o) {
  IndexPairs pairs;
  if (o.all_pairs) {
    std::vector<double> path(s.size(), 0.0);
    for (std::size_t k = 1; k < s.size(); ++k) {
      path[k] = path[k - 1] +
                (s[k].T_ref_obj_true.translation() - s[k - 1].T_ref_obj_true.translation()).norm();
    }
    const double tolerance = 0.1 * *o.delta_m;
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      std::size_t best = i + 1;
      for (std::size_t j = i + 1; j < s.size(); ++j) {
        if (std::abs(path[j] - path[i] - *o.delta_m) < std::abs(path[best] - path[i] - *o.delta_m))
          best = j;
      }
      if (std::abs(path[best] - path[i] - *o.delta_m) <= tolerance) pairs.emplace_back(i, best);
    }
    return pairs;
  }
  std::vector<std::size_t> chain;
  double travelled = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (k > 0) {
      travelled +=
          (s[k].T_ref_obj_true.translation() - s[k - 1].T_ref_obj_true.translation()).norm();
    }
    if (travelled >= *o.delta_m) {
      chain.push_back(k);
      travelled = 0;
    }
  }
  for (std::size_t k = 1; k < chain.size(); ++k) pairs.emplace_back(chain[k - 1], chain[k]);
  return pairs;
}

}  // namespace

RelativePoseError relativePoseError(const std::vector<TrajectorySample>& samples,
                                    const RelativePoseOptions& options) {
  options.validate();
  for (std::size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].frame <= samples[k - 1].frame) {
      throw std::invalid_argument("relative pose error: frame " + std::to_string(samples[k].frame) +
                                  " after frame " + std::to_string(samples[k - 1].frame) +
                                  ": the samples must be in increasing frame order");
    }
  }
  RelativePoseError rpe;
  rpe.options = options;
  if (samples.size() < 2) return rpe;
  const IndexPairs pairs =
      options.delta_m ? pairsByPath(samples, options) : pairsByFrames(samples, options);
  std::vector<double> et, er;
  for (const auto& [i, j] : pairs) {
    const Eigen::Isometry3d E = relativePoseErrorOf(samples[i], samples[j]);
    RelativePosePair p;
    p.first_frame = samples[i].frame;
    p.second_frame = samples[j].frame;
    p.translation_mm = E.translation().norm() * 1e3;
    p.rotation_deg =
        models::rotationDistance(Eigen::Matrix3d::Identity(), E.linear()) * 180.0 / M_PI;
    et.push_back(p.translation_mm);
    er.push_back(p.rotation_deg);
    rpe.pairs.push_back(p);
  }
  rpe.translation_mm = errorStats(et);
  rpe.rotation_deg = errorStats(er);
  return rpe;
}

}  // namespace linework::datasets
