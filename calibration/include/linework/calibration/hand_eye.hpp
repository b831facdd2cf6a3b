// Hand-eye calibration: where a camera is relative to the robot, from robot poses and
// target poses (or target corner detections) at a set of stations.
//
// ## The two set-ups
//
// Station i gives A_i = T_base_flange_i (robot forward kinematics) and
// B_i = T_cam_target_i (the calibration target seen by the camera: PnP of its corners).
//
//  - Eye-in-hand (camera on the flange, target fixed in the world):
//        X = T_flange_cam (unknown, constant),  Y = T_base_target (unknown, constant)
//        A_i X B_i = Y                                                         (1)
//  - Eye-to-hand (camera fixed relative to the arm base, e.g. the stereo pair on the
//    platform; target held by the tool):
//        X = T_base_cam,  Y = T_flange_target
//        A_i Y = X B_i   <=>   A_i^-1 X B_i = Y                                  (2)
//    so eye-to-hand is (1) with A_i replaced by A_i^-1 = T_flange_base_i (the usual
//    reduction, also the one OpenCV's documentation of calibrateHandEye gives).
//
// ## Method
//
// 1. Initialisation, closed form on the relative motions A_j^-1 A_i, B_j B_i^-1 (the
//    classical AX = XB): cv::calibrateHandEye with one of Tsai-Lenz 1989, Park-Martin
//    1994, Horaud-Dornaika 1995, Andreff et al. 1999, Daniilidis 1999 (dual quaternions)
//    (HandEyeInit), or ViSP's vpHandEyeCalibration::calibrate (Tsai's rotation, then a
//    virtual visual servoing refinement, ViSP 3.5). Y is then the chordal mean of the
//    A_i X B_i (rotation: nearest rotation to the sum; translation: mean).
// 2. Refinement with Ceres (Levenberg-Marquardt) of X and Y jointly, one of (HandEyeCost):
//    - kPose: the per-station residual of (1), the 6-vector
//        r_i = [ log(R_Y^T R_i) / sigma_rotation_rad ; (t_i - t_Y) / sigma_translation_m ]
//      with (R_i, t_i) = A_i X B_i: the rotation vector and the translation (in the base
//      frame for eye-in-hand, the flange frame for eye-to-hand) by which station i's
//      prediction of Y misses Y. This is the "AX = YB" formulation of Zhuang et al. /
//      Dornaika-Horaud 1998: each station counts once (no pairing of stations) and
//      noise in A and B both end up in the residual. The sigmas weight rotation against
//      translation (defaults 0.1 deg and 1 mm).
//    - kReprojection: the pixel residuals of the target corners,
//        e_ij = m_ij - project(camera, (A_i X)^-1 Y p_j)      (eye-in-hand)
//        e_ij = m_ij - project(camera, X^-1 A_i Y p_j)        (eye-to-hand)
//      (camera model fixed, robot poses taken as exact): the maximum-likelihood estimate
//      when the detections are the only noise. Needs the detections in every station.
//    X and Y are parametrised as X = (exp([w]x) R_X0, t_X0 + v) around the initial value;
//    after convergence the problem is re-centred at the solution and the covariance of
//    (w, v) is taken from ceres::Covariance, scaled by the a-posteriori variance factor
//    s^2 = 2 cost / (residuals - 12), so the standard deviations do not depend on how
//    well the sigmas were guessed. Rotation std devs are of a small rotation applied on
//    the left (in the frame the pose is expressed in: flange for X eye-in-hand, base for
//    X eye-to-hand), in rad; translations in m.
//
// ## Residuals reported (per station, whichever cost was minimised)
//
// rotation_deg = angle of R_Y^T R_i and translation_mm = |t_i - t_Y| of (1) at the
// solution, and the RMS reprojection error (px) of the station's corners when the
// station has detections and a camera is given.
//
// ## Degenerate input
//
// At least 3 stations, and at least two relative motions A_0^-1 A_i whose rotation is
// at least min_rotation_deg and whose rotation axes differ by at least min_axis_angle_deg:
// with all rotations about parallel axes, the translation of X along that axis is not
// observable (Tsai-Lenz 1989, Chen 1991). Otherwise the summary's termination is
// kDegenerate and its message says which condition failed; X and Y are then identity.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>

namespace linework::calibration {

enum class HandEyeMode {
  kEyeInHand,  ///< Camera on the flange: X = T_flange_cam, Y = T_base_target.
  kEyeToHand,  ///< Camera fixed to the base: X = T_base_cam, Y = T_flange_target.
};
std::string_view toString(HandEyeMode mode);

enum class HandEyeInit {
  kTsai,        ///< cv::CALIB_HAND_EYE_TSAI
  kPark,        ///< cv::CALIB_HAND_EYE_PARK (default: robust in OpenCV's own tests)
  kHoraud,      ///< cv::CALIB_HAND_EYE_HORAUD
  kAndreff,     ///< cv::CALIB_HAND_EYE_ANDREFF
  kDaniilidis,  ///< cv::CALIB_HAND_EYE_DANIILIDIS
  kVisp,        ///< vpHandEyeCalibration::calibrate (ViSP 3.5)
};
std::string_view toString(HandEyeInit init);

enum class HandEyeCost {
  kPose,          ///< Per-station pose residual of A X B = Y (see the file comment).
  kReprojection,  ///< Pixel residuals of the target corners (needs detections + camera).
  kNone,          ///< No refinement: the closed-form initial value only.
};
std::string_view toString(HandEyeCost cost);

/// One robot station.
struct HandEyeStation {
  Eigen::Isometry3d T_base_flange = Eigen::Isometry3d::Identity();  ///< A_i, robot FK.
  Eigen::Isometry3d T_cam_target = Eigen::Isometry3d::Identity();   ///< B_i (e.g. PnP).
  /// Optional detections: target points (target frame, m) and their pixels (same
  /// length). Used by kReprojection and for the per-station reprojection residual.
  std::vector<Eigen::Vector3d> points_target_m;
  std::vector<Eigen::Vector2d> pixels;
};

struct HandEyeOptions {
  HandEyeMode mode = HandEyeMode::kEyeInHand;
  HandEyeInit init = HandEyeInit::kPark;
  HandEyeCost cost = HandEyeCost::kPose;
  /// Weights of the pose residual (kPose): expected 1-sigma rotation and translation
  /// misfit of one station. Must be finite and > 0.
  double sigma_rotation_rad = 0.1 * 3.14159265358979323846 / 180.0;
  double sigma_translation_m = 0.001;
  /// Huber loss scale on the whitened residual norm (kPose: per station; kReprojection:
  /// per corner, in px); 0 = plain least squares. Must be >= 0.
  double huber_scale = 0.0;
  int max_iterations = 100;
  /// Observability thresholds (see "Degenerate input"); >= 0.
  double min_rotation_deg = 5.0;
  double min_axis_angle_deg = 5.0;
  /// Compute the standard deviations (ceres::Covariance).
  bool compute_std_devs = true;

  bool isValid(std::string* why = nullptr) const;
};

enum class HandEyeTermination {
  kConverged,      ///< Ceres converged (or kNone: the initial value was computed).
  kNoConvergence,  ///< Iteration limit reached; the estimate is the last iterate.
  kDegenerate,     ///< Too few stations or unobservable motion (see message).
  kInvalidInput,   ///< Bad options or stations (non-rigid pose, missing detections ...).
  kFailed,         ///< The initialisation or the solver failed (see message).
};
std::string_view toString(HandEyeTermination termination);

/// Misfit of one station at the solution.
struct HandEyeStationResidual {
  double rotation_deg = 0.0;    ///< Angle between A_i X B_i and Y.
  double translation_mm = 0.0;  ///< Distance between their origins.
  /// RMS over the station's corners of the reprojection residual's norm |e_ij|, px
  /// (sqrt(2) sigma for pixel noise sigma per coordinate); nullopt without detections or
  /// camera.
  std::optional<double> reprojection_rms_px;
};

struct HandEyeSummary {
  HandEyeTermination termination = HandEyeTermination::kInvalidInput;
  HandEyeMode mode = HandEyeMode::kEyeInHand;
  HandEyeInit init = HandEyeInit::kPark;
  HandEyeCost cost = HandEyeCost::kPose;
  int iterations = 0;
  double initial_cost = 0.0;  ///< Ceres cost (1/2 sum of squared whitened residuals).
  double final_cost = 0.0;
  /// Eye-in-hand: T_flange_cam; eye-to-hand: T_base_cam.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  /// Eye-in-hand: T_base_target; eye-to-hand: T_flange_target.
  Eigen::Isometry3d Y = Eigen::Isometry3d::Identity();
  /// The closed-form initial X, for comparison.
  Eigen::Isometry3d X_init = Eigen::Isometry3d::Identity();
  /// 1-sigma of [wx wy wz tx ty tz] (rad, m; see the file comment), when computed.
  std::optional<Eigen::Matrix<double, 6, 1>> std_dev_X;
  std::optional<Eigen::Matrix<double, 6, 1>> std_dev_Y;
  std::vector<HandEyeStationResidual> residuals;  ///< One per station, in input order.
  double rms_rotation_deg = 0.0;                  ///< RMS over the stations.
  double rms_translation_mm = 0.0;
  std::optional<double> rms_reprojection_px;  ///< Same, over all corners of all stations.
  std::string message;  ///< Why it stopped (Ceres' message or the degeneracy reason).

  bool ok() const {
    return termination == HandEyeTermination::kConverged ||
           termination == HandEyeTermination::kNoConvergence;
  }
  /// One line: mode, termination, stations, residual RMS, std devs of X.
  std::string report() const;
};

/// Solves the hand-eye problem (see the file comment). `camera` is needed for
/// kReprojection and for the per-station reprojection residuals; may be null otherwise.
/// Never throws: bad input gives kInvalidInput with the reason in the message.
HandEyeSummary calibrateHandEye(const std::vector<HandEyeStation>& stations,
                                const HandEyeOptions& options = {},
                                const models::PinholeCamera* camera = nullptr);

/// A target pose from its corners.
struct TargetPoseEstimate {
  bool ok = false;
  Eigen::Isometry3d T_cam_target = Eigen::Isometry3d::Identity();
  double rms_px = 0.0;  ///< RMS reprojection error of the corners.
  std::string message;  ///< Why not ok.
};

/// cv::solvePnP (SOLVEPNP_ITERATIVE, Levenberg-Marquardt on the reprojection error, with
/// the camera's distortion) of >= 4 non-collinear target points. Not ok for fewer points,
/// lists of different lengths, or when OpenCV fails.
TargetPoseEstimate estimateTargetPose(const models::PinholeCamera& camera,
                                      const std::vector<Eigen::Vector3d>& points_target_m,
                                      const std::vector<Eigen::Vector2d>& pixels);

}  // namespace linework::calibration
