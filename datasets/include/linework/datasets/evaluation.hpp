// Offline accuracy evaluation: estimates (estimates.hpp) against a dataset's ground
// truth (dataset.hpp). Used by `linework eval`.
//
// ## Poses
//
// For each pose estimate of the evaluated object at frame k, the true pose in the
// estimate's reference frame is
//   ref "left_camera":  T_true = inverse(T_world_camera(k)) * T_world_object(k)
//   ref "world":        T_true = T_world_object(k)
// with T_world_camera the ground truth of RunInfo::camera (default "stereo_left") and
// T_world_object that of the object ("world" is the identity, so a camera-pose dataset
// is evaluated as object "world"). Per frame:
//   translation error  e_t = |t_est - t_true|                      (mm)
//   rotation error     e_r = angle(R_est^T R_true), in [0, 180]    (deg, geodesic)
// Statistics over the frames whose status is "ok" (the others are counted as not
// tracked): mean, median, RMSE = sqrt(mean(e^2)), max. Drift is the least-squares slope
// of e_t (and e_r) against the frame index, in mm/frame (deg/frame), and the
// difference of the mean error of the last and the first quarter of the ok frames
// (at least one frame each); with fewer than 2 ok frames the slope is 0.
//
// With EvaluationOptions::align se3 or sim3 the estimate is first aligned to the truth
// (trajectory_alignment.hpp: Umeyama on the ok frames' positions, P'_k = S P_k) and these
// errors, the drift and the RPE are those of P'; the alignment is reported
// (PoseEvaluation::alignment), with a warning when the positions hardly fix its rotation
// (TrajectoryAlignment::poorlyConditioned). Too few ok frames for it is an error (that
// header's text).
//
// The relative pose error (relative_pose_error.hpp: evo_rpe's, E_ij = (Q_i^-1 Q_j)^-1
// (P_i^-1 P_j)) is computed over the ok frames at EvaluationOptions::rpe's delta; with
// fewer than 2 ok frames or no pair at the delta it has count 0.
//
// ## Points
//
// For each point estimate with status "ok", the true point is the ground-truth point
// of the same name at that frame (world), mapped into the left camera by
// inverse(T_world_camera(k)) when ref is "left_camera". Error |p_est - p_true| in mm
// and, when the covariance is finite and positive definite, the squared Mahalanobis
// distance d^2 = e^T C^-1 e (its mean is 3 for a consistent 3-D estimate: NEES). The mean
// NEES of the N points with one is checked against its 95% chi-square band (nees_band.hpp,
// 3 N degrees of freedom, the points taken as independent): outside it the report says
// so as a warning ("covariance too small: ...").
//
// ## Errors
//
// An estimate whose frame is not in the dataset, or whose frame lacks the ground truth
// needed (object, camera or point), throws std::invalid_argument naming the frame and
// the missing name ("frame 4: no ground truth of 'CrossArm'"); two ok pose estimates of
// the object at one frame throw "frame 4: two ok pose estimates of 'CrossArm'". A run
// with neither a pose estimate of the object nor a point estimate also throws (nothing to
// evaluate is an error, not a zero).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/evaluation_stats.hpp>
#include <linework/datasets/nees_band.hpp>
#include <linework/datasets/relative_pose_error.hpp>
#include <linework/datasets/trajectory_alignment.hpp>

namespace linework::datasets {

struct PoseError {
  std::int64_t frame = 0;
  std::string status;
  double translation_mm = 0;  ///< 0 when not ok.
  double rotation_deg = 0;
  Eigen::Vector3d translation_error_m = Eigen::Vector3d::Zero();  ///< t_est - t_true (aligned).
};

struct PoseEvaluation {
  std::string object;
  std::string ref;
  std::int64_t frames = 0;  ///< Estimates of the object.
  std::int64_t ok = 0;      ///< ... with status ok (the statistics are over these).
  ErrorStats translation_mm, rotation_deg;
  double drift_translation_mm_per_frame = 0;
  double drift_rotation_deg_per_frame = 0;
  double drift_translation_end_minus_start_mm = 0;
  double drift_rotation_end_minus_start_deg = 0;
  std::vector<PoseError> per_frame;
  TrajectoryAlignment alignment;  ///< method none: not aligned.
  RelativePoseError rpe;
};

struct PointError {
  std::int64_t frame = 0;
  std::string name;
  double error_mm = 0;
  double nees = std::numeric_limits<double>::quiet_NaN();  ///< NaN without covariance.
};

struct PointEvaluation {
  std::int64_t estimates = 0;  ///< Point estimates in the run.
  std::int64_t ok = 0;
  ErrorStats error_mm;
  double mean_nees = std::numeric_limits<double>::quiet_NaN();
  std::optional<NeesBand> nees_band;  ///< Set when some point has a NEES.
  std::vector<PointError> per_point;
};

struct EvaluationOptions {
  std::string object;  ///< "" = RunInfo::object.
  std::string camera;  ///< "" = RunInfo::camera.
  AlignmentMethod align = AlignmentMethod::kNone;
  RelativePoseOptions rpe;  ///< Validated by evaluate() (its texts).
};

struct Evaluation {
  PoseEvaluation poses;
  PointEvaluation points;
  /// A few lines for people; a NEES outside its band is a line-end "warning: ...".
  std::string report() const;
  /// The report as JSON (stable keys, documented in datasets/FORMAT.md).
  std::string toJson(const std::string& dataset_dir, const std::string& estimates_dir) const;
};

Evaluation evaluate(const Dataset& dataset, const Estimates& estimates,
                    const EvaluationOptions& options = {});

/// One of several runs on one dataset, named by `label` (e.g. its run folder).
struct EvaluatedRun {
  std::string label;
  Evaluation evaluation;
};

/// The cells of the runs side by side: a header and one row per run: the label,
/// ok/frames, translation mean/RMSE/max (mm), rotation mean/max (deg), RPE
/// translation/rotation RMSE, mean NEES with "(above)" or "(below)" outside its band;
/// 4 significant digits, "-" where a figure does not exist (no poses, no pair, no NEES).
struct ComparisonCells {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
ComparisonCells comparisonCells(const std::vector<EvaluatedRun>& runs);

/// comparisonCells as a text table for people: columns padded, the label left-aligned,
/// the figures right-aligned.
std::string comparisonTable(const std::vector<EvaluatedRun>& runs);

/// report.json of several runs: {format, version, dataset, runs: [...]}, each element
/// the keys of Evaluation::toJson but format, version and dataset.
std::string comparisonJson(const std::string& dataset_dir, const std::vector<EvaluatedRun>& runs);

}  // namespace linework::datasets
