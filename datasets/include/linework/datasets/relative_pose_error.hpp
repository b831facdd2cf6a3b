// Relative pose error (RPE) of an estimated trajectory against the truth, as evo_rpe
// computes it (github.com/MichaelGrupp/evo, evo/core/metrics.py and filters.py), which is
// the RPE of Sturm et al. 2012, "A Benchmark for the Evaluation of RGB-D SLAM Systems"
// (TUM RGB-D benchmark), with evo's pair selection.
//
// For a pair of frames (i, j), with P the estimated and Q the true poses
// (trajectory_sample.hpp: T_ref_obj, ref playing evo's world and obj its body):
//   E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
// the error of the estimated motion from i to j against the true motion. Per pair:
//   translation  |t(E_ij)|            (mm)
//   rotation     angle(R(E_ij))       (deg, geodesic, in [0, 180])
// and over the pairs mean, median, RMSE, max (evaluation.hpp ErrorStats). A constant
// offset of the whole estimate in the ref frame (P_k = X Q_k) cancels: RPE measures the
// motion, not the placement.
//
// ## Pairs
//
// The samples are the frames whose estimate is ok, in increasing frame order.
// - Frame delta N (`delta_frames`, default 1): evo's `--delta N --delta_unit f`, counted
//   in frame numbers. Default (evo without --all_pairs): the chain f0, f0+N, f0+2N, ...
//   from the first sample's frame f0, pairing neighbours of the chain; with `all_pairs`
//   (evo's --all_pairs) every (f, f+N). A pair is used when both of its frames are
//   samples, so a pair never spans a lost frame. Without lost frames this is exactly
//   evo_rpe on a file of the ok poses (evo counts poses of its file, which lacks lost
//   frames and so would pair across them).
// - Distance delta D metres (`delta_m` set): evo's `--delta D --delta_unit m`, on the
//   path travelled by the true positions t(Q_k) along the samples. Default: walking the
//   samples from the first and adding |t(Q_k) - t(Q_k-1)|, every sample at which the sum
//   reaches D starts a new chain element and resets the sum (the first sample is an
//   element only when D is reached there, as in evo); neighbours of the chain are paired.
//   With `all_pairs`: for each sample i, the later sample j whose path distance from i is
//   closest to D, used when it is within 10% of D (evo_rpe's default relative tolerance
//   0.1).
//
// ## Degenerate and bad input
//
// Fewer than 2 samples, or no pair at the delta (e.g. a distance delta longer than the
// path): a result with no pairs and every statistic 0 (count 0); not an error. Samples
// out of frame order, or repeated frames, throw std::invalid_argument. Bad options throw
// std::invalid_argument with the texts of validate() below.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <linework/datasets/evaluation_stats.hpp>
#include <linework/datasets/trajectory_sample.hpp>

namespace linework::datasets {

struct RelativePoseOptions {
  std::int64_t delta_frames = 1;  ///< Frames between the two ends (ignored with delta_m).
  std::optional<double> delta_m;  ///< True travelled distance between the ends, metres.
  bool all_pairs = false;         ///< Every pair at the delta, not only a chain.

  /// Throws std::invalid_argument:
  ///   "--delta must be a whole number of frames >= 1, got 0"
  ///   "--delta-m must be a distance in metres > 0, got -1"   (also 0, NaN, infinity)
  void validate() const;
  /// "1 frame", "5 frames", "0.5 m" (how the summary names the delta).
  std::string describe() const;
};

struct RelativePosePair {
  std::int64_t first_frame = 0, second_frame = 0;
  double translation_mm = 0;
  double rotation_deg = 0;
};

struct RelativePoseError {
  RelativePoseOptions options;
  ErrorStats translation_mm, rotation_deg;
  std::vector<RelativePosePair> pairs;
};

/// E_ij of one pair, as defined above.
Eigen::Isometry3d relativePoseErrorOf(const TrajectorySample& i, const TrajectorySample& j);

/// RPE over the samples (frame order) at the options' delta.
RelativePoseError relativePoseError(const std::vector<TrajectorySample>& samples,
                                    const RelativePoseOptions& options = {});

}  // namespace linework::datasets
