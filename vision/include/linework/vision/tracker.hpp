// Model-based frame overlay tracking (the paper's superimposed 3D frame model, its
// Fig. 4): ViSP's vpMbGenericTracker on an Environment DB tracker model (.cao), with
// one camera or a calibrated stereo pair.
//
// ## Method
//
// ViSP's generic model-based tracker (Comport, Marchand, Pressigout, Chaumette, "Real-
// time markerless tracking for augmented reality: the virtual visual servoing
// framework", IEEE TVCG 12(4), 2006; Trinh, Spindler, Marchand, Chaumette, "A modular
// framework for model-based visual tracking using edge, texture and depth features",
// IROS 2018). Each frame, from the previous pose, it
//  - projects the visible model edges and searches along their normals for the
//    strongest matching intensity edge within +-range pixels (moving edges, vpMe);
//  - tracks KLT corner points inside the visible faces (vpKltOpencv), whose 3D position
//    on the face planes is known from the previous pose;
//  - (with a depth image) fits the face planes to the depth points (dense depth);
// then minimises the stacked residuals (point-to-line distances, point reprojection,
// point-to-plane distances) over the 6 pose parameters by iteratively reweighted
// Gauss-Newton (virtual visual servoing) with Tukey's M-estimator. In stereo the two
// cameras share ONE pose: the right camera's residuals are taken at
// T_right_obj = T_right_left T_left_obj, with T_left_right from the calibration, so
// the pose is constrained by both views (depth in particular, through the baseline).
//
// Lens distortion: ViSP's camera model is not OpenCV's, so every image is first
// undistorted (cv::remap, bilinear) to the pinhole camera with the same K; ViSP then
// works distortion-free. Poses are unaffected (undistortion does not move the camera).
//
// ## Sub-pixel refinement
//
// ViSP's moving edges sit on whole pixels along the edge normal (vpMeSite searches in
// 1 px steps), which leaves a bias of up to half a pixel per edge; on the simulated
// crossarm it shows as a 5-7 mm depth bias at 1.4 m in mono AND stereo (a 0.5 px
// disparity error is 0.4% of depth at a 119 px disparity). So after ViSP converges the
// pose is refined by Gauss-Newton on sub-pixel edge distances (RefineOptions): the
// visible model curves (edges of front-facing faces, cylinder limbs, circles larger than
// min_circle_radius_px) are sampled every sample_step_px; at each sample the image
// intensity is read along the projected normal (bilinear, 0.5 px steps, +-search_px), the
// strongest derivative is located to sub-pixel by a parabola through its neighbours, and
// the signed distances are minimised over the left-perturbation xi = [v; w] of T_left_obj
// (T <- exp(xi) T) with Huber weights (k = 1.345 sigma, sigma = 1.4826 MAD). In stereo the
// right camera's samples enter at T_right_left T_left_obj. The covariance is then
// s^2 (J^T W J)^-1 with s^2 the weighted residual variance, mapped to tracked.hpp's
// convention (dt = v - [t]x w, dr = w), and residual_px is the weighted RMS distance.
// The refined pose is given back to ViSP as its pose for the next frame.
//
// ## Outputs
//
// A TrackedPose per frame: T_cam_obj of the LEFT camera (frame "left_camera", or
// "camera" in mono), status kOk or kLost, residual_px = the robust (weighted) RMS of
// the final residuals converted to pixels with fx (ViSP's residuals are in normalised
// image units), and the 6x6 covariance of tracked.hpp's convention, mapped from ViSP's
// covariance of the twist [v; w] it estimates (vpMbTracker::getCovarianceMatrix:
// sigma^2 (L^T W L)^-1 with sigma^2 the weighted residual variance). ViSP updates
// cMo <- exp([v; w])^-1 cMo, so to first order dt = -v + [t]x w and dr = -w, and the
// covariance is J C J^T with J = [-I [t]x; 0 -I].
//
// ## Loss detection and re-initialisation
//
// A frame is LOST when any holds (TrackerOptions::loss): ViSP threw; fewer than
// min_edge_features moving edges (edge tracking) or fewer than min_klt_features KLT
// points (KLT only) survived; the projection error (ViSP's mean angle between the
// image gradient and the projected model edges, in degrees, from
// computeCurrentProjectionError) is above max_projection_error_deg (NaN is not a loss by
// itself: ViSP 3.5 returned NaN on a frame of the rendered default sweep, in an ASan build
// only, whose edges, residual and pose were those of the good frames around it; the other
// checks still apply, and diagnostics().message says so); residual_px is above
// max_residual_px; the edge support (the fraction of the visible model's refinement
// samples that found an image edge) is below min_edge_support, the acceptance bound of
// pose refinement: a model that slid along a bar whose ends are hidden still matches the
// bar's long edges with a small residual, but its insulators and end faces find no edges
// (on a rendered boom slew, 15 frames 15-410 mm off were kOk without it, with support
// 0.24-0.48 against 0.47-0.69 for the frames within 5 mm); or the pose jumped by more
// than max_translation_jump_m /
// max_rotation_jump_deg since the last good frame. On loss the tracker asks its pose
// prior (setPosePrior: the Environment DB and robot kinematics, AprilTags with known
// placement (apriltag.hpp), ...) for a pose, re-initialises there, refines on the same
// frame (init_refine_iterations track() calls) and checks again; if that passes the
// frame is kOk with TrackDiagnostics::reinitialised set. Without a prior, or when the
// prior fails too, the frame is kLost and the next frame tries the prior again.
//
// ## Degenerate input
//
// Images of another size than the camera, a right image missing in stereo, a pose that
// is not rigid: status kInvalidInput with the reason in diagnostics().message (track
// never throws). Too little of the model in view gives kLost, never a silent pose.
//
// Click initialisation (ViSP .init files) needs an X11 display; see initFromClicks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/vision/tracked.hpp>

namespace linework::vision {

/// Feature types, combinable as bits.
enum TrackerFeature : unsigned {
  kEdgeFeature = 1u,   ///< Moving edges (vpMe).
  kKltFeature = 2u,    ///< KLT points (vpKltOpencv).
  kDepthFeature = 4u,  ///< Dense depth of the left camera (needs a depth image).
};
/// Parses "edge,klt,depth" (any non-empty subset, comma separated). Throws
/// std::invalid_argument naming the bad word.
unsigned parseTrackerFeatures(std::string_view text);
/// "edge+klt" etc.
std::string trackerFeaturesName(unsigned features);

/// ViSP moving-edge settings (vpMe); see ViSP's vpMe documentation.
struct MovingEdgeOptions {
  int mask_size = 5;         ///< Convolution mask, pixels (odd).
  int mask_number = 180;     ///< Orientations of the mask.
  int range_px = 8;          ///< Search range along the edge normal, pixels.
  double threshold = 10000;  ///< Likelihood threshold (ViSP 3.5 scale).
  double mu1 = 0.5;          ///< Contrast continuity bounds.
  double mu2 = 0.5;
  double sample_step_px = 4;  ///< Distance between sites along an edge.
};

/// KLT settings (vpKltOpencv, OpenCV goodFeaturesToTrack + calcOpticalFlowPyrLK).
struct KltOptions {
  int max_features = 300;
  int window_size_px = 5;
  double quality = 0.01;
  double min_distance_px = 8;
  double harris_k = 0.01;
  int block_size = 3;
  int pyramid_levels = 3;
  int mask_border_px = 5;  ///< Points this close to a face border are not used.
};

/// Sub-pixel edge refinement after ViSP (see the file comment).
struct RefineOptions {
  bool enabled = true;
  int iterations = 6;               ///< Gauss-Newton iterations (edges searched again each).
  double search_px = 2.0;           ///< Search half-range along the edge normal, px.
  double sample_step_px = 3.0;      ///< Distance between samples along a model curve, px.
  double min_gradient = 8.0;        ///< Grey levels per px below which no edge is taken.
  double min_circle_radius_px = 6;  ///< Smaller circles (hole rims) are not used.
};

struct TrackerLossOptions {
  int min_edge_features = 20;
  int min_klt_features = 10;
  double max_projection_error_deg = 30.0;
  double max_residual_px = 2.5;
  /// Edge support (TrackDiagnostics: refine_samples / refine_candidates) below this is a
  /// loss, with the sub-pixel refinement on: pose refinement's acceptance bound
  /// (pose_refinement.hpp step 4). In [0, 1]; 0 turns the check off.
  double min_edge_support = 0.5;
  double max_translation_jump_m = 0.10;
  double max_rotation_jump_deg = 15.0;
};

struct TrackerOptions {
  unsigned features = kEdgeFeature | kKltFeature;
  /// A ViSP tracker XML file (vpMbGenericTracker::loadConfigFile): its settings replace
  /// the moving-edge, KLT, clipping and visibility settings below ("" = use these).
  /// Camera intrinsics in the XML are ignored: the calibration given wins.
  std::string config_xml;
  MovingEdgeOptions me;
  KltOptions klt;
  double angle_appear_deg = 70.0;     ///< A face appears below this angle of view.
  double angle_disappear_deg = 80.0;  ///< ... and disappears above this one.
  double near_clipping_m = 0.05;
  double far_clipping_m = 50.0;
  bool scanline_visibility = false;  ///< ViSP's scan-line visibility test (slower).
  int depth_sampling_step_px = 4;    ///< Dense depth: every n-th pixel each way.
  double lambda = 1.0;               ///< Gauss-Newton gain.
  int max_iterations = 30;           ///< Gauss-Newton iterations per frame.
  /// track() calls on the same frame after an initialisation, to converge there.
  int init_refine_iterations = 3;
  RefineOptions refine;
  TrackerLossOptions loss;
  bool reinitialise_on_loss = true;
  bool compute_covariance = true;
  /// True when usable; `why` says which field is wrong (and why).
  bool isValid(std::string* why = nullptr) const;
};

/// Per-frame diagnostics of the last track()/init call.
struct TrackDiagnostics {
  int edge_features = 0;  ///< Moving edges used (all cameras).
  int klt_features = 0;   ///< KLT points used (all cameras).
  int depth_features = 0;
  int refine_samples = 0;  ///< Edge samples of the sub-pixel refinement (all cameras).
  /// Model samples of the sub-pixel refinement that fell inside the images, with or
  /// without an edge found (refine_samples / refine_candidates = the edge support).
  int refine_candidates = 0;
  double projection_error_deg = std::numeric_limits<double>::quiet_NaN();
  double residual_px = std::numeric_limits<double>::quiet_NaN();
  bool reinitialised = false;  ///< The pose prior re-initialised this frame.
  std::string message;         ///< Why lost / invalid, or "ok".
};

/// Result of ModelTracker::searchImageShift.
struct ImageShiftSearch {
  bool ok = false;
  std::string message;  ///< Why not ok.
  /// Shift of the model's projection (both images) with the largest edge score, px.
  Eigen::Vector2d shift_px = Eigen::Vector2d::Zero();
  double score = 0;          ///< Mean normal gradient at the best shift (grey levels / px).
  double score_at_zero = 0;  ///< The same without a shift.
  int samples = 0;           ///< Model samples inside both images.
  /// T_cam_obj turned about the left camera centre so that the model's image centroid
  /// moves by shift_px (the input pose when not ok).
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
};

/// Where a lost tracker gets a pose from: called with the left image (and the last good
/// pose, if any); returns T_cam_obj of the left camera, or nullopt when it has none.
using PosePrior = std::function<std::optional<Eigen::Isometry3d>(
    const models::Image& left, const std::optional<Eigen::Isometry3d>& last_good)>;

/// A re-initialisation source that sees the whole stereo frame (both images: e.g. the
/// model registered to the frame's stereo point cloud, cloud_registration.hpp's
/// stereoCloudPosePrior). Same contract as PosePrior.
using StereoPosePrior = std::function<std::optional<Eigen::Isometry3d>(
    const models::StereoFrame& frame, const std::optional<Eigen::Isometry3d>& last_good)>;

/// Model-based tracker of one object (one .cao model), mono or stereo.
class ModelTracker {
 public:
  /// Mono. Loads the model (throws models::ParseError when ViSP or Linework's .cao reader
  /// refuses it, naming the file) and checks the options (std::invalid_argument).
  ModelTracker(const models::PinholeCamera& camera, const std::string& cao_file,
               const TrackerOptions& options = {});
  /// Stereo with the calibrated rig (T_left_right). Same errors; also throws
  /// std::invalid_argument when T_left_right is not rigid.
  ModelTracker(const models::StereoRig& rig, const std::string& cao_file,
               const TrackerOptions& options = {});
  ~ModelTracker();
  ModelTracker(ModelTracker&&) noexcept;
  ModelTracker& operator=(ModelTracker&&) noexcept;

  bool stereo() const;
  const TrackerOptions& options() const;
  /// Name of the object (the .cao file stem), copied into every TrackedPose.
  const std::string& objectName() const;

  /// Initialises at T_cam_obj (left camera) and refines on this frame. Returns the
  /// refined pose and status (kOk, kLost when the refined pose fails the loss checks,
  /// kInvalidInput for bad images or a non-rigid pose).
  TrackedPose initFromPose(const models::StereoFrame& frame, const Eigen::Isometry3d& T_cam_obj);
  TrackedPose initFromPose(const models::Image& image, const Eigen::Isometry3d& T_cam_obj);

  /// Click initialisation with ViSP's .init file (3D points to click, see ViSP's
  /// vpMbTracker::initClick) in an X11 window on the left image. Throws
  /// std::runtime_error when no display is available ($DISPLAY unset), ParseError for an
  /// unreadable .init file.
  TrackedPose initFromClicks(const models::Image& image, const std::string& init_file);

  /// Re-initialisation source used on loss (and before the first frame when not
  /// initialised). Empty function = none.
  void setPosePrior(PosePrior prior);
  /// Stereo re-initialisation source; when set, track(StereoFrame) asks it instead of the
  /// PosePrior (which mono frames still use). Empty function = none.
  void setStereoPosePrior(StereoPosePrior prior);

  /// Tracks one frame (stereo: left and right; depth_left used when kDepthFeature is on
  /// and it is not empty). Never throws.
  TrackedPose track(const models::StereoFrame& frame);
  /// Mono.
  TrackedPose track(const models::Image& image);

  /// Exhaustive search of an image-plane shift of the model's projection at T_cam_obj
  /// (stereo: the same shift in both images): the visible model edges are sampled every
  /// sample_step_px, and the score of a shift is the mean over the samples of the
  /// smoothed image gradient along each sample's projected normal at the shifted place
  /// (Gaussian sigma 1.5 px, Sobel). Shifts on a 2 px grid within +-half_range_px, then
  /// 1 px steps around the best. A coarse initialisation for a far-off prior (see
  /// pose_refinement.hpp); does not change the tracker's state. Never throws.
  ImageShiftSearch searchImageShift(const models::StereoFrame& frame,
                                    const Eigen::Isometry3d& T_cam_obj, int half_range_px,
                                    double sample_step_px = 3.0);

  const TrackDiagnostics& diagnostics() const;
  /// The last pose returned with kOk, if any.
  std::optional<Eigen::Isometry3d> lastGoodPose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::vision
