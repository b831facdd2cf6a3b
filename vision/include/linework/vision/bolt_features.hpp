// The held bolt measured in a stereo pair: its tip and a second point on its axis, for
// visual servoing (servo/move_vf.hpp), from the images and the bolt's known shape.
//
// ## What is fitted (measureBolt, one stereo frame)
//
// The bolt is a cylinder of radius r (HeldObjectSpec::shank_diameter_m / 2) ending in a
// 45 deg chamfer of axial length c, so its tip face has radius r - c. A predicted pose
// T_left_tip (z along the axis, out of the tip; from the arm's believed kinematics, and in
// a stream from the last measurement moved by the arm's own commanded motion) gives in
// each image the projected tip p, the unit direction d of the projected axis (tail to tip),
// its normal n, and the scale k = f / Z (px per m at the tip).
//
//  1. Search. Only the visible_length_m of the shank behind the tip is used (the fingers
//     clamp the head and can hide the rest). The image gradient g (Sobel, grey levels per
//     px) is sampled bilinearly. For every offset o of the predicted silhouette, within
//     +-search_px across the axis and +-3 px along it (1 px grid, then 0.25 px), the
//     score is the mean over 1 px sections of the weaker of |g . n| on the two predicted
//     silhouette edges (the axis +- k r; a lone straight edge of the background scores on
//     one only), plus a quarter of the mean |g . d| across the predicted end, times the
//     prior exp(-|o|^2 / (2 s^2)), s = max(2, 0.6 search_px) px: the gripper's fingers are
//     bars parallel to the bolt a few shank widths away and must not win on contrast
//     alone. Along the axis the edges say nothing, and a tip in front of a surface of its
//     own grey has no end contrast, so the along-axis search is short and step 3 finds
//     the end. A best score under min_search_score is "not found".
//  2. Edges. Cross-sections every 0.5 px along the shank from beyond the chamfer give, on
//     each side, the sub-pixel peak of |g . n| within +-1.5 px of the predicted edge
//     (a parabola through the best sample and its neighbours, 0.25 px apart). Each side's
//     points are fitted with a line t = a + b s in the (d, n) frame, by least squares
//     refitted without residuals above max(3 sigma, 0.3 px), sigma the residuals' MAD
//     scale (1.4826 median |r|), until none is rejected (at most 4 fits). The axis is the
//     mid-line of the two; the shank's width at the middle section must be within
//     width_tolerance of 2 k r (a background edge paired with one silhouette edge has
//     another width). The axis' standard error across the line is
//     sqrt(var_+ / n_+ + var_- / n_-) / 2, at the points' centroid. Single edge
//     (single_edge): a side with too few points or a residual above max_edge_rms_px (a lit
//     limb in front of a background of its own grey) leaves the other side's line moved
//     in by k r, if the weak side still shows min_weak_edge_contrast at the shank's width
//     (a lone edge could be the other side's, or the background's).
// 2b. Shank model (shank_model; off by default). The edges' peaks are biased where the
//     shading falls off toward the lit limb (the rendered bolt: 0.1-0.45 px toward its
//     shadow side), so the axis can instead come from a fit of a blurred, shaded cylinder
//     to the grey levels across the shank (vision/src/bolt_shank_fit.hpp: the across
//     profile k0 + k1 u + k2 sqrt(1 - u^2) inside the known radius, a background per side
//     and section, the camera's blur shank_blur_px), started from the edges' mid-line,
//     with the sections grown from the tip until the gripper's fingers. A model axis more
//     than max_model_shift_px from the edges', or a residual above max_model_rms, is
//     implausible (the edges' residual is not checked then: the model's is).
//  3. End. Along the fitted axis the peak of |g . d| (averaged over three lines at 0 and
//     +-0.4 k r across) from 3 px before to 2 px beyond the searched end (behind the
//     shank are the fingers, whose edge must not be taken) is the silhouette's end; under
//     min_contrast the end is not seen in this image (a tip in front of a surface of its
//     own grey): its place is then the prediction's end moved across onto the fitted axis
//     (not the search's along offset, which the edges do not fix), and the stereo step
//     uses the other image's. The
//     tip centre is behind it by the extent of the tip's outline along d, computed by
//     projecting the tip face's rim (radius r - c) and the chamfer's base (r, at -c) at the
//     predicted pose: a disc seen at an angle is an ellipse, and its far rim, not its
//     centre, ends the silhouette.
//  4. Stereo. Each image's axis line back-projects (believed cameras, undistorted) to a
//     plane through that camera's centre; the two planes meet in the 3-D axis (direction
//     signed like the prediction's z). Planes within min_plane_angle_rad of each other
//     (the axis along the epipolar lines) do not fix it: kDegenerate. Each image's tip
//     ray meets the axis at its closest point; the two are averaged (they must agree within
//     max_tip_disagreement_px, in px of the image that sees the axis most foreshortened:
//     an end's error is a fraction of a px, millimetres along an axis seen at a slant), or the one
//     image's that saw its end is taken; neither: the frame is kImplausible, unless
//     end_from_prediction (then the prediction's place on the measured axis, end_predicted; and of
//     two disagreeing ends the one near it).
// 4b. Kinematic prior (a BoltAxisPrior with sigma_rad > 0). The planes' intersection is
//     exact for the two lines but tilts in depth with their angle errors (a 12 px shank at
//     1.5 m with a 0.3 m baseline: several degrees per degree of line angle), while the
//     believed kinematics know the axis to the grasp, mount and joint errors. The axis is
//     then the maximum a posteriori fit of both images' lines, each weighted by its edge
//     fit's standard errors with axis_floor_px added at both ends of the fitted shank (the
//     edges' measured bias), the tip's place from step 4, and the prior direction
//     (vision/src/bolt_axis_fit.hpp has the residuals). Its covariance is reported.
//  5. Points. Tip T and tail B = T - b a (b the source's tail offset) are projected back
//     into both believed cameras, distortion included: raw pixels that are consistent with
//     the believed rig by construction.
//
// Failures are statuses with a message naming the camera and the check, never a point:
// kNotFound (no bar near the prediction), kImplausible (too few edge points, residuals,
// width, tips that disagree, a measurement farther than max_prediction_error_m from the
// prediction), kDegenerate (above), kInvalidInput (images that are not the rig's size,
// a prediction behind a camera).
//
// Accuracy and cost against the simulation's truth: bench/vision_bolt_features_bench.cpp
// (figures in the README).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <linework/models/camera.hpp>
#include <linework/models/hardware/stereo_camera.hpp>
#include <linework/models/robot.hpp>
#include <linework/vision/servo_features.hpp>

namespace linework::vision {

/// The bolt's shape, from the Robot DB's held object.
struct BoltShape {
  double shank_radius_m = 0.008;
  double chamfer_m = 0.0015;
  /// From the Robot DB; throws std::invalid_argument naming the field when the held
  /// object is missing or not a bolt with a positive diameter.
  static BoltShape fromRobot(const models::RobotModel& robot);
};

struct BoltMeasureOptions {
  double search_px = 6.0;          ///< Half-size of the search around the prediction, > 0.
  double visible_length_m = 0.04;  ///< Shank behind the tip that is used, > 0.
  double min_contrast = 4.0;       ///< Grey levels per px of an edge or end point, >= 0.
  /// Step 1's best score below which the bolt is not found, >= 0. The score's weaker edge
  /// can be a lit limb in front of a background of its own grey, so it is lower than
  /// min_contrast; the gradient's noise (1 grey level of image noise) is about 0.35 per px
  /// and averages over the sections to under 0.1.
  double min_search_score = 2.0;
  int min_edge_points = 6;  ///< Per side, >= 3.
  /// Line fit residual, px, > 0: the edge lines on the rendered bolt measured 0.08-0.55 px
  /// (the bench's and the servo's frames, default scene); a wrong edge is refused by
  /// the width and the weak-edge checks, not by this.
  double max_edge_rms_px = 0.6;
  double width_tolerance = 0.3;  ///< Relative, in (0, 1).
  /// Where one silhouette edge has too few points or too high a residual (a lit limb in
  /// front of a background of its own grey), the axis from the other edge moved in by the
  /// predicted half-width k r, if the other edge still shows min_weak_edge_contrast at the
  /// shank's width (else the lone edge could be the other side's, or the background's);
  /// false: such a frame is lost.
  bool single_edge = true;
  /// Grey levels per px, >= 0: the mean |g . n| of 1 grey level of image noise is 0.28.
  double min_weak_edge_contrast = 1.0;
  double min_plane_angle_rad = 0.05;
  /// Largest distance of the two images' tip places along the axis, in px of the image
  /// that sees the axis most foreshortened, > 0: an end is localised to about half a px.
  double max_tip_disagreement_px = 2.0;
  double max_prediction_error_m = 0.06;
  /// Step 2b: the axis from the shaded-cylinder fit of the grey levels instead of the
  /// mid-line of the two edge lines. Off by default: in the rendered scene it removes most
  /// of the across-axis bias but loses more frames (bench/vision_bolt_features_bench.cpp
  /// prints both on the same frames; README "Benchmarks").
  bool shank_model = false;
  /// Where neither image sees the shank's end, take the tip's place along the measured
  /// axis from the prediction (its closest point on the axis) instead of failing; where
  /// the two images' ends disagree, the one within max_tip_disagreement_px of it.
  /// For a prediction that a recent measurement of the end corrected (StereoBoltFeatures
  /// sets it): the along-axis error is then the arm's motion since, not the kinematic
  /// error; the across-axis measurement is the images' in any case.
  bool end_from_prediction = false;
  double max_model_shift_px = 1.0;  ///< Largest model axis shift from the edges', > 0.
  double max_model_rms = 6.0;       ///< Grey levels, > 0.
  /// The camera's blur (Gaussian sigma, px), > 0: the simulated camera's supersampling,
  /// MSAA and resampling give about 0.45; a real camera's comes from its optics.
  double shank_blur_px = 0.45;
  /// Step 4b: the across-axis uncertainty added at each end of an image's fitted shank, px,
  /// > 0: the bias the edges' peaks have on a shaded shank (the bench measures it: a few
  /// tenths of a px in the rendered scene).
  double axis_floor_px = 0.25;
  std::string validate() const;  ///< Empty when usable, else the reason.
};

/// Step 4b's prior: the bolt's axis as the believed kinematics put it (uncorrected by any
/// measurement, so that frames do not count their own past twice).
struct BoltAxisPrior {
  Eigen::Vector3d axis_left = Eigen::Vector3d::UnitZ();  ///< Unit, believed left camera frame.
  double sigma_rad = 0.0;  ///< Per axis across the direction, >= 0; 0: no prior (step 4's axis).
  /// The tip's place, believed left camera frame, and its sigma per axis (m, >= 0; 0: no
  /// tip prior): it holds the axis' depth where the images fix it poorly (an image axis
  /// near the epipolar lines), and is weak against them elsewhere.
  Eigen::Vector3d tip_left_m = Eigen::Vector3d::Zero();
  double tip_sigma_m = 0.0;
};

enum class BoltMeasureStatus { kOk, kNotFound, kImplausible, kDegenerate, kInvalidInput };
std::string_view toString(BoltMeasureStatus status);

/// One image's fit (raw pixels).
struct BoltImageFit {
  Eigen::Vector2d axis_point_px = Eigen::Vector2d::Zero();  ///< On the axis, at the tip.
  Eigen::Vector2d axis_dir = Eigen::Vector2d::UnitX();      ///< Tail to tip.
  Eigen::Vector2d end_px = Eigen::Vector2d::Zero();         ///< The silhouette's end.
  Eigen::Vector2d tip_px = Eigen::Vector2d::Zero();         ///< The tip face's centre.
  double width_px = 0.0;  ///< The two edges' distance (0 with a single edge).
  /// 0: both edges; +1 or -1: only the +n or -n edge (BoltMeasureOptions::single_edge).
  int single_edge = 0;
  double edge_rms_px = 0.0;
  double axis_sigma_px = 0.0;         ///< Standard error of the axis across it, at the centroid.
  double axis_angle_sigma_rad = 0.0;  ///< Standard error of axis_dir.
  double centroid_back_px = 0.0;      ///< The fitted edge points' centroid behind tip_px.
  double fitted_length_px = 0.0;      ///< The fitted edge points' extent along the axis.
  int edge_points = 0;                ///< Both sides, after rejection.
  /// The silhouette's end had contrast; false: tip_px is the prediction's, moved across.
  bool end_seen = false;
  double model_rms = 0.0;  ///< Step 2b's residual, grey levels (0 without it).
  int model_sections = 0;  ///< Step 2b's sections used.
};

struct BoltMeasurement {
  BoltMeasureStatus status = BoltMeasureStatus::kInvalidInput;
  std::string message;  ///< Why not kOk, naming the camera and the check.
  BoltImagePoints points;
  Eigen::Vector3d tip_left_m = Eigen::Vector3d::Zero();  ///< Believed left camera frame.
  Eigen::Vector3d axis_left = Eigen::Vector3d::UnitZ();  ///< Unit, out of the tip.
  BoltImageFit fit[2];
  bool end_predicted = false;  ///< The tip's place along the axis is the prediction's.
  /// Step 4b's (zero without a prior): the tip's covariance and the axis' standard error
  /// per direction across it.
  Eigen::Matrix3d tip_covariance_left_m2 = Eigen::Matrix3d::Zero();
  double axis_sigma_rad = 0.0;
  bool ok() const { return status == BoltMeasureStatus::kOk; }
};

/// The file comment's steps 1-5 on one frame. `T_left_tip_predicted` in the believed left
/// camera frame; `tail_offset_m` > 0 is b; `prior` for step 4b (its axis unit and its sigma
/// finite, or kInvalidInput). Never throws for bad images or poses (statuses).
BoltMeasurement measureBolt(const models::StereoFrame& frame, const models::StereoRig& rig,
                            const Eigen::Isometry3d& T_left_tip_predicted, const BoltShape& shape,
                            double tail_offset_m, const BoltMeasureOptions& options = {},
                            const BoltAxisPrior& prior = {});

/// The pixel box (raw, both images) that measureBolt reads for this prediction, with
/// `margin_px` around the shank's projected outline; clipped to the images.
void boltRegions(const models::StereoRig& rig, const Eigen::Isometry3d& T_left_tip_predicted,
                 const BoltShape& shape, const BoltMeasureOptions& options, double margin_px,
                 models::PixelRegion regions[2]);

struct StereoBoltFeaturesOptions {
  BoltMeasureOptions measure;
  double tail_offset_m = 0.05;    ///< > 0.
  double acquire_search_px = 14;  ///< The search of the first frame and after lost ones.
  /// Lost frames in a row after which the search is acquire_search_px wide again, >= 1.
  int lost_frames_before_search = 3;
  double region_margin_px = 10;  ///< Regions of interest around the predicted bolt.
  /// Step 4b's prior sigma (rad, per axis, >= 0; 0: off): the believed kinematics' error of
  /// the bolt's direction in the left camera, from the grasp (about 0.5 deg), the camera
  /// mount (0.3 deg) and the arm (under 0.1 deg), as sim/perturbations/default.yaml states
  /// them for the lw6 robot; set it from your robot's own figures.
  double axis_prior_sigma_rad = 0.6 * M_PI / 180;
  /// Step 4b's tip prior sigma (m, per axis, >= 0; 0: off): a weak bound on the tip's place
  /// in the left camera, three times the believed kinematics' error (the camera mount's
  /// 0.3 deg is 8 mm at 1.5 m; with its 2 mm and the arm's and the grasp's 1 mm each, about
  /// 9 mm per axis in the default perturbation spec). Against the images' ~2 mm of depth
  /// per frame it moves a well measured tip by under 1 % of the kinematic error; it holds
  /// one whose depth the images do not fix.
  double tip_prior_sigma_m = 0.03;
  std::string validate() const;
};

/// The bolt measured in the images of a stereo camera, frame by frame, as a
/// ServoFeatureSource ("images"). `predict` gives the bolt's pose from the arm's
/// believed kinematics now (false with a reason when it cannot); the source keeps the
/// correction C = T_measured T_predicted^-1 of its last good frame and predicts the next
/// one as C * predict(): the arm's own motion is fed forward, the kinematic and mount
/// error is what the images measured. predict()'s own axis, uncorrected, is step 4b's
/// prior. Where neither image sees the shank's end, the tip's place along the axis is the
/// prediction's (end_from_prediction): the last measured end's moved by the arm, or,
/// before any was measured, the believed kinematics' (several px off along the axis in the
/// default scene, the camera mount's rotation; along the axis it moves where MoveVF stops
/// before the entry, not the alignment). A frame that fails measureBolt is kNoData with
/// the reason in lastError(); after lost_frames_before_search of them in a row the search
/// is acquire_search_px wide again. The camera's regions of interest follow the
/// prediction (cameras without them give whole frames); stop() gives the camera its whole
/// images back.
class StereoBoltFeatures final : public ServoFeatureSource {
 public:
  /// The bolt's pose now from the believed kinematics, and now's stamp on the camera's
  /// clock (frames taken before start()'s are not measured: the arm may have been
  /// elsewhere); false with `why` when it cannot.
  using Predict =
      std::function<bool(Eigen::Isometry3d& T_left_tip, double& stamp_s, std::string& why)>;
  /// Throws std::invalid_argument for invalid options. `camera` must outlive this.
  StereoBoltFeatures(models::StereoCamera& camera, models::StereoRig rig, BoltShape shape,
                     Predict predict, const StereoBoltFeaturesOptions& options = {});
  ~StereoBoltFeatures() override;

  double tailOffset_m() const override { return options_.tail_offset_m; }
  models::DeviceStatus start() override;
  models::DeviceStatus measure(BoltImagePoints& points) override;
  std::string sourceName() const override { return "images"; }
  std::string lastError() const override { return last_error_; }
  /// measure.axis_floor_px: the across-axis bias bound of the edge fit.
  double systematicError_px() const override { return options_.measure.axis_floor_px; }
  /// Whole images again (the regions of interest cleared).
  void stop();
  /// The last frame's full result, the frame and the prediction it was measured from (for
  /// benchmarks and recordings).
  const BoltMeasurement& lastMeasurement() const { return last_; }
  const models::StereoFrame& lastFrame() const { return last_frame_; }
  const Eigen::Isometry3d& lastPrediction() const { return last_prediction_; }

 private:
  models::StereoCamera& camera_;
  models::StereoRig rig_;
  BoltShape shape_;
  Predict predict_;
  StereoBoltFeaturesOptions options_;
  Eigen::Isometry3d correction_ = Eigen::Isometry3d::Identity();
  bool acquired_ = false;
  int lost_in_row_ = 0;
  double start_stamp_s_ = 0.0;
  BoltMeasurement last_;
  models::StereoFrame last_frame_;
  Eigen::Isometry3d last_prediction_ = Eigen::Isometry3d::Identity();
  std::string last_error_;
  void setRegions(const Eigen::Isometry3d& T_left_tip);
};

}  // namespace linework::vision
